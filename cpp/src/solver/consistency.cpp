#include "sqfilm/solver/consistency.hpp"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <utility>

#include "sqfilm/geometry/interpolation_error.hpp"
#include "sqfilm/solver/minimizer.hpp"
#include "sqfilm/solver/newton.hpp"
#include "workspace.hpp"

namespace sqfilm {

namespace {

Mat3 axis_rotation(int k, double a) {
  return Eigen::AngleAxisd(a, Vec3::Unit(k)).toRotationMatrix();
}

// The equilibrium's reduced Hessian (factorised) and multiplier.
struct ResponseModel {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>& ldlt;
  double mu = 0.0;
};

// The factorisation and the pattern its fill-reducing ordering was computed for, kept per thread
// from one correction to the next (a fall corrects every pose, mostly on one connectivity): the
// ordering is a function of the pattern alone, so keeping it changes no result.
struct ResponseFactorisation {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  std::vector<int> outer, inner;
  bool factorise(const Eigen::SparseMatrix<double>& H) {
    const int* o = H.outerIndexPtr();
    const int* i = H.innerIndexPtr();
    const bool same = outer.size() == static_cast<size_t>(H.outerSize()) + 1 &&
                      inner.size() == static_cast<size_t>(H.nonZeros()) && std::equal(outer.begin(), outer.end(), o) &&
                      std::equal(inner.begin(), inner.end(), i);
    if (!same) {
      ldlt.analyzePattern(H);
      outer.assign(o, o + H.outerSize() + 1);
      inner.assign(i, i + H.nonZeros());
    }
    ldlt.factorize(H);
    return ldlt.info() == Eigen::Success;
  }
};

ResponseFactorisation& thread_response_factorisation() {
  thread_local ResponseFactorisation F;
  return F;
}

// The opposite-vertex table of the last connectivity corrected on this thread: a fall corrects
// pose after pose on one mesh, and building the table costs more than the excess it serves.
const RowMatX3i& thread_opposite_vertices(const RowMatX3i& F, int n_vertices) {
  thread_local RowMatX3i faces, opposite;
  thread_local int vertices = -1;
  if (vertices != n_vertices || faces.rows() != F.rows() || faces != F) {
    vertices = -1;  // no key until the table and its faces are both in place (a copy may throw)
    opposite = face_opposite_vertices(F, n_vertices);
    faces = F;
    vertices = n_vertices;
  }
  return opposite;
}

VecXd along(const RowMatX3d& G, const RowMatX3d& D) { return (G.array() * D.array()).rowwise().sum(); }

// One constrained Newton step of `moved` along its normal directions with the base film's
// factorisation, up to the volume error: t = -u + dmu w, with u = H^-1 r, w = H^-1 b and dmu
// chosen so that the step meets the target volume V_t + dV to first order.  Taken apart so that
// films at the same positions (the base film and its volume response) share the evaluation and
// the two solves.
struct ResponseStep {
  RowMatX3d D;
  VecXd b, u, w;
  double target = 0.0, volume = 0.0;  // V_t and V at the step's film
  ResponseStep(const ResponseModel& m, const Film& moved) : ResponseStep(m, moved, newton_directions(moved), moved.evaluate(true)) {}
  // The same from the film's directions and evaluation where they are at hand.
  ResponseStep(const ResponseModel& m, const Film& moved, RowMatX3d directions, const FilmEval& e)
      : D(std::move(directions)) {
    b = along(e.grad_volume, D);
    const VecXd r = along(e.grad_area, D) - m.mu * b;
    target = moved.target_volume();
    volume = e.volume;
    u = m.ldlt.solve(r);
    w = m.ldlt.solve(b);
  }
  // The positions after the step, with the target volume raised by dV.
  RowMatX3d apply(const Film& moved, double dV) const {
    const double verr = target + dV - volume;
    const double dmu = (verr + b.dot(u)) / b.dot(w);
    const VecXd t = -u + dmu * w;
    RowMatX3d X = moved.X();
    for (Vertex v : moved.mesh().vertices()) {
      const int i = v.idx();
      X.row(i) = moved.project(v, X.row(i).transpose() + t[i] * D.row(i).transpose()).transpose();
    }
    return X;
  }
};

// First-order equilibrium of `moved` (the base film after a pose change, or the base film itself
// with target volume V_t + dV), reached the way the solver reaches it: constrained Newton steps
// along the current film's normal directions, here all with the base film's factorisation (a
// chord method), the first from `first` (that step computed for `moved` as it is).  The
// directions matter at first order: the discrete area is not stationary under tangential moves,
// so equilibria along the base film's directions and along the moved film's own differ by
// O(step).  Two steps reproduce a full re-solve to 1e-5 of the step; one gives corrections within
// 5e-4 of two steps' (CorrectionOptions::response_steps).
RowMatX3d respond(const ResponseModel& m, const Film& film, const ResponseStep& first, double dV, int steps) {
  RowMatX3d X = first.apply(film, dV);
  if (steps < 2) return X;
  Film moved = film;
  for (int it = 1; it < steps; ++it) {
    moved.set_positions(X);
    X = ResponseStep(m, moved).apply(moved, dV);
  }
  return X;
}

}  // namespace

Correction consistency_correction(const Film& film, const CorrectionOptions& opt) {
  Correction c;
  if (!film.attached()) return c;
  // The excess estimate is derived for a film that meets the object at a right angle; at another
  // angle its boundary terms are not known, and a silent wrong correction is worse than none.
  if (film.wetting() != 0.0)
    throw Error("consistency_correction: only for contact_angle = pi/2 (the film meets the object at a right angle)");
  if (!(opt.step > 0) || !(opt.volume_step > 0)) throw Error("consistency_correction: steps must be > 0");
  if (opt.response_steps < 1) throw Error("consistency_correction: response_steps must be >= 1");
  const RowMatX3i& F = film.faces();
  const RowMatX3i& opp = thread_opposite_vertices(F, film.n_vertices());
  c.excess = interpolation_excess(film.X(), F, opp);

  // The cone-volume reference rebased at this loop, which the perturbed copies carry along (Film::
  // set_object_pose): their strips from it are then as narrow as their moves, and as accurate
  // (a reference far from the loop would give each copy a wide strip whose quadrature error,
  // ~1e-11, the difference quotients below would amplify by 1/step).  The reference's own value
  // enters every response alike and drops out of the differences.  The film keeps the rebased
  // reference (a cache: its value changes only at quadrature level).
  film.rebase_cone_reference();
  ResponseFactorisation& factorisation = thread_response_factorisation();
  ResponseModel m{factorisation.ldlt, film.pressure_jump()};
  // One evaluation and one set of directions serve the Hessian and the base film's own response.
  const FilmEval base_eval = film.evaluate(true);
  RowMatX3d base_directions = newton_directions(film);
  {
    // The solver's per-thread Hessian, whose pattern the film's connectivity already built.
    ReducedHessian& H = detail::thread_hessian();
    H.assemble(film, base_eval, base_directions, m.mu);
    if (!factorisation.factorise(H.matrix()))
      throw Error("consistency_correction: the reduced Hessian is singular");
  }

  // Forward differences from the base film's own response (which carries its small residual
  // into every perturbed state alike); see CorrectionOptions::step for their error.
  const double h = opt.step;
  auto excess_from = [&](const Film& moved, const ResponseStep& first, double dV) {
    return interpolation_excess(respond(m, moved, first, dV, opt.response_steps), F, opp);
  };
  auto excess_at = [&](const Film& moved) { return excess_from(moved, ResponseStep(m, moved), 0.0); };
  const ResponseStep base_step(m, film, std::move(base_directions), base_eval);
  const double e_base = excess_from(film, base_step, 0.0);
  const Vec3 centre = film.object().centre();
  const Mat3 R = film.object().rotation();
  // The object moves; its contact vertices are projected onto it from where they are instead of
  // being carried along: carried, they would slide along the contact line (all of them, for a
  // rotation) and shear the mesh next to it, which changes e by a mesh artefact (a turning
  // sphere would feel a torque).  The film's tangential mesh is the upkeep's, not the object's.
  auto moved_to = [&](const Vec3& c1, const Mat3& R1) {
    Film moved = film;
    moved.set_object_pose(c1, R1);
    moved.set_positions(film.X());
    moved.project_boundary();
    return moved;
  };
  for (int k = 0; k < 3; ++k) {
    c.force[k] = (excess_at(moved_to(centre + h * Vec3::Unit(k), R)) - e_base) / h;
    c.torque[k] = (excess_at(moved_to(centre, axis_rotation(k, h) * R)) - e_base) / h;
  }
  const double dV = opt.volume_step;
  c.dp = -(excess_from(film, base_step, dV) - e_base) / dV;
  c.area = -c.excess;
  return c;
}

Forces corrected_forces(const Film& film, const Correction& c) {
  if (!film.attached()) return film.forces();
  const LoopIntegrals li = film.loop_integrals(false, false);
  Forces f = film.forces(li);
  const double dp = film.pressure_jump() + c.dp;
  const Vec3 F = f.Fn + f.Fp + c.force, T = f.taun + f.taup + c.torque;
  f.Fp = -dp * li.vector_area_lower;
  f.taup = -dp * li.moment_lower;
  f.Fn = F - f.Fp;
  f.taun = T - f.taup;
  return f;
}

}  // namespace sqfilm
