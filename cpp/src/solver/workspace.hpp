// State shared by the pieces of one solve (minimizer.cpp, predictor.cpp, continuation.cpp): the
// Hessian pattern and its factorisation, the multiplier and the remembered shifts, and the
// evaluation of the film's current positions when one is at hand.  Private to the solver.
#pragma once
#include <chrono>
#include <ctime>
#include <limits>

#include "sqfilm/solver/minimizer.hpp"

namespace sqfilm::detail {

// The Hessian pattern and the factorisation (with its symbolic analysis) are kept per thread
// from one solve to the next: the next pose, a continuation step and the fallback ladder's
// retries share one connectivity, and building the pattern and the fill-reducing ordering is a
// tenth of a warm pose.  Both are functions of the connectivity alone, so keeping them changes no
// result.  (Solves on one thread run one after the other; none is nested in another's use.)
ReducedHessian& thread_hessian();
KktFactorisation& thread_factorisation();

struct SolveWorkspace {
  ReducedHessian& hessian = thread_hessian();
  KktFactorisation& kkt = thread_factorisation();
  double mu = std::numeric_limits<double>::quiet_NaN();  // the Newton multiplier (pressure jump)
  double shift = 0.0;  // the inertia correction's remembered shift
  double rho = 0.0;  // the merit function's penalty (non-decreasing within a solve)
  bool have_eval = false;  // `eval` belongs to the film's current positions
  FilmEval eval;
  // Simplified Newton (SolverOptions::reuse_steps): steps the current factorisation may still
  // serve, and the residual where the last step started.
  int reuse_left = 0;
  double last_residual = std::numeric_limits<double>::infinity();
  // The pose's first-order prediction (predictor.hpp), its multiplier and move: the solve's
  // correction from it is the next pose's path term.
  RowMatX3d first_order;
  double mu_first = 0.0;
  Vec3 dcentre = Vec3::Zero(), drotation = Vec3::Zero();
  // The film normals the Newton directions are taken from: those where the Hessian in use was
  // assembled (the first iterate's until then), and whether they are the current positions'.
  RowMatX3d normals;
  bool normals_current = false;
  // Where the last factorisation of this solve was made, for the film to keep.
  Film::Linearisation factorised;
  // The film moved outside the Newton steps (predictor, gradient sweep): the evaluation and the
  // normals are stale.
  void film_moved() {
    have_eval = false;
    normals.resize(0, 3);
    normals_current = false;
  }
  // The film's mesh or positions changed behind the solver's back (upkeep): nothing carries over.
  void mesh_changed() {
    film_moved();
    reuse_left = 0;
    factorised = Film::Linearisation{};
  }
  // The linearisation of the last factorisation, if it is of this film's mesh and still held.
  Film::Linearisation linearisation(const Film& f) const {
    const bool held = factorised.points.rows() == f.n_vertices() && factorised.token != 0 && kkt.token() == factorised.token;
    return held ? factorised : Film::Linearisation{};
  }
};

// Accumulates the calling thread's CPU time into a SolveTimings field (CPU, not wall, time: the
// profile of a solve should not depend on what else runs on the machine).
class Stopwatch {
 public:
  explicit Stopwatch(double& into) : into_(into), t0_(now()) {}
  ~Stopwatch() { into_ += now() - t0_; }
  static double now() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  }

 private:
  double& into_;
  double t0_;
};

// Evaluation with gradients, counted and timed.
inline FilmEval evaluate_counted(const Film& f, SolveReport& rep) {
  Stopwatch sw(rep.timings.evaluate);
  ++rep.gradient_evaluations;
  return f.evaluate(true);
}

bool loop_collapsed(const Film& f, const SolverOptions& o);
// The gradient method's second test of the same event: the film's narrowest neck (film/neck.hpp)
// is shorter than the loop may be.
bool neck_pinched(const Film& f, const SolverOptions& o);

// Moves the vertices of a boundary loop along it to equal arc-length spacing (the polygon's arc
// length, then projected back onto the loop's surface); false for a loop of fewer than 3.
bool even_out_loop(Film& f, const std::vector<int>& loop);

// Newton on the film's current mesh until converged, the iteration budget is spent, the face
// guard stops a step (FaceLimited), the line search fails (Stalled) or the loop collapses.
enum class SweepEnd { Converged, IterationCap, FaceLimited, Stalled, LoopCollapsed };
SweepEnd newton_sweep(Film& f, const SolverOptions& o, SolveWorkspace& ws, SolveReport& rep, int max_iterations);

// Upkeep when the mesh asks for it (or `force`); returns whether anything changed.
bool upkeep_if_asked(Film& f, const SolverOptions& o, SolveReport& rep, bool force);

// The sweeps of equilibrate without the set-up (cone reference, jiggle): what equilibrate_at and
// the continuation run after their own start.
SolveStatus run_sweeps(Film& f, const SolverOptions& o, SolveWorkspace& ws, SolveReport& rep);

// Upkeep if the mesh asks, the predictor (or carrying the film) to (centre, R), then the sweeps:
// one rung of equilibrate_at's ladder and one step of a continuation.
SolveStatus warm_solve(Film& f, const Vec3& centre, const Mat3& R, const SolverOptions& o, SolveWorkspace& ws,
                       SolveReport& rep);

// Area, volume, status and time into the report; `last`, when given, is an evaluation of the film's
// final positions (the one the solve ended on), which saves evaluating them again.
void finish_report(const Film& f, SolveStatus st, SolveReport& rep, std::chrono::steady_clock::time_point t0,
                   const SolveWorkspace* last = nullptr);

}  // namespace sqfilm::detail
