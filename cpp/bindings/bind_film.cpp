// The film object, its construction, the minimiser and the upkeep.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <optional>
#include <tuple>

#include "sqfilm/film/curvature_sizing.hpp"
#include "sqfilm/film/initial_mesh.hpp"
#include "sqfilm/film/neck.hpp"
#include "sqfilm/film/quality.hpp"
#include "sqfilm/geometry/interpolation_error.hpp"
#include "sqfilm/solver/consistency.hpp"
#include "sqfilm/solver/minimizer.hpp"

namespace py = pybind11;
using namespace sqfilm;

void bind_film(py::module_& m) {
  py::class_<Sizing>(m, "Sizing", "Target edge length: edge_near at the object, + growth * distance, <= edge_far.")
      .def(py::init([](double near, double far, double growth, double curvature_angle, double edge_min) {
             return Sizing{near, far, growth, curvature_angle, edge_min};
           }),
           py::arg("edge_near"), py::arg("edge_far"), py::arg("growth") = 0.3, py::arg("curvature_angle") = 0.0,
           py::arg("edge_min") = 0.0)
      .def_readwrite("edge_near", &Sizing::edge_near)
      .def_readwrite("edge_far", &Sizing::edge_far)
      .def_readwrite("growth", &Sizing::growth)
      .def_readwrite("curvature_angle", &Sizing::curvature_angle)
      .def_readwrite("edge_min", &Sizing::edge_min);

  py::class_<UpkeepOptions>(m, "UpkeepOptions")
      .def(py::init<>())
      .def_readwrite("split", &UpkeepOptions::split)
      .def_readwrite("collapse", &UpkeepOptions::collapse)
      .def_readwrite("flip", &UpkeepOptions::flip)
      .def_readwrite("smooth_passes", &UpkeepOptions::smooth_passes)
      .def_readwrite("smooth_relax", &UpkeepOptions::smooth_relax)
      .def_readwrite("split_ratio", &UpkeepOptions::split_ratio)
      .def_readwrite("collapse_ratio", &UpkeepOptions::collapse_ratio)
      .def_readwrite("needle_angle_deg", &UpkeepOptions::needle_angle_deg)
      .def_readwrite("needle_chord_ratio", &UpkeepOptions::needle_chord_ratio);

  py::class_<UpkeepReport>(m, "UpkeepReport")
      .def_readonly("splits", &UpkeepReport::splits)
      .def_readonly("collapses", &UpkeepReport::collapses)
      .def_readonly("flips", &UpkeepReport::flips);

  py::enum_<Method>(m, "Method").value("newton", Method::Newton).value("gradient", Method::Gradient);
  py::enum_<SolveStatus>(m, "SolveStatus")
      .value("converged", SolveStatus::Converged)
      .value("max_iterations", SolveStatus::MaxIterations)
      .value("loop_collapsed", SolveStatus::LoopCollapsed)
      .value("stalled", SolveStatus::Stalled)
      .value("branch_ended", SolveStatus::BranchEnded);
  py::enum_<Strategy>(m, "Strategy", "which rung of equilibrate_at's ladder produced a result")
      .value("direct", Strategy::Direct)
      .value("warm", Strategy::Warm)
      .value("substeps", Strategy::Substeps)
      .value("descent_flow", Strategy::DescentFlow)
      .value("fixed_mesh", Strategy::FixedMesh);

  py::class_<RegularisationOptions>(m, "RegularisationOptions",
                                    "inertia correction of the KKT matrix (IPOPT's rule; shifts in units of the "
                                    "mean diagonal of the mass-scaled Hessian)")
      .def(py::init<>())
      .def_readwrite("first", &RegularisationOptions::first)
      .def_readwrite("minimum", &RegularisationOptions::minimum)
      .def_readwrite("maximum", &RegularisationOptions::maximum)
      .def_readwrite("increase_first", &RegularisationOptions::increase_first)
      .def_readwrite("increase", &RegularisationOptions::increase)
      .def_readwrite("decrease", &RegularisationOptions::decrease)
      .def_readwrite("floor", &RegularisationOptions::floor)
      .def_readwrite("tiny_pivot", &RegularisationOptions::tiny_pivot);
  py::class_<LineSearchOptions>(m, "LineSearchOptions", "backtracking on the merit function, and the face guard")
      .def(py::init<>())
      .def_readwrite("armijo", &LineSearchOptions::armijo)
      .def_readwrite("backtrack", &LineSearchOptions::backtrack)
      .def_readwrite("max_backtracks", &LineSearchOptions::max_backtracks)
      .def_readwrite("roundoff", &LineSearchOptions::roundoff)
      .def_readwrite("face_turn_cos", &LineSearchOptions::face_turn_cos)
      .def_readwrite("face_quality", &LineSearchOptions::face_quality)
      .def_readwrite("quality_loss", &LineSearchOptions::quality_loss);
  py::class_<UpkeepPolicy>(m, "UpkeepPolicy", "when the mesh asks for upkeep between sweeps")
      .def(py::init<>())
      .def_readwrite("min_angle_deg", &UpkeepPolicy::min_angle_deg)
      .def_readwrite("after_convergence", &UpkeepPolicy::after_convergence)
      .def_readwrite("on_prediction", &UpkeepPolicy::on_prediction)
      .def_readwrite("hard_min_angle_deg", &UpkeepPolicy::hard_min_angle_deg)
      .def_readwrite("even_loops", &UpkeepPolicy::even_loops)
      .def_readwrite("curvature_slack", &UpkeepPolicy::curvature_slack);
  py::class_<PredictorOptions>(m, "PredictorOptions", "first-order continuation of the equilibrium in the pose")
      .def(py::init<>())
      .def_readwrite("enabled", &PredictorOptions::enabled)
      .def_readwrite("fd_displacement", &PredictorOptions::fd_displacement)
      .def_readwrite("max_shift", &PredictorOptions::max_shift)
      .def_readwrite("reuse_factorisation", &PredictorOptions::reuse_factorisation)
      .def_readwrite("corrector_reuses", &PredictorOptions::corrector_reuses)
      .def_readwrite("second_order", &PredictorOptions::second_order)
      .def_readwrite("min_alignment", &PredictorOptions::min_alignment);
  py::class_<ContinuationOptions>(m, "ContinuationOptions", "continuation in the pose with step control")
      .def(py::init<>())
      .def_readwrite("first_step", &ContinuationOptions::first_step)
      .def_readwrite("max_step", &ContinuationOptions::max_step)
      .def_readwrite("min_step", &ContinuationOptions::min_step)
      .def_readwrite("grow", &ContinuationOptions::grow)
      .def_readwrite("easy_iterations", &ContinuationOptions::easy_iterations)
      .def_readwrite("hard_iterations", &ContinuationOptions::hard_iterations)
      .def_readwrite("slow_down", &ContinuationOptions::slow_down)
      .def_readwrite("shrink", &ContinuationOptions::shrink)
      .def_readwrite("max_step_iterations", &ContinuationOptions::max_step_iterations)
      .def_readwrite("start_slope", &ContinuationOptions::start_slope)
      .def_readwrite("start_smoothing", &ContinuationOptions::start_smoothing)
      .def_readwrite("coarse_edge", &ContinuationOptions::coarse_edge)
      .def_readwrite("wall_clearance", &ContinuationOptions::wall_clearance)
      .def_readwrite("finish_attempts", &ContinuationOptions::finish_attempts);
  py::class_<FallbackOptions>(m, "FallbackOptions", "the ladder equilibrate_at climbs when a warm solve fails")
      .def(py::init<>())
      .def_readwrite("substeps", &FallbackOptions::substeps)
      .def_readwrite("fixed_mesh", &FallbackOptions::fixed_mesh)
      .def_readwrite("descent_flow", &FallbackOptions::descent_flow)
      .def_readwrite("flow_max_iterations", &FallbackOptions::flow_max_iterations);

  py::class_<SolverOptions>(m, "SolverOptions")
      .def(py::init<>())
      .def_readwrite("method", &SolverOptions::method)
      .def_readwrite("tol_area_rel", &SolverOptions::tol_area_rel)
      .def_readwrite("tol_grad", &SolverOptions::tol_grad)
      .def_readwrite("tol_volume_rel", &SolverOptions::tol_volume_rel)
      .def_readwrite("max_iterations", &SolverOptions::max_iterations)
      .def_readwrite("max_sweeps", &SolverOptions::max_sweeps)
      .def_readwrite("sweep_iterations", &SolverOptions::sweep_iterations)
      .def_readwrite("stall_retries", &SolverOptions::stall_retries)
      .def_readwrite("reuse_steps", &SolverOptions::reuse_steps)
      .def_readwrite("reuse_contraction", &SolverOptions::reuse_contraction)
      .def_readwrite("jiggle", &SolverOptions::jiggle)
      .def_readwrite("seed", &SolverOptions::seed)
      .def_readwrite("upkeep", &SolverOptions::upkeep)
      .def_readwrite("upkeep_options", &SolverOptions::upkeep_options)
      .def_readwrite("upkeep_policy", &SolverOptions::upkeep_policy)
      .def_readwrite("regularisation", &SolverOptions::regularisation)
      .def_readwrite("line_search", &SolverOptions::line_search)
      .def_readwrite("predictor", &SolverOptions::predictor)
      .def_readwrite("fallback", &SolverOptions::fallback)
      .def_readwrite("continuation", &SolverOptions::continuation)
      .def_readwrite("collapse_length_factor", &SolverOptions::collapse_length_factor)
      .def_readwrite("neck_pinch", &SolverOptions::neck_pinch);

  py::class_<SolveTimings>(m, "SolveTimings", "wall time of a solve's parts (seconds)")
      .def_readonly("evaluate", &SolveTimings::evaluate)
      .def_readonly("assemble", &SolveTimings::assemble)
      .def_readonly("factorise", &SolveTimings::factorise)
      .def_readonly("upkeep", &SolveTimings::upkeep)
      .def_readonly("predictor", &SolveTimings::predictor);

  py::class_<SolveReport>(m, "SolveReport")
      .def_readonly("status", &SolveReport::status)
      .def_readonly("strategy", &SolveReport::strategy)
      .def_readonly("reason", &SolveReport::reason)
      .def_readonly("iterations", &SolveReport::iterations)
      .def_readonly("predictor_steps", &SolveReport::predictor_steps)
      .def_readonly("gradient_evaluations", &SolveReport::gradient_evaluations)
      .def_readonly("factorisations", &SolveReport::factorisations)
      .def_readonly("sweeps", &SolveReport::sweeps)
      .def_readonly("upkeeps", &SolveReport::upkeeps)
      .def_readonly("continuation_steps", &SolveReport::continuation_steps)
      .def_readonly("area", &SolveReport::area)
      .def_readonly("volume", &SolveReport::volume)
      .def_readonly("dp", &SolveReport::dp)
      .def_readonly("residual", &SolveReport::residual)
      .def_readonly("seconds", &SolveReport::seconds)
      .def_readonly("timings", &SolveReport::timings)
      .def_property_readonly("converged", [](const SolveReport& r) { return r.status == SolveStatus::Converged; });

  py::class_<MeshQuality>(m, "MeshQuality")
      .def_readonly("min_angle_deg", &MeshQuality::min_angle_deg)
      .def_readonly("max_angle_deg", &MeshQuality::max_angle_deg)
      .def_readonly("min_edge_ratio", &MeshQuality::min_edge_ratio)
      .def_readonly("max_edge_ratio", &MeshQuality::max_edge_ratio);

  py::class_<Forces>(m, "Forces", "Film force and torque on the object, 2 gamma = 1 (see Film.forces).")
      .def(py::init<>())
      .def_property_readonly("Fn", [](const Forces& f) { return Vec3(f.Fn); }, "(3,) network force: tension along the contact line")
      .def_property_readonly("Fp", [](const Forces& f) { return Vec3(f.Fp); }, "(3,) pressure force: -dp times the wetted vector area")
      .def_property_readonly("taun", [](const Forces& f) { return Vec3(f.taun); }, "(3,) network torque about the object's centre")
      .def_property_readonly("taup", [](const Forces& f) { return Vec3(f.taup); }, "(3,) pressure torque about the object's centre")
      .def_readonly("contact_length", &Forces::contact_length, "length of the contact loop")
      .def("__repr__", [](const Forces& f) {
        auto v = [](const Vec3& x) {
          return "[" + std::to_string(x.x()) + ", " + std::to_string(x.y()) + ", " + std::to_string(x.z()) + "]";
        };
        return "Forces(Fn=" + v(f.Fn) + ", Fp=" + v(f.Fp) + ", taun=" + v(f.taun) + ", taup=" + v(f.taup) +
               ", contact_length=" + std::to_string(f.contact_length) + ")";
      })
      .def(py::pickle(
          [](const Forces& f) { return py::make_tuple(f.Fn, f.Fp, f.taun, f.taup, f.contact_length); },
          [](const py::tuple& t) {
            if (t.size() != 5) throw Error("Forces: a pickled Forces has 5 fields");
            Forces f;
            f.Fn = t[0].cast<Vec3>();
            f.Fp = t[1].cast<Vec3>();
            f.taun = t[2].cast<Vec3>();
            f.taup = t[3].cast<Vec3>();
            f.contact_length = t[4].cast<double>();
            return f;
          }));

  py::class_<Film>(m, "Film", "A film mesh in the tube with its constraint surfaces and volume target.")
      .def_static("make_free", [](const Cylinder& wall, const SuperQuadric& obj, double z, double vt, const Sizing& s) {
                    return make_free_film(wall, obj, z, vt, s);
                  }, py::arg("wall"), py::arg("object"), py::arg("z_plane"), py::arg("target_volume"), py::arg("sizing"))
      .def_static("make_attached", [](const Cylinder& wall, const SuperQuadric& obj, double z, double vt, const Sizing& s) {
                    return make_attached_film(wall, obj, z, vt, s);
                  }, py::arg("wall"), py::arg("object"), py::arg("z_plane"), py::arg("target_volume"), py::arg("sizing"))
      .def_static("from_arrays", [](const Cylinder& wall, const SuperQuadric& obj, const RowMatX3d& X,
                                    const RowMatX3i& F, const Eigen::VectorXi& tags, double vt, const Sizing& s,
                                    bool object_below, double dp, std::optional<std::tuple<RowMatX3d, double, int>> cone,
                                    std::optional<std::tuple<RowMatX3d, double, Vec3, Vec3>> path,
                                    std::optional<std::tuple<RowMatX3d, double, double>> lin) {
                    // A film saved by `vertices`, `faces`, `tags` (a run's checkpoint), rebuilt as it was.
                    if (tags.size() != X.rows()) throw Error("Film.from_arrays: tags and vertices differ in length");
                    if (F.size() && (F.minCoeff() < 0 || F.maxCoeff() >= X.rows()))
                      throw Error("Film.from_arrays: a face index is out of range");
                    std::vector<VertexTag> t(tags.size());
                    for (Eigen::Index v = 0; v < tags.size(); ++v) {
                      if (tags[v] < 0 || tags[v] > 2) throw Error("Film.from_arrays: tags must be 0, 1 or 2");
                      t[v] = static_cast<VertexTag>(tags[v]);
                    }
                    Film film(HalfedgeMesh(F, static_cast<int>(X.rows())), X, std::move(t), wall, obj, vt, s);
                    film.set_object_below(object_below);
                    film.set_pressure_jump(dp);
                    film.validate(1e-9);
                    if (cone) film.set_cone_reference({std::get<0>(*cone), std::get<1>(*cone), std::get<2>(*cone)});
                    if (path) film.set_path_term({std::get<0>(*path), std::get<1>(*path), std::get<2>(*path), std::get<3>(*path)});
                    if (lin) film.set_linearisation({std::get<0>(*lin), std::get<1>(*lin), std::get<2>(*lin), 0});
                    return film;
                  }, py::arg("wall"), py::arg("object"), py::arg("vertices"), py::arg("faces"), py::arg("tags"),
                  py::arg("target_volume"), py::arg("sizing"), py::arg("object_below"), py::arg("dp"),
                  py::arg("cone_reference") = py::none(), py::arg("path_term") = py::none(),
                  py::arg("linearisation") = py::none(),
                  "cone_reference: (loop (m, 3) in the body frame, volume, rebases) as Film.cone_reference gives it; "
                  "path_term: (correction (n, 3), dmu, dcentre (3,), drotation (3,)) as Film.path_term gives it; "
                  "linearisation: (points (n, 3), mu, shift) as Film.linearisation gives it")
      .def_property_readonly("vertices", [](const Film& f) { return f.X(); }, "(n, 3) float64 (copy)")
      .def_property_readonly("faces", [](const Film& f) { return f.faces(); }, "(m, 3) int32 (copy)")
      .def_property_readonly("tags", [](const Film& f) {
        Eigen::VectorXi t(f.n_vertices());
        for (Vertex v : f.mesh().vertices()) t[v.idx()] = static_cast<int>(f.tag(v));
        return t;
      }, "(n,) 0 interior, 1 wall, 2 object")
      .def_property_readonly("object_loop", &Film::object_loop)
      .def_property_readonly("wall_loop", &Film::wall_loop)
      .def_property_readonly("attached", &Film::attached)
      .def_property("object_below", &Film::object_below, &Film::set_object_below)
      .def_property_readonly("n_vertices", &Film::n_vertices)
      .def_property_readonly("n_faces", [](const Film& f) { return static_cast<int>(f.faces().rows()); })
      .def_property_readonly("target_volume", &Film::target_volume)
      .def_property_readonly("object", &Film::object)
      .def_property_readonly("wall", &Film::wall)
      .def_property("sizing", &Film::sizing, &Film::set_sizing)
      .def_property("dp", &Film::pressure_jump, &Film::set_pressure_jump)
      .def("area", &Film::area, "the energy: film triangles + wall gaps - cos(contact_angle) * wetted_area")
      .def_property("contact_angle", &Film::contact_angle, &Film::set_contact_angle,
                    "contact angle on the object through the lower bubble, rad in (0, pi)")
      .def("wetted_area", py::overload_cast<>(&Film::wetted_area, py::const_),
           "|S_lower|: the object's surface below the contact loop (0 when free)")
      .def_property_readonly("cone_reference", [](const Film& f) -> std::optional<std::tuple<RowMatX3d, double, int>> {
        const Film::ConeReferenceState r = f.cone_reference();
        if (r.loop_body.rows() == 0) return std::nullopt;
        return std::make_tuple(r.loop_body, r.volume, r.rebases);
      }, "(loop (m, 3) in the object's body frame, its cone volume, strips chained onto its fan) of the "
         "cone-volume reference, or None")
      .def_property_readonly("path_term", [](const Film& f) -> std::optional<std::tuple<RowMatX3d, double, Vec3, Vec3>> {
        const Film::PathTerm& t = f.path_term();
        if (t.empty()) return std::nullopt;
        return std::make_tuple(t.correction, t.dmu, t.dcentre, t.drotation);
      }, "(correction (n, 3), dmu, dcentre (3,), drotation (3,)): what the corrector added to the last warm "
         "pose's first-order prediction and that pose's move, the next prediction's second-order term; or None")
      .def_property_readonly("linearisation", [](const Film& f) -> std::optional<std::tuple<RowMatX3d, double, double>> {
        const Film::Linearisation& l = f.linearisation();
        if (l.empty()) return std::nullopt;
        return std::make_tuple(l.points, l.mu, l.shift);
      }, "(points (n, 3), mu, shift): where the solver's last factorisation of the film's Hessian was made "
         "(the vertices, the multiplier, the inertia correction's shift), the next warm prediction's Hessian; or None")
      .def("reset_cone_reference", &Film::reset_cone_reference,
           "the next cone volume is a fresh pole fan at the current loop (see Film in film.hpp)")
      .def("volume_lower", &Film::volume_lower)
      .def("evaluate", [](const Film& f) {
        const FilmEval e = f.evaluate(true);
        return py::make_tuple(e.area, e.volume, e.grad_area, e.grad_volume);
      }, "-> (area, volume, grad_area (n,3), grad_volume (n,3))")
      .def("set_vertices", [](Film& f, const Eigen::Ref<const RowMatX3d>& X) {
        if (X.rows() != f.n_vertices())
          throw Error("set_vertices: vertices must have " + std::to_string(f.n_vertices()) + " rows, got " +
                      std::to_string(X.rows()));
        f.set_positions(X);
      }, py::arg("vertices"), "vertices: (n, 3) float64, the same connectivity")
      .def("forces", py::overload_cast<>(&Film::forces, py::const_), "the film's force and torque on the object (zero when free)")
      .def("set_object_pose", &Film::set_object_pose, py::arg("centre"), py::arg("R"))
      .def("project_boundary", &Film::project_boundary)
      .def("equilibrate", [](Film& f, const SolverOptions& o) {
        py::gil_scoped_release release;
        return equilibrate(f, o);
      }, py::arg("options"))
      .def("equilibrate_at", [](Film& f, const Vec3& centre, const Mat3& R, const SolverOptions& o) {
        py::gil_scoped_release release;
        return equilibrate_at(f, centre, R, o);
      }, py::arg("centre"), py::arg("R"), py::arg("options"),
      "move the object to (centre, R) and equilibrate there, warm (predictor, then the fallback ladder)")
      .def_static("attached_by_continuation", [](const Cylinder& wall, const SuperQuadric& obj, double vt,
                                                 const Sizing& s, const SolverOptions& o, double plane,
                                                 double theta) {
        SolveReport rep;
        std::optional<Film> film;
        {
          py::gil_scoped_release release;
          film.emplace(attached_by_continuation(wall, obj, std::isnan(plane) ? 0.5 * wall.height : plane, vt, s, o,
                                                rep, theta));
        }
        return py::make_tuple(std::move(*film), rep);
      }, py::arg("wall"), py::arg("object"), py::arg("target_volume"), py::arg("sizing"), py::arg("options"),
      py::arg("rest_height") = std::numeric_limits<double>::quiet_NaN(), py::arg("contact_angle") = M_PI / 2,
      "the attached equilibrium at the object's pose from scratch -> (film, report); report.converged is "
      "False when the attached branch ended before the pose (no attached state there)")
      .def("upkeep", &upkeep, py::arg("options"))
      .def("validate", &Film::validate, py::arg("tol") = 1e-12)
      .def("quality", &mesh_quality)
      .def("self_intersects", &self_intersects)
      .def("copy", [](const Film& f) { return Film(f); })
      .def("closed", &close_contact_hole, "detachment: the film with its contact hole closed");

  m.def("curvature_sizes", [](const Film& f) { return curvature_sizes(f); }, py::arg("film"),
        "per-vertex edge-length limit from the film's curvature (inf where curvature sizing is off)");
  m.def("curvature_sizes_of", [](const RowMatX3d& X, const RowMatX3i& F, double angle, double min_edge) {
        return curvature_sizes(HalfedgeMesh(F, static_cast<int>(X.rows())), X, angle, min_edge);
      }, py::arg("vertices"), py::arg("faces"), py::arg("angle"), py::arg("min_edge"),
      "curvature_sizes of a bare mesh (the kernel the reference twin checks)");
  py::class_<Correction>(m, "Correction", "Amounts to add to area, dp, total force and torque (consistency.hpp).")
      .def_readonly("area", &Correction::area)
      .def_readonly("dp", &Correction::dp)
      .def_readonly("force", &Correction::force)
      .def_readonly("torque", &Correction::torque)
      .def_readonly("excess", &Correction::excess);
  m.def("consistency_correction", [](const Film& f, double step, double volume_step, int response_steps) {
        CorrectionOptions o;
        o.step = step;
        o.volume_step = volume_step;
        o.response_steps = response_steps;
        py::gil_scoped_release release;
        return consistency_correction(f, o);
      }, py::arg("film"), py::arg("step") = 1e-5, py::arg("volume_step") = 1e-5, py::arg("response_steps") = 1,
      "the a-posteriori correction of an equilibrated film for its leading discretisation error");
  m.def("corrected_forces", &corrected_forces, py::arg("film"), py::arg("correction"),
        "the film's forces with a correction applied (Fp on the corrected dp, Fn the rest)");
  m.def("face_opposite_vertices", &face_opposite_vertices, py::arg("faces"), py::arg("n_vertices"),
        "(m, 3): the vertex across the edge facing each corner, -1 on the boundary");
  m.def("interpolation_excess", [](const RowMatX3d& X, const RowMatX3i& F, const RowMatX3i& opp) {
        VecXd per;
        const double total = interpolation_excess(X, F, opp, &per);
        return py::make_tuple(total, per);
      }, py::arg("vertices"), py::arg("faces"), py::arg("opposite"), "-> (total, per_face)");
  py::class_<Neck>(m, "Neck", "the shortest level curve of the distance from the contact loop")
      .def_readonly("length", &Neck::length)
      .def_readonly("level", &Neck::level);
  m.def("narrowest_neck",
        py::overload_cast<const RowMatX3d&, const RowMatX3i&, const std::vector<int>&, const std::vector<int>&>(
            &narrowest_neck),
        py::arg("vertices"), py::arg("faces"), py::arg("loop"), py::arg("others"),
        "the shortest level curve of the edge distance from `loop` below the nearest of `others`");
  m.def("film_neck", py::overload_cast<const Film&>(&narrowest_neck), py::arg("film"),
        "the film's narrowest neck between its contact loop and its other boundary");
  m.def("newton_directions", py::overload_cast<const Film&>(&newton_directions), py::arg("film"));
  m.def("symmetric_start_rotation", &symmetric_start_rotation, py::arg("lam"), py::arg("R"),
        "the rotation with R's surface whose body axes are the world's, nearest to R");
  m.def("newton_hessian", &newton_hessian, py::arg("film"), py::arg("mu"),
        "dense reduced Hessian of A - mu V along newton_directions (small films only)");
  m.def("plane_section", &plane_section, py::arg("object"), py::arg("z_plane"), py::arg("spacing"));
}
