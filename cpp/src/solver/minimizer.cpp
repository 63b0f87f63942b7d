#include "sqfilm/solver/minimizer.hpp"
#include "sqfilm/film/quality.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <chrono>
#include <cmath>
#include <random>
#include <cstdio>
#include <cstdlib>

namespace sqfilm {

namespace {

using SpMat = Eigen::SparseMatrix<double>;

// SQFILM_DEBUG=1 in the environment prints one line per Newton attempt on stderr.
bool debug_enabled() {
  static const bool on = std::getenv("SQFILM_DEBUG") != nullptr;
  return on;
}

// Per-vertex unit direction of the single Newton unknown: the film normal, projected onto the
// constraint's tangent plane at boundary vertices.
RowMatX3d normal_directions(const Film& f) {
  RowMatX3d D = f.vertex_normals();
  for (int v = 0; v < f.n_vertices(); ++v) {
    if (f.tag(Vertex(v)) == VertexTag::Interior) continue;
    const Vec3 x = f.X().row(v).transpose();
    const Vec3 s = f.surface_normal(Vertex(v), x);
    Vec3 t = D.row(v).transpose();
    t -= t.dot(s) * s;
    const double n = t.norm();
    if (n < 1e-8) {  // film tangent to its constraint: any tangent direction; pick a stable one
      t = s.cross(std::abs(s.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX()).cross(s);
    }
    D.row(v) = t.normalized().transpose();
  }
  return D;
}

void displace(Film& f, const RowMatX3d& X0, const RowMatX3d& D, const VecXd& t) {
  for (int v = 0; v < f.n_vertices(); ++v) {
    const Vec3 x = X0.row(v).transpose() + t[v] * D.row(v).transpose();
    f.set_position(Vertex(v), f.project(Vertex(v), x));
  }
}

// Moves the film along b_v d_v until the lower volume equals the target; returns the residual.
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

struct Reduced {
  RowMatX3d D;
  VecXd g, b, M;
  double mu_ls = 0.0, residual = 0.0;
};

Reduced reduce(const Film& f, const FilmEval& e) {
  Reduced r;
  r.D = normal_directions(f);
  r.M = f.vertex_areas();
  const int n = f.n_vertices();
  r.g.resize(n);
  r.b.resize(n);
  for (int v = 0; v < n; ++v) {
    r.g[v] = e.grad_area.row(v).dot(r.D.row(v));
    r.b[v] = e.grad_volume.row(v).dot(r.D.row(v));
  }
  double num = 0.0, den = 0.0;
  for (int v = 0; v < n; ++v) {
    num += r.g[v] * r.b[v] / r.M[v];
    den += r.b[v] * r.b[v] / r.M[v];
  }
  r.mu_ls = den > 0 ? num / den : 0.0;
  double res = 0.0;
  for (int v = 0; v < n; ++v) res = std::max(res, std::abs(r.g[v] - r.mu_ls * r.b[v]) / r.M[v]);
  r.residual = res;
  return r;
}

SpMat assemble_hessian(const Film& f, const FilmEval& e, const Reduced& red, double mu) {
  const RowMatX3i& F = f.faces();
  const RowMatX3d& X = f.X();
  const RowMatX3d& D = red.D;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(F.rows() * 9 + f.n_vertices() + 4 * f.object_loop().size());
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    const int idx[3] = {F(k, 0), F(k, 1), F(k, 2)};
    const Vec3 a = X.row(idx[0]), b = X.row(idx[1]), c = X.row(idx[2]);
    Mat9 H = triangle_area_hessian(a, b, c);
    if (mu != 0.0) H -= mu * triangle_column_volume_hessian(a, b, c);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double h = D.row(idx[i]) * H.block<3, 3>(3 * i, 3 * j) * D.row(idx[j]).transpose();
        trip.emplace_back(idx[i], idx[j], h);
      }
  }
  // Cap triangles (a_i, a_j, c) of the volume: their Hessian in the loop vertices.
  const auto& loop = f.object_loop();
  if (mu != 0.0 && !loop.empty()) {
    const Vec3 c = f.object().centre();
    for (size_t i = 0; i < loop.size(); ++i) {
      const int u = loop[i], v = loop[(i + 1) % loop.size()];
      const Mat9 H = -mu * triangle_column_volume_hessian(X.row(u), X.row(v), c);
      const int idx[2] = {u, v};
      for (int p = 0; p < 2; ++p)
        for (int q = 0; q < 2; ++q)
          trip.emplace_back(idx[p], idx[q], D.row(idx[p]) * H.block<3, 3>(3 * p, 3 * q) * D.row(idx[q]).transpose());
    }
  }
  // Contact slivers (subtracted from the area): S = 2/3 l sigma(m), sigma = -phi/|grad phi| the
  // sag of the midpoint m; Cartesian Hessian with grad sigma ~ -n and Hess sigma ~ -Hess phi/|grad phi|
  // (dropping O(sag) terms).
  if (!loop.empty()) {
    const SuperQuadric& sq = f.object();
    for (size_t i = 0; i < loop.size(); ++i) {
      const int a = loop[i], b = loop[(i + 1) % loop.size()];
      const Vec3 xa = X.row(a), xb = X.row(b);
      const Vec3 u = xb - xa;
      const double l = u.norm();
      if (l == 0.0) continue;
      const Vec3 mid = 0.5 * (xa + xb);
      const Vec3 g = sq.gradient(mid);
      const double gn = g.norm();
      const double sig = -sq.level(mid) / gn;
      const Vec3 e = u / l, ds = -g / gn;
      const Mat3 dds = -sq.hessian(mid) / gn;
      const Mat3 P = (sig / l) * (Mat3::Identity() - e * e.transpose());
      const Mat3 sym = 0.5 * (e * ds.transpose() + ds * e.transpose());
      const Mat3 skew = 0.5 * (ds * e.transpose() - e * ds.transpose());
      const Mat3 Haa = (2.0 / 3.0) * (P - sym + 0.25 * l * dds);
      const Mat3 Hbb = (2.0 / 3.0) * (P + sym + 0.25 * l * dds);
      const Mat3 Hab = (2.0 / 3.0) * (-P + skew + 0.25 * l * dds);
      const Vec3 da = D.row(a), db = D.row(b);
      trip.emplace_back(a, a, -da.dot(Haa * da));
      trip.emplace_back(b, b, -db.dot(Hbb * db));
      trip.emplace_back(a, b, -da.dot(Hab * db));
      trip.emplace_back(b, a, -da.dot(Hab * db));
    }
  }
  // Constraint curvature: x(t) = P(x + t d) bends by -kappa t^2 s, adding -kappa (G_L . s).
  for (int v = 0; v < f.n_vertices(); ++v) {
    if (f.tag(Vertex(v)) == VertexTag::Interior) continue;
    const Vec3 x = X.row(v).transpose();
    const Vec3 d = D.row(v).transpose();
    const Vec3 s = f.surface_normal(Vertex(v), x);
    const Vec3 GL = (e.grad_area.row(v) - mu * e.grad_volume.row(v)).transpose();
    trip.emplace_back(v, v, -f.surface_curvature(Vertex(v), x, d) * GL.dot(s));
  }
  SpMat H(f.n_vertices(), f.n_vertices());
  H.setFromTriplets(trip.begin(), trip.end());
  return H;
}

bool loop_collapsed(const Film& f, const SolverOptions& o) {
  if (!f.attached()) return false;
  const auto& loop = f.object_loop();
  double L = 0.0;
  for (size_t i = 0; i < loop.size(); ++i)
    L += (f.X().row(loop[i]) - f.X().row(loop[(i + 1) % loop.size()])).norm();
  return loop.size() < 4 || L < o.collapse_length_factor * f.sizing().edge_near;
}

// Shape quality 4 sqrt(3) A / sum l^2: 1 for an equilateral triangle, 0 for a degenerate one.
inline double triangle_quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double l2 = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return l2 > 0 ? 2.0 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / l2 : 0.0;
}

// True if no face turned by more than 60 degrees or lost its shape (quality below 0.15, about a
// 7 degree angle, unless it was already that bad and got no worse): a Newton step on normal
// displacements must not fold or crush the mesh; tangential quality is the upkeep's job.
bool faces_intact(const Film& f, const RowMatX3d& X0) {
  const RowMatX3i& F = f.faces();
  const RowMatX3d& X = f.X();
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    const Vec3 a0 = X0.row(F(k, 0)), b0 = X0.row(F(k, 1)), c0 = X0.row(F(k, 2));
    const Vec3 a = X.row(F(k, 0)), b = X.row(F(k, 1)), c = X.row(F(k, 2));
    const Vec3 n0 = (b0 - a0).cross(c0 - a0), n = (b - a).cross(c - a);
    if (!(n.dot(n0) > 0.5 * n0.norm() * n.norm())) return false;
    const double q = triangle_quality(a, b, c);
    if (q < 0.15 && q < 0.7 * triangle_quality(a0, b0, c0)) return false;
  }
  return true;
}

// Feasible backtracking line search along t (reduced); returns the accepted step or 0.
// `offset` is the area change of restoring the starting point's own small volume error
// (mu * (V_t - V)), which every trial point includes whatever alpha.
double line_search(Film& f, const RowMatX3d& X0, const Reduced& red, const VecXd& t, double A0,
                   double slope, int& evals, bool* mesh_limited = nullptr, double offset = 0.0) {
  double alpha = 1.0;
  for (int k = 0; k < 16; ++k) {
    displace(f, X0, red.D, alpha * t);
    if (!faces_intact(f, X0)) {
      if (mesh_limited) *mesh_limited = true;
      alpha *= 0.5;
      continue;
    }
    restore_volume(f, red.D, red.b, evals);
    const double A = f.area();
    ++evals;
    if (A <= A0 + offset + 1e-4 * alpha * slope || std::abs(A - A0 - offset) <= 1e-13 * std::abs(A0)) return alpha;
    alpha *= 0.5;
  }
  f.set_positions(X0);
  return 0.0;
}

SolveStatus newton_sweep(Film& f, const SolverOptions& o, SolveReport& rep, double& mu) {
  Eigen::SimplicialLDLT<SpMat> ldlt;
  bool analyzed = false;
  for (int it = 0; it < o.sweep_iterations; ++it) {
    if (loop_collapsed(f, o)) return SolveStatus::LoopCollapsed;
    const FilmEval e = f.evaluate(true);
    ++rep.gradient_evaluations;
    const Reduced red = reduce(f, e);
    const double verr = f.target_volume() - e.volume;
    rep.residual = red.residual;
    f.set_pressure_jump(red.mu_ls);
    if (std::abs(verr) > 1e-10 * f.target_volume()) {
      // Start every Newton step on the constraint, so that the line search sees the area
      // change of the step alone (the KKT step then keeps b . t = 0).
      restore_volume(f, red.D, red.b, rep.gradient_evaluations);
      if (!faces_intact(f, RowMatX3d(f.X()))) return SolveStatus::Stalled;
      --it;
      continue;
    }
    if (red.residual < o.tol_grad) {
      mu = red.mu_ls;
      return SolveStatus::Converged;
    }
    if (!std::isfinite(mu)) mu = red.mu_ls;
    if (it == 0) mu = red.mu_ls;
    const SpMat H0 = assemble_hessian(f, e, red, mu);
    const double scale = H0.diagonal().cwiseAbs().mean() / red.M.mean();
    const VecXd rhs = red.g - mu * red.b;
    double sigma = 0.0;
    bool stepped = false;
    bool mesh_limited = false;
    for (int attempt = 0; attempt < 8 && !stepped; ++attempt) {
      SpMat H = H0;
      if (sigma > 0) for (int v = 0; v < H.rows(); ++v) H.coeffRef(v, v) += sigma * red.M[v];
      if (!analyzed) {
        ldlt.analyzePattern(H);
        analyzed = true;
      }
      ldlt.factorize(H);
      bool ok = ldlt.info() == Eigen::Success;
      VecXd u, w;
      if (ok) {
        const VecXd& Dg = ldlt.vectorD();
        const double dmax = Dg.cwiseAbs().maxCoeff();
        int neg = 0, tiny = 0;
        for (Eigen::Index i = 0; i < Dg.size(); ++i) {
          if (std::abs(Dg[i]) < 1e-10 * dmax) ++tiny;
          else if (Dg[i] < 0) ++neg;
        }
        u = ldlt.solve(rhs);
        w = ldlt.solve(red.b);
        const double bw = red.b.dot(w);
        ok = tiny == 0 && (neg == 0 || (neg == 1 && bw < 0)) && std::abs(bw) > 0 && u.allFinite();
      }
      if (!ok) {
        sigma = sigma == 0 ? 1e-8 * scale : sigma * 100;
        continue;
      }
      const double dmu = (verr + red.b.dot(u)) / red.b.dot(w);
      const VecXd t = -u + dmu * w;
      const double slope = (red.g - red.mu_ls * red.b).dot(t);
      if (!(slope < 0) && red.residual > o.tol_grad) {
        sigma = sigma == 0 ? 1e-6 * scale : sigma * 100;
        continue;
      }
      const RowMatX3d X0 = f.X();
      bool limited = false;
      const double alpha = line_search(f, X0, red, t, e.area, slope, rep.gradient_evaluations, &limited,
                                       red.mu_ls * verr);
      if (limited) mesh_limited = true;
      if (debug_enabled())
        std::fprintf(stderr, "newton it=%d attempt=%d sigma=%.2e slope=%.3e |t|=%.3e alpha=%.3g res=%.3e mu=%.4f dmu=%.3e\n",
                     it, attempt, sigma, slope, t.cwiseAbs().maxCoeff(), alpha, red.residual, mu, dmu);
      if (alpha > 0) {
        mu += alpha * dmu;
        stepped = true;
      } else {
        sigma = sigma == 0 ? 1e-4 * scale : sigma * 100;
      }
    }
    ++rep.iterations;
    // The step was cut to protect the triangles: hand over to the upkeep, then resume.
    if (mesh_limited) return stepped ? SolveStatus::MaxIterations : SolveStatus::Stalled;
    if (!stepped) {
      // Last resort: a preconditioned gradient step.
      const VecXd t = -(red.g - red.mu_ls * red.b).cwiseQuotient(red.M) * 1e-3;
      const RowMatX3d X0 = f.X();
      const double slope = (red.g - red.mu_ls * red.b).dot(t);
      if (line_search(f, X0, red, t, e.area, slope, rep.gradient_evaluations) == 0.0)
        return SolveStatus::Stalled;
      mu = red.mu_ls;
    }
  }
  return SolveStatus::MaxIterations;
}

SolveStatus gradient_sweep(Film& f, const SolverOptions& o, SolveReport& rep, double& mu) {
  VecXd dir_prev, r_prev;
  double step = 1e-2;
  const int max_it = 20 * o.sweep_iterations;
  for (int it = 0; it < max_it; ++it) {
    if (loop_collapsed(f, o)) return SolveStatus::LoopCollapsed;
    const FilmEval e = f.evaluate(true);
    ++rep.gradient_evaluations;
    const Reduced red = reduce(f, e);
    const double verr = f.target_volume() - e.volume;
    rep.residual = red.residual;
    mu = red.mu_ls;
    f.set_pressure_jump(mu);
    if (std::abs(verr) > 1e-10 * f.target_volume()) {
      restore_volume(f, red.D, red.b, rep.gradient_evaluations);
      --it;
      continue;
    }
    if (red.residual < o.tol_grad) return SolveStatus::Converged;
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
    const RowMatX3d X0 = f.X();
    const VecXd t = step * dir;
    const double alpha = line_search(f, X0, red, t, e.area, step * slope, rep.gradient_evaluations);
    ++rep.iterations;
    if (alpha == 0.0) {
      step *= 0.1;
      if (step < 1e-12) return SolveStatus::Stalled;
      dir_prev.resize(0);
      continue;
    }
    step *= (alpha == 1.0) ? 2.0 : alpha;
    dir_prev = alpha * dir;
    r_prev = r;
  }
  return SolveStatus::MaxIterations;
}

const char* status_text(SolveStatus s) {
  switch (s) {
    case SolveStatus::Converged: return "converged";
    case SolveStatus::MaxIterations: return "iteration cap reached before convergence";
    case SolveStatus::LoopCollapsed: return "contact loop collapsed (no attached equilibrium)";
    case SolveStatus::Stalled: return "line search failed to decrease the area";
  }
  return "?";
}

}  // namespace

RowMatX3d newton_directions(const Film& film) { return normal_directions(film); }

Eigen::MatrixXd newton_hessian(const Film& film, double mu) {
  const FilmEval e = film.evaluate(true);
  const Reduced red = reduce(film, e);
  return Eigen::MatrixXd(assemble_hessian(film, e, red, mu));
}

Eigen::SparseMatrix<double> newton_hessian_sparse(const Film& film, double mu) {
  const FilmEval e = film.evaluate(true);
  const Reduced red = reduce(film, e);
  return assemble_hessian(film, e, red, mu);
}

SolveReport equilibrate(Film& f, const SolverOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  // The cone-volume reference a film brings from earlier evaluations must not enter the solve
  // (a film rebuilt from its arrays has none); within the solve it may span the sweeps.
  f.reset_cone_reference();
  if (o.jiggle > 0) {
    std::mt19937_64 rng(o.seed);
    std::normal_distribution<double> nd(0.0, 1.0);
    const RowMatX3d D = normal_directions(f);
    VecXd t(f.n_vertices());
    for (int v = 0; v < f.n_vertices(); ++v)
      t[v] = o.jiggle * f.sizing().at(f.X().row(v).transpose(), f.object()) * nd(rng);
    const RowMatX3d X0 = f.X();
    displace(f, X0, D, t);
  }
  double mu = std::numeric_limits<double>::quiet_NaN();
  double prev_area = std::numeric_limits<double>::quiet_NaN();
  SolveStatus st = SolveStatus::MaxIterations;
  int shear_smoothings = 0;
  for (int sweep = 0; sweep < o.max_sweeps && rep.iterations < o.max_iterations; ++sweep) {
    rep.sweeps = sweep + 1;
    st = (o.method == Method::Newton) ? newton_sweep(f, o, rep, mu) : gradient_sweep(f, o, rep, mu);
    if (st == SolveStatus::LoopCollapsed) break;
    const double A = f.area();
    if (st == SolveStatus::Converged) {
      const bool stable = std::isfinite(prev_area) && std::abs(A - prev_area) <= o.tol_area_rel * A;
      // The convergence criterion: a converged Newton sweep and an area that moved by less than tol_area_rel
      // since the previous sweep (whatever the upkeep did in between).
      if (!o.upkeep || stable) break;
    }
    if (o.upkeep) {
      UpkeepOptions uo = o.upkeep_options;
      // Smooth early on, after an unconverged sweep, and (a bounded number of times) whenever the
      // normal-only steps have sheared a triangle below smooth_below_deg.
      const bool sheared = shear_smoothings < o.max_smoothings && min_angle_deg(f) < o.smooth_below_deg;
      if (sweep >= o.smooth_sweeps && st == SolveStatus::Converged && !sheared) uo.smooth_passes = 0;
      if (sweep >= o.smooth_sweeps && st == SolveStatus::Converged && sheared) ++shear_smoothings;
      upkeep(f, uo);
    }
    prev_area = A;
  }
  if (st == SolveStatus::Converged && rep.sweeps > 0) {
    // Converged in the last sweep but the sweeps ran out before the area settled between them.
    const double A = f.area();
    if (o.upkeep && !(std::isfinite(prev_area) && std::abs(A - prev_area) <= o.tol_area_rel * A))
      st = SolveStatus::MaxIterations;
  }
  const FilmEval e = f.evaluate(false);
  rep.status = st;
  rep.reason = status_text(st);
  rep.area = e.area;
  rep.volume = e.volume;
  rep.dp = f.pressure_jump();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace sqfilm
