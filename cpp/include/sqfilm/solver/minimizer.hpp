// Constrained area minimisation of the film: boundary vertices slide on their surfaces, the lower
// bubble keeps its volume (multiplier = pressure jump).  Two methods:
//  * Newton on normal displacements (fast path): one scalar per vertex along the film normal
//    (projected onto the constraint's tangent plane at boundary vertices), exact area and volume
//    Hessians, the constraint-curvature term at boundary vertices, the volume constraint by a
//    Schur complement, a sparse LDL^T factorisation (pattern reused), and a feasible line search;
//  * projected gradient with Polak-Ribiere conjugate directions (reference method).
// Tangential mesh quality is kept between Newton solves by the upkeep (sweeps).
#pragma once
#include <Eigen/SparseCore>
#include <cstdint>
#include <string>

#include "sqfilm/film/film.hpp"
#include "sqfilm/film/upkeep.hpp"

namespace sqfilm {

enum class Method { Newton = 0, Gradient = 1 };
enum class SolveStatus { Converged = 0, MaxIterations = 1, LoopCollapsed = 2, Stalled = 3 };

struct SolverOptions {
  Method method = Method::Newton;
  double tol_area_rel = 1e-9;  // relative area change between sweeps
  double tol_grad = 1e-7;  // max |projected gradient| / vertex area (a curvature residual)
  int max_iterations = 400;  // Newton iterations over all sweeps (x 20 for the gradient method)
  int sweep_iterations = 10;  // Newton iterations between two upkeeps
  int max_sweeps = 60;
  int smooth_sweeps = 3;  // sweeps that include vertex averaging
  double smooth_below_deg = 20.0;  // afterwards, average again when an angle falls below this
  int max_smoothings = 2;  // ... at most this many extra times per solve
  double jiggle = 0.0;  // random normal displacement at the start, in units of the local edge
  std::uint64_t seed = 0;
  bool upkeep = true;
  UpkeepOptions upkeep_options;
  double collapse_length_factor = 2.5;  // loop shorter than this * edge_near: collapsed
};

struct SolveReport {
  SolveStatus status = SolveStatus::MaxIterations;
  std::string reason;
  int iterations = 0;  // Newton / gradient iterations over all sweeps
  int gradient_evaluations = 0;
  int sweeps = 0;
  double area = 0.0, volume = 0.0, dp = 0.0, residual = 0.0, seconds = 0.0;
};

SolveReport equilibrate(Film& film, const SolverOptions& opt);

// The Newton model's pieces, exposed for tests: the per-vertex unknown's direction (n, 3) and the
// reduced Hessian of the Lagrangian A - mu V (dense, for small films only).
RowMatX3d newton_directions(const Film& film);
Eigen::MatrixXd newton_hessian(const Film& film, double mu);
// The same reduced Hessian, sparse (for linear responses of an equilibrium, see consistency.hpp).
Eigen::SparseMatrix<double> newton_hessian_sparse(const Film& film, double mu);

}  // namespace sqfilm
