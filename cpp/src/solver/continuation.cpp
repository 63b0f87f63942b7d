#include "sqfilm/solver/continuation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "sqfilm/film/initial_mesh.hpp"
#include "sqfilm/film/upkeep.hpp"
#include "sqfilm/film/vertex_average.hpp"
#include "sqfilm/solver/minimizer.hpp"
#include "sqfilm/solver/predictor.hpp"
#include "workspace.hpp"

namespace sqfilm {

namespace {

void add_work(SolveReport& into, const SolveReport& step) {
  into.iterations += step.iterations;
  into.predictor_steps += step.predictor_steps;
  into.gradient_evaluations += step.gradient_evaluations;
  into.factorisations += step.factorisations;
  into.sweeps += step.sweeps;
  into.upkeeps += step.upkeeps;
  into.residual = step.residual;
  into.timings.evaluate += step.timings.evaluate;
  into.timings.assemble += step.timings.assemble;
  into.timings.factorise += step.timings.factorise;
  into.timings.upkeep += step.timings.upkeep;
  into.timings.predictor += step.timings.predictor;
}

// For an object with body axes on the world's, the largest |n_z| of its normal along its section
// by the plane at body height p3 (|p3| < 1 in units of r_s): at the section's corners
// |p1| = |p2| = (s/2)^(1/lam), s = 1 - |p3|^lam, where the horizontal part of the gradient
// (|p1|^(lam-1), |p2|^(lam-1)) is smallest.
double section_slope(int lam, double p3) {
  const double a = std::pow(std::abs(p3), lam - 1.0);
  const double s = 1.0 - std::pow(std::abs(p3), static_cast<double>(lam));
  if (!(s > 0)) return 1.0;
  const double h2 = 2.0 * std::pow(0.5 * s, 2.0 - 2.0 / lam);
  return a / std::sqrt(a * a + h2);
}

// The body height |p3| (units of r_s) below which the section's slope stays under `slope`.
double flat_band(int lam, double slope) {
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 60; ++it) {
    const double m = 0.5 * (lo + hi);
    (section_slope(lam, m) <= slope ? lo : hi) = m;
  }
  return lo;
}

// The general object with body axes on the world's: the largest |n_z| of its normal along its
// section by the plane at height t above its centre, over rays from the centre's vertical in one
// quadrant (such an object is mirror-symmetric in x and y), one degree apart.
double section_slope(const SuperQuadric& sq, double t) {
  const Vec3& c = sq.centre();
  const Vec3 base(c.x(), c.y(), c.z() + t);
  if (sq.level(base) >= 0.0) return 1.0;
  double worst = 0.0;
  for (int k = 0; k <= 90; ++k) {
    const double a = 0.5 * M_PI * k / 90.0;
    const Vec3 d(std::cos(a), std::sin(a), 0.0);
    double lo = 0.0, hi = sq.scale();
    while (sq.level(base + hi * d) < 0.0) hi *= 2.0;
    for (int it = 0; it < 50; ++it) {
      const double m = 0.5 * (lo + hi);
      (sq.level(base + m * d) < 0.0 ? lo : hi) = m;
    }
    worst = std::max(worst, std::abs(sq.normal(base + 0.5 * (lo + hi) * d).z()));
  }
  return worst;
}

// The height above the centre (world units) below which the section's slope stays under `slope`.
double flat_band(const SuperQuadric& sq, double slope) {
  if (sq.paper_family()) return flat_band(sq.lam(), slope) * sq.scale();
  double lo = 0.0, hi = sq.z_max() - sq.centre().z();
  for (int it = 0; it < 40; ++it) {
    const double m = 0.5 * (lo + hi);
    (section_slope(sq, m) <= slope ? lo : hi) = m;
  }
  return lo;
}

// Where the object, above `start` and turning on the geodesic from R0 to R1, keeps `clearance`
// from the wall: `start` itself if it does, else moved horizontally towards the axis (bisection on
// the fraction of its distance kept; the axis if even there it does not).
Vec3 turning_centre(const Cylinder& wall, const SuperQuadric& object, const Vec3& start, const Mat3& R0,
                    const Mat3& R1, double clearance) {
  constexpr int samples = 16;  // the corners' path between samples bulges by < 1 - cos(pi/32) of its radius
  const auto clears = [&](double k) {
    const Vec3 c(k * start.x(), k * start.y(), start.z());
    for (int i = 0; i <= samples; ++i) {
      Vec3 ignored;
      Mat3 R;
      pose_between(start, R0, start, R1, static_cast<double>(i) / samples, ignored, R);
      if (object.moved(c, R).max_radius() > wall.radius - clearance) return false;
    }
    return true;
  };
  if (clears(1.0)) return start;
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 30; ++it) {
    const double m = 0.5 * (lo + hi);
    (clears(m) ? lo : hi) = m;
  }
  return Vec3(lo * start.x(), lo * start.y(), start.z());
}

// The options of one continuation step: the caller's, without the warm ladder (a failed step is
// retried shorter instead) and with at most max_step_iterations (the gradient method's iterations
// are many more and much cheaper, as in its sweeps; the caller's own budget caps each step too).
SolverOptions step_options(const SolverOptions& opt, const ContinuationOptions& co) {
  SolverOptions o = opt;
  o.max_iterations = std::min(opt.max_iterations, co.max_step_iterations * (opt.method == Method::Gradient ? 20 : 1));
  o.fallback.substeps = false;
  o.fallback.fixed_mesh = false;
  o.fallback.descent_flow = false;
  o.predictor.second_order = false;  // the steps' moves are the continuation's, not the path term's
  return o;
}

// The step control of both continuations, along a path s in [0, 1] of `length` (the largest move
// of the contact line, r_s): solve(s, options, report) solves at s, the film as the last
// converged step left it; a failed step is undone and retried shorter.  `step_opt` serves every
// step but the last, `last_opt` the last.  A branch that would end (the step below min_step, not
// by a collapse) first gets up to `finish_attempts` attempts to go on: twice the iterations per
// step (up to `budget`, the caller's per solve), then the mesh as it stands (no upkeep).  Where
// the film is pinched between the object and the wall closer than an edge, each remeshing
// between sweeps restarts Newton on a mesh whose angles no remeshing can open, which eats a
// step's budget.
template <class Solve>
SolveStatus follow_branch(Film& f, double length, const ContinuationOptions& co, int finish_attempts, int budget,
                          SolverOptions step_opt, SolverOptions last_opt, SolveReport& rep, Solve solve) {
  double s = 0.0, ds = std::min(1.0, co.first_step / length);
  SolveStatus last_failure = SolveStatus::MaxIterations;
  int finish = 0;
  while (s < 1.0) {
    const double s1 = std::min(1.0, s + ds);
    const Film saved = f;
    SolveReport step;
    const SolveStatus st = solve(s1, s1 == 1.0 ? last_opt : step_opt, step);
    add_work(rep, step);
    if (std::getenv("SQFILM_DEBUG"))
      std::fprintf(stderr, "continuation s=%.6f ds=%.3e (contact move %.2e): %s in %d iterations, %d upkeeps\n", s1, ds,
                   ds * length, status_text(st), step.iterations, step.upkeeps);
    if (st == SolveStatus::Converged) {
      s = s1;
      ++rep.continuation_steps;
      if (step.iterations <= co.easy_iterations) ds = std::min(ds * co.grow, co.max_step / length);
      if (step.iterations > co.hard_iterations) ds *= co.slow_down;
      continue;
    }
    f = saved;
    last_failure = st;
    ds *= co.shrink;
    if (ds * length >= co.min_step) continue;
    if (st == SolveStatus::LoopCollapsed || finish >= finish_attempts || !step_opt.upkeep)
      return last_failure == SolveStatus::LoopCollapsed ? SolveStatus::LoopCollapsed : SolveStatus::BranchEnded;
    ++finish;
    for (SolverOptions* o : {&step_opt, &last_opt}) {
      if (finish == 1) {
        o->max_iterations = std::min(budget, 2 * o->max_iterations);
      } else {
        o->upkeep = false;
        o->sweep_iterations = o->max_iterations;
      }
    }
    ds = std::min(1.0, co.first_step / length);
  }
  return SolveStatus::Converged;
}

}  // namespace

SolveStatus continue_to_pose(Film& f, const Vec3& c1, const Mat3& R1, const SolverOptions& opt,
                             const ContinuationOptions& co, SolveReport& rep) {
  const Vec3 c0 = f.object().centre();
  const Mat3 R0 = f.object().rotation();
  const double length = contact_displacement(f, c1, R1);
  SolverOptions step_opt = step_options(opt, co);
  // Each step starts with the upkeep the last one's mesh asks for: no second solve per step.
  // The last step remeshes as the caller's options say.
  const SolverOptions last_opt = step_opt;
  step_opt.upkeep_policy.after_convergence = false;
  const auto solve_at = [&](double s, const SolverOptions& o, SolveReport& step) {
    Vec3 c = c1;
    Mat3 R = R1;
    if (s < 1.0) pose_between(c0, R0, c1, R1, s, c, R);
    detail::SolveWorkspace ws;
    return detail::warm_solve(f, c, R, o, ws, step);
  };
  if (!(length > 0.0)) {
    SolveReport step;
    const SolveStatus st = solve_at(1.0, step_opt, step);
    add_work(rep, step);
    return st;
  }
  return follow_branch(f, length, co, co.finish_attempts, opt.max_iterations, step_opt, last_opt, rep, solve_at);
}

Mat3 symmetric_start_rotation(int lam, const Mat3& R) {
  if (lam == 2) return R;
  // The 24 proper signed permutations: maximise trace(S^T R), i.e. the smallest angle R S^T.
  Mat3 best = Mat3::Identity();
  double best_trace = -1e300;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Mat3 S = Mat3::Zero();
      for (int i = 0; i < 3; ++i) S(i, p[i]) = (signs >> i & 1) ? -1.0 : 1.0;
      if (S.determinant() < 0) continue;
      const double tr = (S.transpose() * R).trace();
      if (tr > best_trace) {
        best_trace = tr;
        best = S;
      }
    }
  return best;
}

namespace {

// The sizing `levels` halvings coarser: every length doubled that many times, the grading length
// (edge_near / growth) kept, so that the coarse film and its refinements are one mesh family.
Sizing coarser(const Sizing& s, int levels) {
  Sizing c = s;
  const double k = std::ldexp(1.0, levels);
  c.edge_near *= k;
  c.edge_far *= k;
  c.edge_min *= k;
  c.growth *= k;
  return c;
}

// The film remeshed to the sizing s by one upkeep with the options u, then its loops spaced
// evenly again.
void remesh_to(Film& f, const Sizing& s, const UpkeepOptions& u, SolveReport& rep) {
  f.set_sizing(s);
  ++rep.upkeeps;
  upkeep(f, u);
  detail::even_out_loop(f, f.object_loop());
  detail::even_out_loop(f, f.wall_loop());
}

// One level finer: every edge split once (boundary midpoints on their surfaces), then flips and
// averaging.  Splitting only the edges beyond the upkeep's threshold would leave the shorter
// coarse edges whole: the refined film would be coarser than the mesher's at the same sizing (a
// quarter fewer faces at edge 0.04), and a different mesh family at each level breaks the
// convergence under refinement (the sphere's area at 0.08 / 0.04 / 0.02 then converges at order
// 0.4 instead of 2.0).
void refine_to(Film& f, const Sizing& s, const SolverOptions& opt, SolveReport& rep) {
  UpkeepOptions every_edge = opt.upkeep_options;
  every_edge.split_ratio = 0.0;
  every_edge.collapse = false;
  remesh_to(f, s, every_edge, rep);
}

}  // namespace

SolveStatus continue_contact_angle(Film& f, double theta, const SolverOptions& opt, const ContinuationOptions& co,
                                   SolveReport& rep) {
  const double theta0 = f.contact_angle();
  const double length = std::abs(theta - theta0) * f.object().r_s();
  if (!(length > 0.0)) return SolveStatus::Converged;
  const SolverOptions step_opt = step_options(opt, co);
  return follow_branch(f, length, co, 0, opt.max_iterations, step_opt, step_opt, rep, [&](double s, const SolverOptions& o, SolveReport& step) {
    f.set_contact_angle(s == 1.0 ? theta : theta0 + s * (theta - theta0));
    detail::SolveWorkspace ws;
    return detail::run_sweeps(f, o, ws, step);
  });
}

Film attached_by_continuation(const Cylinder& wall, const SuperQuadric& object, double rest_height,
                              double target_volume, const Sizing& sizing, const SolverOptions& opt,
                              SolveReport& rep, double contact_angle) {
  if (!(contact_angle > 0.0 && contact_angle < M_PI))
    throw Error("contact_angle must be in (0, pi) rad, got " + std::to_string(contact_angle));
  const auto t0 = std::chrono::steady_clock::now();
  const ContinuationOptions& co = opt.continuation;
  const double mid = rest_height;
  const Mat3 R_start = symmetric_start_rotation(object.is_sphere() ? 2 : 0, object.rotation());
  const double band = flat_band(object.moved(Vec3(0.0, 0.0, mid), R_start), co.start_slope);
  const Vec3 above(object.centre().x(), object.centre().y(), std::clamp(object.centre().z(), mid - band, mid + band));
  // Next to the wall (an object that slides along it) the start is moved towards the axis until
  // it clears the wall by wall_clearance: turning the object sweeps its far corners outwards,
  // through the film between it and the wall, and even unturned, the plane's cut of an object
  // closer to the wall than an edge is not a film the mesher can build.
  const Vec3 c_start = turning_centre(wall, object, above, R_start, object.rotation(), co.wall_clearance);
  const SuperQuadric start = object.moved(c_start, R_start);
  if (start.max_radius() >= wall.radius)  // turning_centre gave the axis: even there it touches the wall
    throw Error("the object does not fit in the tube: on its axis it reaches out to " +
                std::to_string(start.max_radius()) + ", the wall's radius is " + std::to_string(wall.radius));
  // Coarse to fine: the path is followed on a mesh up to coarse_edge, then refined level by
  // level at the pose (the fine film starts from the coarse one's shape, a few Newton steps away).
  int levels = 0;
  if (opt.upkeep)
    while (sizing.edge_near * std::ldexp(1.0, levels + 1) <= co.coarse_edge * (1.0 + 1e-9)) ++levels;
  // The path is followed without the curvature's refinement, which is added at the pose: along
  // the path the contact line sweeps over the object's rounded edges and corners, where the
  // refinement would remesh the film next to it at every step (and the continuation would take
  // the remeshing's failures for the branch's end).  With the upkeep off the mesh is the caller's.
  validate(opt.upkeep_policy);
  const bool refine_at_pose = opt.upkeep && sizing.curvature_angle > 0.0;
  Sizing path_sizing = sizing;
  if (refine_at_pose) path_sizing.curvature_angle = 0.0;
  Film f = make_attached_film(wall, start, mid, target_volume, coarser(path_sizing, levels));
  // The Delaunay mesher refines the hole's edges below the target and its triangles are only as
  // good as its angle bound: upkeep passes (collapses, flips, averaging) until the connectivity
  // settles make them as regular as the warm path keeps them.  The averaging's boundary sliding
  // evens the contact loop's spacing only slowly, and an uneven loop is what breaks a symmetric
  // film's symmetry (torques of 1e-3 of the force): the loops are evened out in one go, and the
  // interior follows by a few more averaging passes.
  if (opt.upkeep) {
    for (int pass = 0; pass < 4; ++pass) {
      ++rep.upkeeps;
      if (!upkeep(f, opt.upkeep_options).topology_changed() && pass > 0) break;
    }
    detail::even_out_loop(f, f.object_loop());
    detail::even_out_loop(f, f.wall_loop());
    vertex_average(f, VertexAverageOptions{co.start_smoothing, opt.upkeep_options.smooth_relax});
    equiangulate(f);
  }
  SolverOptions o = opt;
  o.fallback.substeps = false;
  o.fallback.fixed_mesh = false;
  o.fallback.descent_flow = false;
  // The path is followed by Newton whatever the caller's method: the continuation needs its
  // predictor and step control; the caller's own solve at the pose uses its method.
  o.method = Method::Newton;
  // The start is an equilibrium up to the chord polygons: settle it on its mesh.
  f.reset_cone_reference();
  {
    detail::SolveWorkspace ws;
    SolveReport settle;
    const SolveStatus st = detail::run_sweeps(f, o, ws, settle);
    add_work(rep, settle);
    if (st != SolveStatus::Converged) {
      f.set_sizing(sizing);  // a later solve of the returned film works to the caller's sizing
      detail::finish_report(f, st, rep, t0);
      return f;
    }
  }
  SolveStatus st = continue_contact_angle(f, contact_angle, o, co, rep);
  if (st == SolveStatus::Converged) st = continue_to_pose(f, c_start, object.rotation(), o, co, rep);
  if (st == SolveStatus::Converged) st = continue_to_pose(f, object.centre(), object.rotation(), o, co, rep);
  // Each level (and then the curvature's refinement) solves at the pose on its mesh.  Where the
  // coarser branch ended short of the pose (its fold is a little off the finer mesh's), the finer
  // mesh goes on from there.
  const auto settle_at_pose = [&]() {
    detail::SolveWorkspace ws;
    SolveReport step;
    const SolveStatus at = detail::run_sweeps(f, o, ws, step);
    add_work(rep, step);
    if (at != SolveStatus::Converged) return at;
    if (st == SolveStatus::BranchEnded) return continue_to_pose(f, object.centre(), object.rotation(), o, co, rep);
    return st;
  };
  for (int level = levels - 1; level >= 0; --level) {
    if (st != SolveStatus::Converged && st != SolveStatus::BranchEnded) break;
    refine_to(f, coarser(path_sizing, level), o, rep);
    st = settle_at_pose();
  }
  if (refine_at_pose && (st == SolveStatus::Converged || st == SolveStatus::BranchEnded)) {
    // The mesh asks for upkeep only well beyond the curvature's targets (UpkeepPolicy::
    // curvature_slack): one upkeep starts the refinement here, as a warm pose's would (it splits
    // an edge once; the solve's upkeeps after convergence split what is still too long).  A
    // branch that ended short of the pose on the path's mesh goes on from there on this one.
    remesh_to(f, sizing, opt.upkeep_options, rep);
    st = settle_at_pose();
  }
  f.set_sizing(sizing);  // also where a level failed: a later solve works to the caller's sizing
  detail::finish_report(f, st, rep, t0);
  return f;
}

}  // namespace sqfilm
