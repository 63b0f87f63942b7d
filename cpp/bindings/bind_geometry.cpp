// Surfaces and numerical kernels, exposed one by one for the cross-checks with sqfilm.reference.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "sqfilm/geometry/contact.hpp"
#include "sqfilm/geometry/functionals.hpp"
#include "sqfilm/geometry/surfaces.hpp"
#include "sqfilm/geometry/wetted_area.hpp"

namespace py = pybind11;
using namespace sqfilm;

using CRefX3d = Eigen::Ref<const RowMatX3d>;
using CRefX3i = Eigen::Ref<const RowMatX3i>;
using EdgeMat = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

namespace {
template <class Fn>
RowMatX3d rowwise(const CRefX3d& X, Fn fn) {
  RowMatX3d out(X.rows(), 3);
  for (Eigen::Index i = 0; i < X.rows(); ++i) out.row(i) = fn(Vec3(X.row(i).transpose())).transpose();
  return out;
}
}  // namespace

void bind_geometry(py::module_& m) {
  py::class_<Cylinder>(m, "Cylinder", "Tube wall x^2 + y^2 = radius^2, 0 <= z <= height.")
      .def(py::init([](double r, double h) { return Cylinder{r, h}; }), py::arg("radius"), py::arg("height"))
      .def_readonly("radius", &Cylinder::radius)
      .def_readonly("height", &Cylinder::height)
      .def("project", [](const Cylinder& c, const CRefX3d& X) { return rowwise(X, [&](const Vec3& x) { return c.project(x); }); },
           "X: (n, 3) float64 -> (n, 3) closest points on the wall");

  py::class_<SuperQuadric>(m, "SuperQuadric",
                           "Super-ellipsoid ((|p1/a|^lam_h + |p2/b|^lam_h)^(lam_v/lam_h) + |p3/c|^lam_v)^(1/lam_v) = 1, "
                           "p = R^T (x - c); SuperQuadric(lam, r_s, centre, R) is the paper's ||p||_lam = r_s.")
      .def(py::init<int, double, const Vec3&, const Mat3&>(), py::arg("lam"), py::arg("r_s"), py::arg("centre"), py::arg("R"))
      .def(py::init<const Vec3&, double, double, const Vec3&, const Mat3&>(), py::arg("axes"), py::arg("lam_h"),
           py::arg("lam_v"), py::arg("centre"), py::arg("R"))
      .def_property_readonly("lam", &SuperQuadric::lam)
      .def_property_readonly("r_s", &SuperQuadric::r_s)
      .def_property_readonly("scale", &SuperQuadric::scale)
      .def_property_readonly("axes", &SuperQuadric::axes)
      .def_property_readonly("lam_h", &SuperQuadric::lam_h)
      .def_property_readonly("lam_v", &SuperQuadric::lam_v)
      .def_property_readonly("paper_family", &SuperQuadric::paper_family)
      .def_property_readonly("centre", &SuperQuadric::centre)
      .def_property_readonly("R", &SuperQuadric::rotation)
      .def("level", [](const SuperQuadric& s, const CRefX3d& X) {
             Eigen::VectorXd out(X.rows());
             for (Eigen::Index i = 0; i < X.rows(); ++i) out[i] = s.level(X.row(i).transpose());
             return out;
           }, "X: (n, 3) -> (n,) phi = s (F(p) - 1)")
      .def("gradient", [](const SuperQuadric& s, const CRefX3d& X) { return rowwise(X, [&](const Vec3& x) { return s.gradient(x); }); })
      .def("normal", [](const SuperQuadric& s, const CRefX3d& X) { return rowwise(X, [&](const Vec3& x) { return s.normal(x); }); })
      .def("project", [](const SuperQuadric& s, const CRefX3d& X) { return rowwise(X, [&](const Vec3& x) { return s.project(x); }); })
      .def("project_radial", [](const SuperQuadric& s, const CRefX3d& X) { return rowwise(X, [&](const Vec3& x) { return s.project_radial(x); }); })
      .def("hessian", [](const SuperQuadric& s, const Vec3& x) { return s.hessian(x); })
      .def("normal_curvature", &SuperQuadric::normal_curvature, py::arg("x"), py::arg("d"))
      .def("cone_density", &SuperQuadric::cone_density, py::arg("y"))
      .def("cone_density_gradient", &SuperQuadric::cone_density_gradient, py::arg("y"))
      .def("volume", py::overload_cast<>(&SuperQuadric::volume, py::const_))
      .def("z_min", &SuperQuadric::z_min)
      .def("z_max", &SuperQuadric::z_max)
      .def("max_radius", &SuperQuadric::max_radius)
      .def("support", &SuperQuadric::support);

  m.def("superquadric_volume", py::overload_cast<int, double>(&SuperQuadric::volume), py::arg("lam"), py::arg("r_s"));
  m.def("superellipsoid_volume", py::overload_cast<const Vec3&, double, double>(&SuperQuadric::volume), py::arg("axes"),
        py::arg("lam_h"), py::arg("lam_v"));
  m.def("rotation_zyx", &rotation_zyx, py::arg("phi"), py::arg("theta"), py::arg("psi"),
        "R = R_z(psi) R_y(theta) R_x(phi)");

  m.def("film_area", [](const CRefX3d& X, const CRefX3i& F) { return film_area(X, F); },
        py::arg("X").noconvert(), py::arg("F").noconvert(), "X: (n, 3) float64, F: (m, 3) int32 -> area");
  m.def("film_area_gradient", [](const CRefX3d& X, const CRefX3i& F) {
          RowMatX3d g;
          film_area(X, F, &g);
          return g;
        }, py::arg("X").noconvert(), py::arg("F").noconvert());
  m.def("film_column_volume", [](const CRefX3d& X, const CRefX3i& F) { return film_column_volume(X, F); },
        py::arg("X").noconvert(), py::arg("F").noconvert());
  m.def("film_column_volume_gradient", [](const CRefX3d& X, const CRefX3i& F) {
          RowMatX3d g;
          film_column_volume(X, F, &g);
          return g;
        }, py::arg("X").noconvert(), py::arg("F").noconvert());
  m.def("triangle_area_hessian", &triangle_area_hessian);
  m.def("triangle_column_volume_hessian", &triangle_column_volume_hessian);
  m.def("triangle_area_hessian_along", [](const Vec3& x1, const Vec3& x2, const Vec3& x3, const Vec3& d1,
                                          const Vec3& d2, const Vec3& d3) {
        const Vec3 x[3] = {x1, x2, x3}, d[3] = {d1, d2, d3};
        return triangle_area_hessian_along(x, d);
      }, "d2 A / dt_i dt_j for x_i + t_i d_i (3 x 3)");
  m.def("triangle_column_volume_hessian_along", [](const Vec3& x1, const Vec3& x2, const Vec3& x3, const Vec3& d1,
                                                   const Vec3& d2, const Vec3& d3) {
        const Vec3 x[3] = {x1, x2, x3}, d[3] = {d1, d2, d3};
        return triangle_column_volume_hessian_along(x, d);
      }, "d2 V / dt_i dt_j for x_i + t_i d_i (3 x 3)");
  m.def("wall_gap", [](const CRefX3d& X, const Eigen::Ref<const EdgeMat>& E, double r) {
          RowMatX3d ga, gv;
          const GapTerms g = wall_gap(X, E, r, &ga, &gv);
          return py::make_tuple(g.area, g.volume, ga, gv);
        }, py::arg("X").noconvert(), py::arg("E"), py::arg("r"),
        "E: (k, 2) wall edges -> (area, volume, grad_area (n,3), grad_volume (n,3))");

  py::class_<ConeQuadrature>(m, "ConeQuadrature", "Quadrature of the cone volume (see contact.hpp).")
      .def(py::init<>())
      .def_readwrite("edge_points", &ConeQuadrature::edge_points)
      .def_readwrite("panel_points", &ConeQuadrature::panel_points)
      .def_readwrite("first_panel", &ConeQuadrature::first_panel)
      .def_readwrite("growth", &ConeQuadrature::growth)
      .def_readwrite("chord_points", &ConeQuadrature::chord_points)
      .def_readwrite("arc_points", &ConeQuadrature::arc_points)
      .def_readwrite("strip_spacing", &ConeQuadrature::strip_spacing)
      .def_static("reference_fan", &ConeQuadrature::reference_fan,
                  "the rule of the fan a Film adds its cone-volume strips to");
  m.def("loop_integrals", [](const SuperQuadric& s, const CRefX3d& loop, bool gradients, const ConeQuadrature& q) {
          const LoopIntegrals li = loop_integrals(s, loop, gradients, q);
          py::dict d;
          d["length"] = li.length;
          d["cap_column_volume"] = li.cap_column_volume;
          d["cone_volume_lower"] = li.cone_volume_lower;
          d["vector_area_lower"] = li.vector_area_lower;
          d["moment_lower"] = li.moment_lower;
          d["network_force"] = li.network_force;
          d["network_torque"] = li.network_torque;
          d["sliver_area"] = li.sliver_area;
          if (gradients) {
            d["grad_cap_column_volume"] = li.grad_cap_column_volume;
            d["grad_cone_volume_lower"] = li.grad_cone_volume_lower;
            d["grad_sliver_area"] = li.grad_sliver_area;
          }
          return d;
        }, py::arg("object"), py::arg("loop"), py::arg("gradients") = false, py::arg("quadrature") = ConeQuadrature(),
        "loop: (m, 3) points on the object, counter-clockwise seen from the upper side");
  m.def("cone_volume_change", [](const SuperQuadric& s, const CRefX3d& ref, const CRefX3d& loop,
                                 const ConeQuadrature& q) { return cone_volume_change(s, ref, loop, q); },
        py::arg("object"), py::arg("ref"), py::arg("loop"), py::arg("quadrature") = ConeQuadrature(),
        "cone_volume_lower(loop) - cone_volume_lower(ref), from the strip between the two (m, 3) loops");

  m.def("wetted_area", [](const SuperQuadric& s, const CRefX3d& loop, const ConeQuadrature& q, double surface_area) {
          return wetted_area(s, loop, q, surface_area);
        }, py::arg("object"), py::arg("loop"), py::arg("quadrature") = ConeQuadrature(), py::arg("surface_area") = -1.0,
        "|S_lower| of the (m, 3) loop by the pole fan (surface_area < 0: the object's, computed when needed)");
  m.def("wetted_area_change", [](const SuperQuadric& s, const CRefX3d& ref, const CRefX3d& loop,
                                 const ConeQuadrature& q) { return wetted_area_change(s, ref, loop, q); },
        py::arg("object"), py::arg("ref"), py::arg("loop"), py::arg("quadrature") = ConeQuadrature(),
        "wetted_area(loop) - wetted_area(ref), from the strip between the two (m, 3) loops");
  m.def("wetted_area_gradient", [](const SuperQuadric& s, const CRefX3d& loop, const ConeQuadrature& q) {
          return wetted_area_gradient(s, loop, q);
        }, py::arg("object"), py::arg("loop"), py::arg("quadrature") = ConeQuadrature(),
        "d|S_lower|/d loop points, (m, 3)");
  m.def("object_surface_area", [](const SuperQuadric& s, const ConeQuadrature& q) { return object_surface_area(s, q); },
        py::arg("object"), py::arg("quadrature") = ConeQuadrature(), "the object's whole surface area");
  m.def("wetted_area_density", [](const SuperQuadric& s, const CRefX3d& Y) {
          Eigen::VectorXd out(Y.rows());
          for (Eigen::Index i = 0; i < Y.rows(); ++i) out[i] = wetted_area_density(s, Y.row(i).transpose());
          return out;
        }, py::arg("object"), py::arg("offsets"), "g(y) = |grad F| F^-3 at (n, 3) offsets from the centre -> (n,)");
  m.def("surface_conormal", [](const SuperQuadric& s, const CRefX3d& loop, const ConeQuadrature& q) {
          const ConormalIntegrals c = surface_conormal(s, loop, q);
          return py::make_tuple(c.force, c.torque);
        }, py::arg("object"), py::arg("loop"), py::arg("quadrature") = ConeQuadrature(),
        "(int mu ds, int (x - c) x mu ds) along the contact curve, mu the conormal of S_lower pointing out of it");
}
