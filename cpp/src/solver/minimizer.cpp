#include "sqfilm/solver/minimizer.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>

#include "sqfilm/film/curvature_sizing.hpp"
#include "sqfilm/film/neck.hpp"
#include "sqfilm/film/quality.hpp"
#include "sqfilm/solver/continuation.hpp"
#include "sqfilm/solver/predictor.hpp"
#include "workspace.hpp"

namespace sqfilm {

namespace {

// SQFILM_DEBUG=1 in the environment prints one line per Newton iteration on stderr.
bool debug_enabled() {
  static const bool on = std::getenv("SQFILM_DEBUG") != nullptr;
  return on;
}

// Moves the film along b_v d_v until the lower volume equals the target (the gradient method's
// feasibility step); returns the residual.
double restore_volume(Film& f, const RowMatX3d& D, const VecXd& b, int& evals) {
  const double Vt = f.target_volume();
  const double bb = b.squaredNorm();
  double err = Vt - f.volume_lower();
  ++evals;
  for (int it = 0; it < 10 && std::abs(err) > 1e-13 * Vt && bb > 0; ++it) {
    const RowMatX3d X0 = f.X();
    displace(f, X0, D, (err / bb) * b);
    err = Vt - f.volume_lower();
    ++evals;
  }
  return err;
}

// Backtracking on the area at restored volume (the gradient method's line search); face_limited:
// some trial was refused by the face guard.
double feasible_line_search(Film& f, const ReducedModel& red, const VecXd& t, double slope, int& evals,
                            const LineSearchOptions& o, bool& face_limited) {
  const RowMatX3d X0 = f.X();
  double alpha = 1.0;
  face_limited = false;
  for (int k = 0; k < o.max_backtracks; ++k, alpha *= o.backtrack) {
    displace(f, X0, red.D, alpha * t);
    if (!faces_intact(f, X0, o)) {
      face_limited = true;
      continue;
    }
    restore_volume(f, red.D, red.b, evals);
    const double A = f.area();
    ++evals;
    if (A <= red.area + o.armijo * alpha * slope || std::abs(A - red.area) <= o.roundoff * std::abs(red.area))
      return alpha;
  }
  f.set_positions(X0);
  return 0.0;
}

// At most max_iterations steps (taken or refused; a volume restore is not a step), and the film
// the last one leaves is tested for convergence before the cap ends the sweep.  A film whose
// volume a few restores in a row cannot bring back (no step in between) ends the sweep Stalled.
detail::SweepEnd gradient_sweep(Film& f, const SolverOptions& o, detail::SolveWorkspace& ws, SolveReport& rep,
                                int max_iterations) {
  using detail::SweepEnd;
  constexpr int kMaxRestoresInARow = 3;
  VecXd dir_prev, r_prev;
  double step = 1e-2;
  int restores = 0;
  for (int it = 0;; ++it) {
    // The neck (a search over the film) every few iterations: a neck narrows by a fraction of an
    // edge per iteration, so this ends the flow a few iterations late at most.
    if (detail::loop_collapsed(f, o) || (rep.iterations % 8 == 0 && detail::neck_pinched(f, o)))
      return SweepEnd::LoopCollapsed;
    const FilmEval e = detail::evaluate_counted(f, rep);
    const ReducedModel red = reduce(f, e);
    rep.residual = red.residual;
    ws.mu = red.mu_ls;
    f.set_pressure_jump(ws.mu);
    if (std::abs(red.volume_error) > 1e-10 * f.target_volume()) {
      if (++restores > kMaxRestoresInARow) return SweepEnd::Stalled;
      restore_volume(f, red.D, red.b, rep.gradient_evaluations);
      --it;
      continue;
    }
    restores = 0;
    if (red.residual < o.tol_grad) return SweepEnd::Converged;
    if (it >= max_iterations) return SweepEnd::IterationCap;
    const VecXd r = red.g - red.mu_ls * red.b;
    const VecXd z = r.cwiseQuotient(red.M);  // area-normalised (mean-curvature) gradient
    VecXd dir = -z;
    if (dir_prev.size() == dir.size() && r_prev.size() == r.size()) {
      const double beta = std::max(0.0, z.dot(r - r_prev) / std::max(r_prev.dot(r_prev.cwiseQuotient(red.M)), 1e-300));
      dir += beta * dir_prev;
    }
    // Stay on the volume constraint to first order (b . dir = 0) and keep a descent direction.
    dir -= (red.b.dot(dir) / red.b.dot(red.b.cwiseQuotient(red.M))) * red.b.cwiseQuotient(red.M);
    double slope = r.dot(dir);
    if (!(slope < 0)) {
      dir = -z;
      slope = r.dot(dir);
    }
    const VecXd t = step * dir;
    bool face_limited = false;
    const double alpha =
        feasible_line_search(f, red, t, step * slope, rep.gradient_evaluations, o.line_search, face_limited);
    if (debug_enabled())
      std::fprintf(stderr, "flow it=%d step=%.3e alpha=%.3g |t|=%.3e res=%.3e area=%.9f%s\n", it, step, alpha,
                   t.cwiseAbs().maxCoeff(), red.residual, red.area, face_limited ? " face-limited" : "");
    ++rep.iterations;
    // The face guard cut the step it took: the mesh, not the flow, limits it (triangles squeezed
    // where the film moves fastest, as next to a contact loop shrinking over the object).
    // Shrinking the step would only slow the flow until the sweep ends; the upkeep between sweeps
    // mends the mesh now.  (A step refused altogether shrinks as below, and a flow that cannot
    // move at all ends Stalled; on a fixed mesh a cut step is only a shorter one.)
    if (o.upkeep && face_limited && alpha > 0.0 && alpha < 1.0) return SweepEnd::FaceLimited;
    if (alpha == 0.0) {
      step *= 0.1;
      if (step < 1e-12) return SweepEnd::Stalled;
      dir_prev.resize(0);
      continue;
    }
    step *= (alpha == 1.0) ? 2.0 : alpha;
    dir_prev = alpha * dir;
    r_prev = r;
  }
}

// The mesh asks for upkeep: an edge longer than the trigger band above its target, an interior edge
// between two boundary vertices (upkeep splits it), or a small angle.  The band is wider than the
// upkeep's own split ratio, so that a freshly kept mesh is inside it (a needle's collapse may
// leave edges up to the band itself, kUpkeepAskSlack).  Short edges do not
// ask: a short edge harms neither accuracy nor the solve, and one that the upkeep's guards refuse
// to collapse would ask again and again.  The target of an edge is the mean of its ends' (the
// upkeep uses its midpoint's; the band's margin covers the difference): one sizing evaluation per
// vertex instead of one per edge.
bool mesh_asks_for_upkeep(const Film& f, const SolverOptions& o) {
  const HalfedgeMesh& m = f.mesh();
  const RowMatX3d& X = f.X();
  const UpkeepOptions& u = o.upkeep_options;
  const double slack = o.upkeep_policy.curvature_slack;
  const double hi = u.split ? kUpkeepAskSlack * u.split_ratio : 1e300;
  const std::vector<double> curv = curvature_sizes(f);
  const int n = f.n_vertices();
  std::vector<double> target(n);
  for (int v = 0; v < n; ++v) target[v] = std::min(f.sizing().at(X.row(v).transpose(), f.object()), slack * curv[v]);
  for (Edge e : m.edges()) {
    const Halfedge h = HalfedgeMesh::halfedge(e);
    const int a = m.tail(h).idx(), b = m.head(h).idx();
    const VertexTag ta = f.tag(Vertex(a)), tb = f.tag(Vertex(b));
    if (ta != VertexTag::Interior && tb != VertexTag::Interior && !m.is_boundary(e)) {
      if (debug_enabled()) std::fprintf(stderr, "upkeep asked: bridge edge %d-%d\n", a, b);
      return true;
    }
    const double len2 = (X.row(a) - X.row(b)).squaredNorm();
    const double t = 0.5 * (target[a] + target[b]);
    if (len2 > hi * hi * t * t) {
      if (debug_enabled())
        std::fprintf(stderr, "upkeep asked: edge %d-%d (tags %d %d) length %.4f target %.4f\n", a, b, int(ta),
                     int(tb), std::sqrt(len2), t);
      return true;
    }
  }
  const double c = std::cos(o.upkeep_policy.min_angle_deg * M_PI / 180.0);
  const RowMatX3i& F = f.faces();
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int j = 0; j < 3; ++j) {
      const Vec3 p = X.row(F(k, j)), q = X.row(F(k, (j + 1) % 3)), r = X.row(F(k, (j + 2) % 3));
      if (angle_below(q - p, r - p, c)) {
        if (debug_enabled()) std::fprintf(stderr, "upkeep asked: small angle at vertex %d of face %d\n", F(k, j), int(k));
        return true;
      }
    }
  return false;
}

}  // namespace

namespace detail {

// Moves the vertices of a boundary loop along it to equal arc-length spacing (the polygon's arc
// length, then projected back onto the loop's surface): what the upkeep's boundary sliding tends
// to, pass by pass, in one go.
bool even_out_loop(Film& f, const std::vector<int>& loop_in) {
  const int m = static_cast<int>(loop_in.size());
  if (m < 3) return false;
  // From the smallest vertex index on, which stays: the result must not depend on where the
  // mesh's halfedge order happens to start the loop (a film rebuilt from its arrays).
  const int first = static_cast<int>(std::min_element(loop_in.begin(), loop_in.end()) - loop_in.begin());
  std::vector<int> loop(m);
  for (int i = 0; i < m; ++i) loop[i] = loop_in[(i + first) % m];
  RowMatX3d P(m, 3);
  for (int i = 0; i < m; ++i) P.row(i) = f.X().row(loop[i]);
  std::vector<double> s(m + 1, 0.0);
  for (int i = 0; i < m; ++i) s[i + 1] = s[i] + (P.row((i + 1) % m) - P.row(i)).norm();
  const double L = s[m];
  int j = 0;
  for (int k = 1; k < m; ++k) {
    const double target = L * k / m;
    while (s[j + 1] < target) ++j;
    const double t = (target - s[j]) / std::max(s[j + 1] - s[j], 1e-300);
    const Vec3 x = (1.0 - t) * P.row(j).transpose() + t * P.row((j + 1) % m).transpose();
    f.set_position(Vertex(loop[k]), f.project(Vertex(loop[k]), x));
  }
  return true;
}

ReducedHessian& thread_hessian() {
  thread_local ReducedHessian H;
  return H;
}

KktFactorisation& thread_factorisation() {
  thread_local KktFactorisation K;
  return K;
}

bool loop_collapsed(const Film& f, const SolverOptions& o) {
  if (!f.attached()) return false;
  const auto& loop = f.object_loop();
  double L = 0.0;
  for (size_t i = 0; i < loop.size(); ++i)
    L += (f.X().row(loop[i]) - f.X().row(loop[(i + 1) % loop.size()])).norm();
  return loop.size() < 4 || L < o.collapse_length_factor * f.sizing().edge_near;
}

bool neck_pinched(const Film& f, const SolverOptions& o) {
  return o.neck_pinch && f.attached() && narrowest_neck(f).length < o.collapse_length_factor * f.sizing().edge_near;
}

bool upkeep_if_asked(Film& f, const SolverOptions& o, SolveReport& rep, bool force) {
  if (!o.upkeep || (!force && rep.upkeep_futile)) return false;
  Stopwatch sw(rep.timings.upkeep);
  if (!force && !mesh_asks_for_upkeep(f, o)) return false;
  const UpkeepReport u = upkeep(f, o.upkeep_options);
  ++rep.upkeeps;
  // An upkeep that changed no connectivity and left the mesh asking cannot give it what it asks
  // for (its guards refuse): asking again in this solve would only loop.
  if (!force && !u.topology_changed() && mesh_asks_for_upkeep(f, o)) rep.upkeep_futile = true;
  return true;
}

SweepEnd newton_sweep(Film& f, const SolverOptions& o, SolveWorkspace& ws, SolveReport& rep, int max_iterations) {
  if (!ws.have_eval) ws.eval = evaluate_counted(f, rep);
  ws.have_eval = true;
  double last_change = std::numeric_limits<double>::infinity();  // merit change of the last step
  int stalls = 0;
  for (int it = 0;; ++it) {
    if (loop_collapsed(f, o)) return SweepEnd::LoopCollapsed;
    const FilmEval& e = ws.eval;
    // The directions stay those of the Hessian in use (SolverOptions in minimizer.hpp).
    if (ws.normals.rows() != f.n_vertices()) {
      ws.normals = f.vertex_normals();
      ws.normals_current = true;
    }
    ReducedModel red = reduce_along(f, e, newton_directions(f, ws.normals));
    rep.residual = red.residual;
    if (!std::isfinite(ws.mu)) ws.mu = red.mu_ls;
    f.set_pressure_jump(red.mu_ls);
    const bool settled = !std::isfinite(last_change) || std::abs(last_change) <= o.tol_area_rel * std::abs(e.area);
    if (red.residual < o.tol_grad && std::abs(red.volume_error) <= o.tol_volume_rel * f.target_volume() && settled)
      return SweepEnd::Converged;
    if (it >= max_iterations) return SweepEnd::IterationCap;
    const double mu = ws.mu;
    // A simplified-Newton step on the last factorisation while the iteration converges fast.
    const bool reuse = ws.reuse_left > 0 && red.residual < o.reuse_contraction * ws.last_residual;
    ws.last_residual = red.residual;
    bool factorised = true;
    if (reuse) {
      --ws.reuse_left;
    } else {
      ws.reuse_left = o.reuse_steps;
      if (!ws.normals_current) {
        // A new Hessian: along the normals of this film.
        ws.normals = f.vertex_normals();
        ws.normals_current = true;
        red = reduce_along(f, e, newton_directions(f, ws.normals));
        rep.residual = red.residual;
      }
      {
        Stopwatch sw(rep.timings.assemble);
        ws.hessian.assemble(f, e, red.D, mu);
      }
      Stopwatch sw(rep.timings.factorise);
      const int before = ws.kkt.factorisations();
      factorised = ws.kkt.factorise(ws.hessian.matrix(), red.M, red.b, o.regularisation, ws.shift);
      rep.factorisations += ws.kkt.factorisations() - before;
      if (factorised) {
        ws.factorised = Film::Linearisation{f.X(), mu, ws.kkt.shift(), ws.kkt.token()};
      } else {
        ws.reuse_left = 0;
        ws.factorised = Film::Linearisation{};
      }
    }
    const VecXd r = red.g - mu * red.b;
    VecXd t;
    double dmu = 0.0, slope = 0.0;
    Merit merit;
    if (factorised) {
      const KktStep s = kkt_step(ws.kkt, r, red.b, red.volume_error);
      t = s.t;
      dmu = s.dmu;
      // The merit's slope along t is -t^T K t - rho verr^2; rho makes it negative when the step
      // leaves the constraint's tangent space along a direction of negative curvature.
      const double v2 = red.volume_error * red.volume_error;
      if (s.curvature <= 0 && v2 > 0) ws.rho = std::max(ws.rho, 2.0 * (-s.curvature) / v2 + 1.0);
      merit = Merit{mu + dmu, ws.rho};
      slope = -s.curvature - ws.rho * v2;
    } else {
      // No usable model: a preconditioned gradient step on the constraint's tangent space.
      const VecXd Minv_b = red.b.cwiseQuotient(red.M);
      const VecXd rl = red.g - red.mu_ls * red.b;
      t = -rl.cwiseQuotient(red.M) * 1e-3;
      t += (red.volume_error - red.b.dot(t)) / red.b.dot(Minv_b) * Minv_b;
      merit = Merit{red.mu_ls, ws.rho};
      slope = rl.dot(t) - ws.rho * red.volume_error * red.volume_error;
    }
    const double merit0 = merit(e.area, e.volume, f.target_volume());
    if (!(slope < 0)) {
      // Converged to round-off in the model's eyes but not by the residual test: nothing to gain.
      return SweepEnd::Stalled;
    }
    LineSearchResult ls;
    {
      Stopwatch sw(rep.timings.evaluate);
      ls = line_search(f, red.D, t, merit, merit0, slope, o.line_search);
    }
    rep.gradient_evaluations += ls.evaluations;
    if (debug_enabled())
      std::fprintf(stderr, "newton it=%d shift=%.2e slope=%.3e |t|=%.3e alpha=%.3g res=%.3e verr=%.2e mu=%.6f dmu=%.3e\n",
                   it, factorised ? ws.kkt.shift() : -1.0, slope, t.cwiseAbs().maxCoeff(), ls.alpha, red.residual,
                   red.volume_error, mu, dmu);
    if (ls.alpha == 0.0) {
      if (ls.face_limited) return SweepEnd::FaceLimited;
      // Too optimistic a model: retry with a larger shift (a shorter, more gradient-like step).
      if (++stalls > o.stall_retries) return SweepEnd::Stalled;
      ws.reuse_left = 0;
      ws.shift = std::max(o.regularisation.first, ws.shift * o.regularisation.increase_first);
      --it;
      continue;
    }
    ++rep.iterations;
    ws.normals_current = false;
    last_change = merit(ls.eval.area, ls.eval.volume, f.target_volume()) - merit0;
    ws.mu = factorised ? mu + ls.alpha * dmu : red.mu_ls;
    ws.eval = std::move(ls.eval);
    if (ls.face_limited && ls.alpha < 1.0) return SweepEnd::FaceLimited;
  }
}

SolveStatus run_sweeps(Film& f, const SolverOptions& o, SolveWorkspace& ws, SolveReport& rep) {
  SolveStatus st = SolveStatus::MaxIterations;
  // A gradient sweep cut short by the face guard took a step and asks for the upkeep: it counts
  // against the iterations, not against max_sweeps (each one is one iteration).
  for (int sweep = 0, cut = 0; sweep - cut < o.max_sweeps && rep.iterations < o.max_iterations; ++sweep) {
    rep.sweeps = sweep + 1;
    // A gradient flow takes many more, cheaper steps per sweep than Newton; neither may run past
    // the solve's max_iterations.
    const long long per_sweep = o.method == Method::Newton ? o.sweep_iterations : 20LL * o.sweep_iterations;
    const int budget = static_cast<int>(std::min<long long>(per_sweep, o.max_iterations - rep.iterations));
    SweepEnd end;
    if (o.method == Method::Newton) {
      end = newton_sweep(f, o, ws, rep, budget);
    } else {
      end = gradient_sweep(f, o, ws, rep, budget);
      ws.film_moved();
      if (end == SweepEnd::FaceLimited) ++cut;
    }
    if (end == SweepEnd::LoopCollapsed) return SolveStatus::LoopCollapsed;
    if (end == SweepEnd::Converged) {
      // Converged on this mesh: done, unless the mesh now asks for upkeep (then solve again).
      if (!o.upkeep_policy.after_convergence && min_angle_deg(f) >= o.upkeep_policy.hard_min_angle_deg)
        return SolveStatus::Converged;
      if (!upkeep_if_asked(f, o, rep, false)) return SolveStatus::Converged;
      ws.mesh_changed();
      continue;
    }
    st = end == SweepEnd::Stalled ? SolveStatus::Stalled : SolveStatus::MaxIterations;
    // On a fixed mesh a step cut by the face guard is only a shorter step: go on.
    if (!o.upkeep) {
      if (end == SweepEnd::FaceLimited || end == SweepEnd::IterationCap) continue;
      return st;
    }
    // The face guard stopped a step, or Newton is slow on this mesh: remesh before going on.
    upkeep_if_asked(f, o, rep, true);
    ws.mesh_changed();
  }
  return st;
}

SolveStatus warm_solve(Film& f, const Vec3& centre, const Mat3& R, const SolverOptions& o, SolveWorkspace& ws,
                       SolveReport& rep) {
  if (o.upkeep && o.upkeep_policy.even_loops) {
    // The solver moves contact vertices across the loop only; keep them evenly spaced along it.
    Stopwatch sw(rep.timings.upkeep);
    even_out_loop(f, f.object_loop());
  }
  // Strips from the loop as it stands: narrow for the whole pose.
  f.rebase_cone_reference();
  if (o.method == Method::Newton && o.predictor.enabled && f.attached()) {
    // Upkeep first, at the old pose, when the film arrives asking for it (a film from scratch or a
    // file), so that the prediction and the solve share one mesh (the path term follows it).
    upkeep_if_asked(f, o, rep, false);
    predict_pose(f, centre, R, o, ws, rep);
    // The move itself is what usually makes the mesh ask (the contact loop slides over the film's
    // first ring): remeshing the prediction gives the corrector the new mesh's factorisation,
    // where remeshing the converged film would factorise again.
    if (o.upkeep_policy.on_prediction && upkeep_if_asked(f, o, rep, false)) ws.mesh_changed();
  } else {
    f.set_object_pose(centre, R);
    upkeep_if_asked(f, o, rep, false);
  }
  return run_sweeps(f, o, ws, rep);
}

void finish_report(const Film& f, SolveStatus st, SolveReport& rep, std::chrono::steady_clock::time_point t0,
                   const SolveWorkspace* last) {
  if (last && last->have_eval) {
    rep.area = last->eval.area;
    rep.volume = last->eval.volume;
  } else {
    const FilmEval e = f.evaluate(false);
    rep.area = e.area;
    rep.volume = e.volume;
  }
  rep.status = st;
  rep.reason = status_text(st);
  rep.dp = f.pressure_jump();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace detail

const char* status_text(SolveStatus s) {
  switch (s) {
    case SolveStatus::Converged: return "converged";
    case SolveStatus::MaxIterations: return "iteration cap reached before convergence";
    case SolveStatus::LoopCollapsed: return "contact loop collapsed (no attached equilibrium)";
    case SolveStatus::Stalled: return "line search failed to decrease the area";
    case SolveStatus::BranchEnded: return "the attached state ends before the pose (no attached equilibrium there)";
  }
  return "?";
}

Eigen::SparseMatrix<double> newton_hessian_sparse(const Film& film, double mu) {
  const FilmEval e = film.evaluate(true);
  const ReducedModel red = reduce(film, e);
  ReducedHessian H;
  H.assemble(film, e, red.D, mu);
  return H.matrix();
}

Eigen::MatrixXd newton_hessian(const Film& film, double mu) { return Eigen::MatrixXd(newton_hessian_sparse(film, mu)); }

void validate(const UpkeepPolicy& p) {
  if (!(p.curvature_slack >= 1.0 && std::isfinite(p.curvature_slack)))
    throw Error("UpkeepPolicy.curvature_slack must be finite and >= 1, got " + std::to_string(p.curvature_slack));
}

SolveReport equilibrate(Film& f, const SolverOptions& o) {
  validate(o.upkeep_policy);
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  // The cone-volume reference a film brings from earlier evaluations must not enter the solve
  // (a film rebuilt from its arrays has none); within the solve it may span the sweeps.
  f.reset_cone_reference();
  if (o.jiggle > 0) {
    std::mt19937_64 rng(o.seed);
    std::normal_distribution<double> nd(0.0, 1.0);
    const RowMatX3d D = newton_directions(f);
    VecXd t(f.n_vertices());
    for (int v = 0; v < f.n_vertices(); ++v)
      t[v] = o.jiggle * f.sizing().at(f.X().row(v).transpose(), f.object()) * nd(rng);
    const RowMatX3d X0 = f.X();
    displace(f, X0, D, t);
  }
  detail::SolveWorkspace ws;
  if (detail::upkeep_if_asked(f, o, rep, false)) ws.mesh_changed();
  const SolveStatus st = detail::run_sweeps(f, o, ws, rep);
  f.set_linearisation(st == SolveStatus::Converged && f.attached() ? ws.linearisation(f) : Film::Linearisation{});
  detail::finish_report(f, st, rep, t0, &ws);
  return rep;
}

SolveReport equilibrate_at(Film& f, const Vec3& centre, const Mat3& R, const SolverOptions& o) {
  validate(o.upkeep_policy);
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  rep.strategy = Strategy::Warm;
  std::optional<Film> start;
  if (o.fallback.substeps && f.attached()) start = f;
  detail::SolveWorkspace ws;
  SolveStatus st = detail::warm_solve(f, centre, R, o, ws, rep);
  const detail::SolveWorkspace* last = &ws;
  const auto failed = [&] { return st != SolveStatus::Converged && st != SolveStatus::LoopCollapsed && f.attached(); };
  // (A failed sub-step continuation, BranchEnded, goes on to the descent flow: only it tells a
  // vanished state, whose loop collapses, from one the continuation could not reach.)
  if (failed() && start) {
    // The warm step was too long: go from the previous pose to this one in shorter steps.
    f = *start;
    rep.strategy = Strategy::Substeps;
    st = continue_to_pose(f, centre, R, o, o.continuation, rep);
    last = nullptr;
  }
  const auto absorb = [&](const SolveReport& r) {
    rep.iterations += r.iterations;
    rep.gradient_evaluations += r.gradient_evaluations;
    rep.sweeps += r.sweeps;
    rep.upkeeps += r.upkeeps;
    rep.residual = r.residual;
    last = nullptr;
  };
  const auto at_pose = [&] {
    if (f.object().centre() != centre || f.object().rotation() != R) f.set_object_pose(centre, R);
  };
  // Newton on the mesh as it stands; a failure leaves the film as it found it.
  const auto fixed_mesh_newton = [&] {
    const Film before = f;
    at_pose();
    rep.strategy = Strategy::FixedMesh;
    SolverOptions fixed = o;
    fixed.upkeep = false;
    fixed.sweep_iterations = o.max_iterations;
    detail::SolveWorkspace fixed_ws;
    SolveReport fixed_rep;
    st = detail::run_sweeps(f, fixed, fixed_ws, fixed_rep);
    absorb(fixed_rep);
    if (failed()) f = before;
  };
  if (failed() && o.fallback.fixed_mesh) fixed_mesh_newton();
  if (failed() && o.fallback.descent_flow) {
    // No attached equilibrium within reach: follow the descent at this pose and see whether the
    // contact loop collapses over the object (detachment) or settles.
    at_pose();
    rep.strategy = Strategy::DescentFlow;
    SolverOptions flow = o;
    flow.method = Method::Gradient;
    flow.max_iterations = o.fallback.flow_max_iterations;
    detail::SolveWorkspace flow_ws;
    SolveReport flow_rep;
    st = detail::run_sweeps(f, flow, flow_ws, flow_rep);
    absorb(flow_rep);
    // A film pinched between the object and the tube's base or wall descends slowly and may end
    // the flow neither settled nor collapsed: where the flow has brought it, Newton may finish.
    if (failed() && o.fallback.fixed_mesh) fixed_mesh_newton();
  }
  // The correction of a plain warm pose on an unchanged mesh is the next pose's path term.  The
  // correction of a pose with an upkeep also holds the relaxation of the new mesh: such a pose
  // passes on the term it was given (which followed the mesh), the path's curvature changing
  // little from one pose to the next.
  const bool warm = st == SolveStatus::Converged && rep.strategy == Strategy::Warm && f.attached();
  if (warm && rep.upkeeps == 0 && ws.first_order.rows() == f.n_vertices()) {
    Film::PathTerm term;
    term.correction = f.X() - ws.first_order;
    term.dmu = ws.mu - ws.mu_first;
    term.dcentre = ws.dcentre;
    term.drotation = ws.drotation;
    f.set_path_term(std::move(term));
  } else if (!warm) {
    f.clear_path_term();
  }
  f.set_linearisation(warm ? ws.linearisation(f) : Film::Linearisation{});
  detail::finish_report(f, st, rep, t0, last);
  return rep;
}

}  // namespace sqfilm
