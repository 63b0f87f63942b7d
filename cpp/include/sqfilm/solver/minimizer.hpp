// Constrained area minimisation of the film: boundary vertices slide on their surfaces, the lower
// bubble keeps its volume (multiplier = pressure jump).  Two methods:
//  * Newton on normal displacements (fast path, solver/newton.hpp): exact Hessian of the
//    Lagrangian, the volume constraint by a Schur complement, an inertia-correcting sparse LDL^T
//    and a line search on an augmented-Lagrangian merit function;
//  * projected gradient with Polak-Ribiere conjugate directions (reference method).
// A solve runs sweeps: Newton on a fixed mesh, then mesh upkeep only when the mesh asks for it
// (an edge off its target length, a small angle) or when the face guard stopped a step.
//
// equilibrate_at moves the object to a new pose first and predicts the new film (the first-order
// response of the equilibrium to the pose change, solver/predictor.hpp); when that warm solve
// fails it climbs a ladder of strategies (sub-steps of the pose change by continuation, then the
// descent flow that tells a hard solve from a vanished attached state).
#pragma once
#include <Eigen/SparseCore>
#include <cstdint>
#include <string>

#include "sqfilm/film/film.hpp"
#include "sqfilm/solver/continuation.hpp"
#include "sqfilm/solver/newton.hpp"
#include "sqfilm/solver/predictor.hpp"
#include "sqfilm/film/upkeep.hpp"

namespace sqfilm {

enum class Method { Newton = 0, Gradient = 1 };
// BranchEnded: a continuation could not follow the attached state to the pose (its step shrank
// below ContinuationOptions::min_step: the state ends at a fold before the pose).
enum class SolveStatus { Converged = 0, MaxIterations = 1, LoopCollapsed = 2, Stalled = 3, BranchEnded = 4 };
// Which rung of equilibrate_at's ladder produced the result.
enum class Strategy { Direct = 0, Warm = 1, Substeps = 2, DescentFlow = 3, FixedMesh = 4 };

// When the mesh asks for upkeep between two sweeps: an edge longer than 1.1 split_ratio times its
// target (UpkeepOptions; curvature_slack times that where the curvature sets the target), an
// interior edge between two boundary vertices, or a triangle angle below min_angle_deg.
struct UpkeepPolicy {
  double min_angle_deg = 20.0;  // UpkeepOptions::needle_angle_deg is the same by default
  // A converged film whose mesh asks for upkeep is remeshed and solved again.  Off, it is
  // returned as it is unless an angle fell below hard_min_angle_deg: a continuation step or a
  // warm pose starts with the upkeep anyway, at no extra solve.
  bool after_convergence = true;
  double hard_min_angle_deg = 15.0;
  // A warm pose whose prediction asks for upkeep is remeshed before the corrector, which then
  // factorises once, on the new mesh (after convergence the upkeep costs a second factorisation).
  bool on_prediction = true;
  // A warm solve first spaces the contact loop's vertices evenly along it: the solver moves them
  // across the loop only, and an unevenly spaced loop is the main source of the mesh's spurious
  // torques (1e-3 of the force when its chords vary by 20 %).
  bool even_loops = true;
  // Where the curvature sets an edge's target (Sizing::curvature_angle), the mesh asks for upkeep
  // only at curvature_slack times the length it asks at elsewhere.  The curvature is estimated
  // from the turn between neighbouring faces, the largest over a vertex's edges, and that
  // estimate moves by 10-20 % as the solve after an upkeep settles the new triangles: asked at
  // the split length of it, a remeshed film would ask again at once, for another edge, and a pose
  // would remesh up to four times in a row.  The upkeep itself, when it runs, still refines to the
  // curvature's targets.  At least 1.
  double curvature_slack = 1.3;
};

// Throws Error naming the field and its range unless the policy is one the solver can follow.
void validate(const UpkeepPolicy& p);

// The ladder equilibrate_at climbs when the warm solve of a pose fails.
struct FallbackOptions {
  // Sub-steps: continue from the previous pose to the new one with step control.
  bool substeps = true;
  // Newton at the new pose on the mesh as it stands (no upkeep, every iteration in one sweep).
  // Near detachment, and more so with the object against the tube wall, the contact loop runs
  // fast over the object and the remeshing between sweeps can keep moving the discrete
  // equilibrium by more than the sweep tolerance, where the mesh itself is good.  Tried again
  // after a descent flow that ends neither settled nor collapsed (a film pinched against the
  // tube's base or wall descends slowly), from where the flow brought the film.
  bool fixed_mesh = true;
  // Descent flow at the new pose: the gradient method until it converges or the contact loop
  // collapses (the attached state is gone: detachment).
  bool descent_flow = true;
  // The flow past the fold to the loop's collapse is slow where the film is nearly critical: it
  // took up to 2342 iterations on the stress set's descents (dz = 0.02), and about 4000 past the
  // fold of a flat cube at an obtuse contact angle (the film pinching above the loop); 5000
  // leaves some room.
  int flow_max_iterations = 5000;
};

struct SolverOptions {
  Method method = Method::Newton;
  double tol_area_rel = 1e-9;  // relative area change of the last step (and between sweeps)
  double tol_grad = 1e-7;  // max |projected gradient| / vertex area (a curvature residual)
  double tol_volume_rel = 1e-11;  // |V - V_t| / V_t at convergence
  int max_iterations = 400;  // iterations over all sweeps, Newton or gradient (a flow needs ~20x more: set it)
  int sweep_iterations = 10;  // Newton iterations on one mesh before upkeep is forced (x 20 for a flow)
  int max_sweeps = 60;
  int stall_retries = 3;  // a failed line search is retried with a larger shift this many times
  // The Newton directions (the film's normals, projected onto the constraint surfaces at boundary
  // vertices) are those where the Hessian in use was assembled, and are renewed with it: the
  // Newton model is that of the area along fixed directions.  Re-aiming them at every step would
  // add the tangential gradient's projection onto the turned normals, an error of first order in
  // the step that slows the last steps to linear convergence (a contraction of ~1e-3 per step on
  // the lam = 10 descent, where a warm pose then needed a third step one time in five).
  // Simplified Newton: after a factorisation, up to reuse_steps further steps reuse it instead of
  // assembling and factorising anew, as long as each step cut the residual by reuse_contraction.
  int reuse_steps = 2;
  double reuse_contraction = 0.1;
  double jiggle = 0.0;  // random normal displacement at the start, in units of the local edge
  std::uint64_t seed = 0;
  bool upkeep = true;
  UpkeepOptions upkeep_options;
  UpkeepPolicy upkeep_policy;
  RegularisationOptions regularisation;
  LineSearchOptions line_search;
  PredictorOptions predictor;
  FallbackOptions fallback;
  ContinuationOptions continuation;
  double collapse_length_factor = 2.5;  // loop shorter than this * edge_near: collapsed
  // The gradient method (the descent flow past a fold among them) also ends as collapsed where
  // the film's narrowest neck around the loop (film/neck.hpp) is that short: at an obtuse contact
  // angle the film pinches off above the loop instead of the loop shrinking to nothing, and a
  // neck narrower than the edges leaves the flow nowhere to go.  Newton does not test it (a
  // pinching film has no equilibrium for it to converge to: the ladder ends in the flow).
  bool neck_pinch = true;
};

// Where a solve spent its time (seconds of the solving thread's CPU time).
struct SolveTimings {
  double evaluate = 0.0, assemble = 0.0, factorise = 0.0, upkeep = 0.0, predictor = 0.0;
};

struct SolveReport {
  SolveStatus status = SolveStatus::MaxIterations;
  Strategy strategy = Strategy::Direct;
  std::string reason;
  // Newton / gradient iterations over all sweeps, with the predictor's when it factorised (a
  // predictor that solves with the film's last factorisation is one solve, no iteration).
  int iterations = 0;
  int predictor_steps = 0;  // of which the predictor's (one linear solve each, solver/predictor.hpp)
  int gradient_evaluations = 0;  // film evaluations (area, volume and their gradients)
  int factorisations = 0;
  int sweeps = 0;
  int upkeeps = 0;  // upkeep passes run
  bool upkeep_futile = false;  // an upkeep left the mesh asking for more: no more asked for
  int continuation_steps = 0;
  double area = 0.0, volume = 0.0, dp = 0.0, residual = 0.0, seconds = 0.0;
  SolveTimings timings;
};

// Equilibrates the film at its object's current pose.
SolveReport equilibrate(Film& film, const SolverOptions& opt);
// Moves the object to (centre, R) and equilibrates the film there, warm from its current state.
SolveReport equilibrate_at(Film& film, const Vec3& centre, const Mat3& R, const SolverOptions& opt);

// The reduced Hessian of the Lagrangian A - mu V along newton_directions (dense, for small films
// only: tests).
Eigen::MatrixXd newton_hessian(const Film& film, double mu);
// The same reduced Hessian, sparse (for linear responses of an equilibrium, see consistency.hpp).
Eigen::SparseMatrix<double> newton_hessian_sparse(const Film& film, double mu);

const char* status_text(SolveStatus s);

}  // namespace sqfilm
