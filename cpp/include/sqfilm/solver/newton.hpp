// The Newton model of the constrained area minimisation, in named steps:
//  * reduce: one unknown per vertex, the displacement along the film normal (projected onto the
//    constraint's tangent plane at boundary vertices); the gradients of area and volume along it;
//  * ReducedHessian: the exact Hessian of the Lagrangian A - mu V in those unknowns, assembled into
//    a sparsity pattern that is built once per mesh connectivity;
//  * KktFactorisation: LDL^T of the mass-scaled Hessian with inertia correction (IPOPT's rule: shift
//    by delta M until the reduced Hessian on the volume constraint's tangent space is positive
//    definite), and the KKT step by a Schur complement on the one volume constraint;
//  * line_search: backtracking on an augmented-Lagrangian merit function, with a guard that keeps
//    the step from folding or crushing triangles.
#pragma once
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <cstdint>
#include <vector>

#include "sqfilm/film/film.hpp"

namespace sqfilm {

using SpMat = Eigen::SparseMatrix<double>;

// Inertia correction of the KKT matrix, in units of the mean diagonal of the mass-scaled Hessian.
struct RegularisationOptions {
  double first = 1e-4;  // the first shift tried when none was needed before
  double minimum = 1e-12;  // a remembered shift never starts below this
  double maximum = 1e6;  // give up (the step falls back to a scaled gradient step)
  double increase_first = 100.0;  // growth of the shift while the inertia is wrong, first time
  double increase = 8.0;  // ... after a shift had been needed before
  double decrease = 1.0 / 3.0;  // the next iteration starts from the last shift times this
  // Always added: a flat film in the tube has an exact zero mode (the vertical shift, which only
  // the volume constraint removes); the floor makes its pivot positive on purpose, so that the
  // inertia test does not turn on round-off (which differs between two orderings of one mesh).
  double floor = 1e-9;
  double tiny_pivot = 1e-12;  // |pivot| below this (same units) counts as zero (singular)
};

struct LineSearchOptions {
  double armijo = 1e-4;  // sufficient decrease of the merit function
  double backtrack = 0.5;
  int max_backtracks = 16;
  // A merit change below roundoff * area is round-off: such a step is accepted when the predicted
  // decrease is as small (the end of a quadratically converging solve).
  double roundoff = 1e-13;
  // Face guard: a trial point is refused when a face turns by more than acos(face_turn_cos), or
  // its shape quality (4 sqrt 3 area / sum l^2) falls below face_quality while losing more than
  // a factor quality_loss of its start value.  Tangential quality is the upkeep's job.
  double face_turn_cos = 0.5;
  double face_quality = 0.15;
  double quality_loss = 0.7;
};

// The reduced first-order model at one film state.
struct ReducedModel {
  RowMatX3d D;  // unit direction of each vertex's unknown
  VecXd g, b, M;  // dA/dt, dV/dt, lumped vertex areas
  double area = 0.0, volume = 0.0;
  double volume_error = 0.0;  // V_target - V
  double mu_ls = 0.0;  // least-squares multiplier (mass weighted)
  double residual = 0.0;  // max_v |g - mu_ls b| / M_v: a mean-curvature residual
};

RowMatX3d newton_directions(const Film& film);
// The same from given film normals (projected onto the constraint's tangent plane at boundary vertices).
RowMatX3d newton_directions(const Film& film, const RowMatX3d& normals);
ReducedModel reduce(const Film& film, const FilmEval& eval);
// reduce with the directions D held fixed (finite differences of the model along a pose change).
ReducedModel reduce_along(const Film& film, const FilmEval& eval, const RowMatX3d& D);

// The Hessian of A - mu V in the reduced unknowns.  The sparsity (vertex adjacency and diagonal)
// and the map from each face's 3 x 3 block into it are built once per connectivity; assembling
// only accumulates values.  The film triangles' blocks are closed-form; the boundary terms'
// (contact sliver, cap and cone volumes, wall gaps: functions of a boundary vertex and its two
// neighbours) are differences of their analytic gradients, exact to about 1e-7 relative whatever
// those terms are; the constraint surfaces' curvature adds -kappa (grad L . s) on the diagonal.
class ReducedHessian {
 public:
  // Rebuilds the pattern when the film's faces changed.
  void assemble(const Film& film, const FilmEval& eval, const RowMatX3d& D, double mu);
  const SpMat& matrix() const { return H_; }

 private:
  void build_pattern(const Film& film);
  template <class Gradient>
  void add_ring_hessian(const std::vector<int>& ring, const RowMatX3d& X, const RowMatX3d& D, double* val,
                        size_t slot0, Gradient gradient) const;
  SpMat H_;
  RowMatX3i faces_;  // the connectivity the pattern was built for
  std::vector<int> face_slots_;  // 9 value indices per face
  std::vector<int> diag_slots_;
  std::vector<int> ring_slots_;  // 2 per boundary edge (ab, ba): the object's loop, then the wall's
  std::vector<int> loop_vertices_, wall_vertices_;  // the boundary loops the pattern was built for
};

// LDL^T of S (H + delta M) S with S = M^-1/2: the mass scaling makes one shift delta act on
// every vertex alike, whatever its size.
struct Inertia {
  int negative = 0, tiny = 0;
};

class KktFactorisation {
 public:
  // Factorises H + delta M with the smallest delta of IPOPT's sequence for which the KKT matrix
  // [[H, b], [b^T, 0]] has the inertia of a minimum (n positive, one negative).  Returns false if
  // even delta = maximum fails.  `remembered` carries the last shift from step to step.
  // The symbolic analysis is redone only when H's pattern differs from the last one.
  bool factorise(const SpMat& H, const VecXd& M, const VecXd& b, const RegularisationOptions& o,
                 double& remembered);
  // Factorises H + delta M at exactly the given shift (no inertia search): rebuilding a
  // factorisation whose shift is known.  False if its inertia is not that of a minimum.
  bool factorise_with_shift(const SpMat& H, const VecXd& M, const VecXd& b, const RegularisationOptions& o,
                            double delta);
  // Solution of (H + delta M) x = y.
  VecXd solve(const VecXd& y) const;
  double shift() const { return delta_; }  // in the units of RegularisationOptions
  double scale() const { return scale_; }
  int factorisations() const { return count_; }
  bool valid() const { return valid_; }
  void invalidate() {
    valid_ = false;
    token_ = 0;
  }
  // Names the factorisation held: unique to each successful factorisation in the process (0: none),
  // so that a film can tell whether the factorisation of its last linearisation is still the one
  // held (Film::Linearisation).
  std::uint64_t token() const { return valid_ ? token_ : 0; }
  const Inertia& inertia() const { return inertia_; }

 private:
  bool factorise_at(double delta);
  void prepare(const SpMat& H, const VecXd& M, const VecXd& b, const RegularisationOptions& o);
  bool same_pattern(const SpMat& A) const;
  Eigen::VectorXi outer_, inner_;  // the pattern of the last analysis
  Eigen::SimplicialLDLT<SpMat> ldlt_;
  SpMat A_;  // the scaled matrix S H S
  VecXd s_;  // S
  VecXd w_;  // (H + delta M)^-1 b of the last factorisation
  double bw_ = 0.0;
  double delta_ = 0.0, scale_ = 1.0, tiny_ = 1e-12, floor_ = 0.0;
  Inertia inertia_;
  int count_ = 0;
  std::uint64_t token_ = 0;
  bool analysed_ = false, valid_ = false;
  const VecXd* b_ = nullptr;
};

// The KKT step: (H + delta M) t - dmu b = -r, b . t = volume_error.
struct KktStep {
  VecXd t;
  double dmu = 0.0;
  double curvature = 0.0;  // t^T (H + delta M) t
};
KktStep kkt_step(const KktFactorisation& K, const VecXd& r, const VecXd& b, double volume_error);

// Moves every vertex v to P_v(X0_v + t_v D_v) (P: projection onto its constraint surface).
void displace(Film& film, const RowMatX3d& X0, const RowMatX3d& D, const VecXd& t);

// Whether no face of `film` turned or was crushed relative to positions X0 (see LineSearchOptions).
bool faces_intact(const Film& film, const RowMatX3d& X0, const LineSearchOptions& o);

// Merit function A - mu (V - V_t) + rho/2 (V - V_t)^2.
struct Merit {
  double mu = 0.0, rho = 0.0;
  double operator()(double area, double volume, double target) const {
    const double c = volume - target;
    return area - mu * c + 0.5 * rho * c * c;
  }
};

struct LineSearchResult {
  double alpha = 0.0;  // 0: no acceptable step (the film is back at X0)
  bool face_limited = false;  // some trial was refused by the face guard
  FilmEval eval;  // the accepted point's evaluation (with gradients)
  int evaluations = 0;
};
// Backtracking from alpha = 1 along t (directions D) from the film's current positions.
// `slope` is the merit's directional derivative (negative).
LineSearchResult line_search(Film& film, const RowMatX3d& D, const VecXd& t, const Merit& merit,
                             double merit0, double slope, const LineSearchOptions& o);

}  // namespace sqfilm
