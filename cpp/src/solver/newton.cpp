#include "sqfilm/solver/newton.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "sqfilm/geometry/contact.hpp"
#include "sqfilm/geometry/functionals.hpp"
#include "sqfilm/geometry/wetted_area.hpp"

namespace sqfilm {

RowMatX3d newton_directions(const Film& f) { return newton_directions(f, f.vertex_normals()); }

RowMatX3d newton_directions(const Film& f, const RowMatX3d& normals) {
  RowMatX3d D = normals;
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

ReducedModel reduce_along(const Film& f, const FilmEval& e, const RowMatX3d& D) {
  ReducedModel r;
  r.D = D;
  r.M = f.vertex_areas();
  r.area = e.area;
  r.volume = e.volume;
  r.volume_error = f.target_volume() - e.volume;
  const int n = f.n_vertices();
  r.g.resize(n);
  r.b.resize(n);
  double num = 0.0, den = 0.0;
  for (int v = 0; v < n; ++v) {
    r.g[v] = e.grad_area.row(v).dot(D.row(v));
    r.b[v] = e.grad_volume.row(v).dot(D.row(v));
    num += r.g[v] * r.b[v] / r.M[v];
    den += r.b[v] * r.b[v] / r.M[v];
  }
  r.mu_ls = den > 0 ? num / den : 0.0;
  double res = 0.0;
  for (int v = 0; v < n; ++v) res = std::max(res, std::abs(r.g[v] - r.mu_ls * r.b[v]) / r.M[v]);
  r.residual = res;
  return r;
}

ReducedModel reduce(const Film& f, const FilmEval& e) { return reduce_along(f, e, newton_directions(f)); }

// ----------------------------------------------------------------------------------------------
// The reduced Hessian

template <class Gradient>
void ReducedHessian::add_ring_hessian(const std::vector<int>& ring, const RowMatX3d& X, const RowMatX3d& D,
                                      double* val, size_t slot0, Gradient gradient) const {
  // Columns of the Jacobian of the ring's gradient along D by one-sided differences, several
  // columns at once: columns three apart touch disjoint rows (Curtis-Powell-Reid colouring; the
  // one or two vertices left over when the ring's length is no multiple of 3 get colours of their
  // own).  The step balances truncation (h times the third derivative) against round-off.
  // The ring is taken from its smallest vertex index on, so that the differences (and the
  // round-off in them) do not depend on where the mesh's halfedge order starts the loop: a film
  // rebuilt from its arrays gets the same matrix to the last bit.
  const int m = static_cast<int>(ring.size());
  const int first = static_cast<int>(std::min_element(ring.begin(), ring.end()) - ring.begin());
  auto at = [&](int i) { return ring[(i + first) % m]; };
  RowMatX3d P(m, 3), Dr(m, 3);
  for (int i = 0; i < m; ++i) {
    P.row(i) = X.row(at(i));
    Dr.row(i) = D.row(at(i));
  }
  const RowMatX3d G0 = gradient(P);
  const int full = m < 6 ? 0 : 3 * (m / 3);
  const int colours = m < 6 ? m : 3 + (m - full);
  auto colour = [&](int j) { return m < 6 ? j : (j < full ? j % 3 : 3 + (j - full)); };
  constexpr double h = 1e-7;
  // J(i, k) = d G_i . D_i / dt_{i+k-1}, k = 0, 1, 2 (previous, self, next; cyclic).
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> J = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>::Zero(m, 3);
  for (int c = 0; c < colours; ++c) {
    RowMatX3d Pc = P;
    for (int j = 0; j < m; ++j)
      if (colour(j) == c) Pc.row(j) += h * Dr.row(j);
    const RowMatX3d Gc = gradient(Pc);
    for (int j = 0; j < m; ++j) {
      if (colour(j) != c) continue;
      for (int k = -1; k <= 1; ++k) {
        const int i = (j + k + m) % m;
        J(i, 1 - k) += Dr.row(i).dot(Gc.row(i) - G0.row(i)) / h;
      }
    }
  }
  // Symmetrised into the matrix: diagonal, and each ring edge (i, i+1) both ways.
  for (int i = 0; i < m; ++i) {
    const int ip = (i + 1) % m;
    const int edge = (i + first) % m;  // ring edge (at(i), at(i + 1)) in the pattern's order
    val[diag_slots_[at(i)]] += J(i, 1);
    const double off = 0.5 * (J(i, 2) + J(ip, 0));
    val[ring_slots_[slot0 + 2 * edge]] += off;
    val[ring_slots_[slot0 + 2 * edge + 1]] += off;
  }
}

void ReducedHessian::build_pattern(const Film& f) {
  const RowMatX3i& F = f.faces();
  const int n = f.n_vertices();
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(F.rows() * 9 + n);
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) trip.emplace_back(F(k, i), F(k, j), 0.0);
  for (int v = 0; v < n; ++v) trip.emplace_back(v, v, 0.0);
  H_ = SpMat(n, n);
  H_.setFromTriplets(trip.begin(), trip.end());
  H_.makeCompressed();
  auto slot = [&](int i, int j) {
    // Column j, row i: binary search in the column's sorted row indices.
    const int* outer = H_.outerIndexPtr();
    const int* inner = H_.innerIndexPtr();
    const int* p = std::lower_bound(inner + outer[j], inner + outer[j + 1], i);
    if (p == inner + outer[j + 1] || *p != i) throw Error("ReducedHessian: entry missing from the pattern");
    return static_cast<int>(p - inner);
  };
  face_slots_.resize(9 * F.rows());
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) face_slots_[9 * k + 3 * i + j] = slot(F(k, i), F(k, j));
  diag_slots_.resize(n);
  for (int v = 0; v < n; ++v) diag_slots_[v] = slot(v, v);
  loop_vertices_ = f.object_loop();
  wall_vertices_ = f.wall_loop();
  ring_slots_.clear();
  for (const auto* ring : {&f.object_loop(), &f.wall_loop()}) {
    const size_t m = ring->size();
    for (size_t i = 0; i < m && m >= 3; ++i) {
      const int a = (*ring)[i], b = (*ring)[(i + 1) % m];
      ring_slots_.push_back(slot(a, b));
      ring_slots_.push_back(slot(b, a));
    }
  }
  faces_ = F;
}

void ReducedHessian::assemble(const Film& f, const FilmEval& e, const RowMatX3d& D, double mu) {
  const RowMatX3i& F = f.faces();
  if (H_.rows() != f.n_vertices() || faces_.rows() != F.rows() || faces_ != F || loop_vertices_ != f.object_loop() ||
      wall_vertices_ != f.wall_loop())
    build_pattern(f);
  double* val = H_.valuePtr();
  std::fill(val, val + H_.nonZeros(), 0.0);
  const RowMatX3d& X = f.X();
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    const int i0 = F(k, 0), i1 = F(k, 1), i2 = F(k, 2);
    const Vec3 x[3] = {X.row(i0), X.row(i1), X.row(i2)};
    const Vec3 d[3] = {D.row(i0), D.row(i1), D.row(i2)};
    Mat3 h = triangle_area_hessian_along(x, d);
    if (mu != 0.0) h -= mu * triangle_column_volume_hessian_along(x, d);
    const int* s = &face_slots_[9 * k];
    for (int q = 0; q < 9; ++q) val[s[q]] += h(q / 3, q % 3);
  }
  // The boundary terms (contact sliver, wetted area, cap and cone volumes on the object's loop; the chord/arc
  // gaps on the wall's) couple each boundary vertex with its two neighbours only.
  size_t slot0 = 0;
  const auto& loop = f.object_loop();
  if (loop.size() >= 3) {
    const SuperQuadric& sq = f.object();
    const double k = f.wetting();
    add_ring_hessian(loop, X, D, val, slot0, [&](const RowMatX3d& P) {
      const LoopIntegrals li = loop_energy_terms(sq, P, true, ConeQuadrature(), false);
      RowMatX3d g = -li.grad_sliver_area - mu * (li.grad_cap_column_volume - li.grad_cone_volume_lower);
      if (k != 0.0) g -= k * wetted_area_gradient(sq, P);
      return g;
    });
    slot0 += 2 * loop.size();
  }
  const auto& wall = f.wall_loop();
  if (wall.size() >= 3) {
    Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> E(wall.size(), 2);
    for (size_t i = 0; i < wall.size(); ++i) {
      E(i, 0) = static_cast<int>(i);
      E(i, 1) = static_cast<int>((i + 1) % wall.size());
    }
    const double r = f.wall().radius;
    add_ring_hessian(wall, X, D, val, slot0, [&](const RowMatX3d& P) {
      RowMatX3d ga, gv;
      wall_gap(P, E, r, &ga, &gv);
      return RowMatX3d(ga - mu * gv);
    });
  }
  // Constraint curvature: x(t) = P(x + t d) bends by -kappa t^2 s, adding -kappa (G_L . s).
  for (int v = 0; v < f.n_vertices(); ++v) {
    if (f.tag(Vertex(v)) == VertexTag::Interior) continue;
    const Vec3 x = X.row(v).transpose();
    const Vec3 d = D.row(v).transpose();
    const Vec3 s = f.surface_normal(Vertex(v), x);
    const Vec3 GL = (e.grad_area.row(v) - mu * e.grad_volume.row(v)).transpose();
    val[diag_slots_[v]] += -f.surface_curvature(Vertex(v), x, d) * GL.dot(s);
  }
}

// ----------------------------------------------------------------------------------------------
// Inertia-correcting factorisation

bool KktFactorisation::factorise_at(double delta) {
  ldlt_.setShift((floor_ + delta) * scale_);
  ldlt_.factorize(A_);
  ++count_;
  delta_ = delta;
  valid_ = false;
  inertia_ = Inertia{};
  if (ldlt_.info() != Eigen::Success) return false;
  const VecXd& Dg = ldlt_.vectorD();
  for (Eigen::Index i = 0; i < Dg.size(); ++i) {
    if (!(std::abs(Dg[i]) >= tiny_ * scale_)) ++inertia_.tiny;
    else if (Dg[i] < 0) ++inertia_.negative;
  }
  if (inertia_.tiny > 0 || inertia_.negative > 1) return false;
  valid_ = true;
  w_ = solve(*b_);
  valid_ = w_.allFinite();
  if (!valid_) return false;
  bw_ = b_->dot(w_);
  // The KKT matrix [[H, b], [b^T, 0]] has inertia (n, 1) iff H is positive definite, or H has one
  // negative eigenvalue that the constraint removes (b^T H^-1 b < 0).
  valid_ = (inertia_.negative == 0 && bw_ > 0) || (inertia_.negative == 1 && bw_ < 0);
  if (valid_) {
    static std::atomic<std::uint64_t> next_token{0};
    token_ = ++next_token;
  }
  return valid_;
}

bool KktFactorisation::same_pattern(const SpMat& A) const {
  if (A.outerSize() + 1 != outer_.size() || A.nonZeros() != inner_.size()) return false;
  return std::equal(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1, outer_.data()) &&
         std::equal(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros(), inner_.data());
}

void KktFactorisation::prepare(const SpMat& H, const VecXd& M, const VecXd& b, const RegularisationOptions& o) {
  const Eigen::Index n = H.rows();
  s_ = M.cwiseSqrt().cwiseInverse();
  A_ = H;
  for (int j = 0; j < A_.outerSize(); ++j)
    for (SpMat::InnerIterator it(A_, j); it; ++it) it.valueRef() *= s_[it.row()] * s_[j];
  scale_ = 0.0;
  for (Eigen::Index v = 0; v < n; ++v) scale_ += std::abs(A_.coeff(v, v));
  scale_ = n > 0 ? scale_ / n : 1.0;
  if (!(scale_ > 0)) scale_ = 1.0;
  tiny_ = o.tiny_pivot;
  floor_ = o.floor;
  b_ = &b;
  if (!analysed_ || !same_pattern(A_)) {
    // The fill-reducing ordering and the elimination tree depend on the pattern alone.
    ldlt_.analyzePattern(A_);
    outer_ = Eigen::Map<const Eigen::VectorXi>(A_.outerIndexPtr(), A_.outerSize() + 1);
    inner_ = Eigen::Map<const Eigen::VectorXi>(A_.innerIndexPtr(), A_.nonZeros());
    analysed_ = true;
  }
}

bool KktFactorisation::factorise_with_shift(const SpMat& H, const VecXd& M, const VecXd& b,
                                            const RegularisationOptions& o, double delta) {
  prepare(H, M, b, o);
  return factorise_at(delta);
}

bool KktFactorisation::factorise(const SpMat& H, const VecXd& M, const VecXd& b, const RegularisationOptions& o,
                                 double& remembered) {
  prepare(H, M, b, o);
  // IPOPT's inertia correction: no shift if none was needed last time; otherwise start from a
  // fraction of the last one and grow it until the inertia is right.
  if (remembered == 0.0 && factorise_at(0.0)) return true;
  double delta = remembered == 0.0 ? o.first : std::max(o.minimum, o.decrease * remembered);
  const double grow = remembered == 0.0 ? o.increase_first : o.increase;
  while (delta <= o.maximum) {
    if (factorise_at(delta)) {
      remembered = delta;
      return true;
    }
    delta *= grow;
  }
  return false;
}

VecXd KktFactorisation::solve(const VecXd& y) const {
  const VecXd z = ldlt_.solve(s_.cwiseProduct(y));
  return s_.cwiseProduct(z);
}

KktStep kkt_step(const KktFactorisation& K, const VecXd& r, const VecXd& b, double volume_error) {
  // Schur complement on the single constraint: u = K^-1 r, w = K^-1 b, dmu from b . t = verr.
  KktStep s;
  const VecXd u = K.solve(r);
  const VecXd w = K.solve(b);
  const double bw = b.dot(w);
  s.dmu = (volume_error + b.dot(u)) / bw;
  s.t = -u + s.dmu * w;
  // t^T K t = -r . t + dmu b . t
  s.curvature = -r.dot(s.t) + s.dmu * volume_error;
  return s;
}

// ----------------------------------------------------------------------------------------------
// Line search

void displace(Film& f, const RowMatX3d& X0, const RowMatX3d& D, const VecXd& t) {
  for (int v = 0; v < f.n_vertices(); ++v) {
    const Vec3 x = X0.row(v).transpose() + t[v] * D.row(v).transpose();
    f.set_position(Vertex(v), f.project(Vertex(v), x));
  }
}

namespace {
// Shape quality 4 sqrt(3) A / sum l^2: 1 for an equilateral triangle, 0 for a degenerate one.
inline double triangle_quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double l2 = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return l2 > 0 ? 2.0 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / l2 : 0.0;
}
}  // namespace

bool faces_intact(const Film& f, const RowMatX3d& X0, const LineSearchOptions& o) {
  const RowMatX3i& F = f.faces();
  const RowMatX3d& X = f.X();
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    const Vec3 a0 = X0.row(F(k, 0)), b0 = X0.row(F(k, 1)), c0 = X0.row(F(k, 2));
    const Vec3 a = X.row(F(k, 0)), b = X.row(F(k, 1)), c = X.row(F(k, 2));
    const Vec3 n0 = (b0 - a0).cross(c0 - a0), n = (b - a).cross(c - a);
    if (!(n.dot(n0) > o.face_turn_cos * n0.norm() * n.norm())) return false;
    const double q = triangle_quality(a, b, c);
    if (q < o.face_quality && q < o.quality_loss * triangle_quality(a0, b0, c0)) return false;
  }
  return true;
}

LineSearchResult line_search(Film& f, const RowMatX3d& D, const VecXd& t, const Merit& merit, double merit0,
                             double slope, const LineSearchOptions& o) {
  LineSearchResult res;
  const RowMatX3d X0 = f.X();
  const double Vt = f.target_volume();
  double alpha = 1.0;
  for (int k = 0; k <= o.max_backtracks; ++k, alpha *= o.backtrack) {
    displace(f, X0, D, alpha * t);
    if (!faces_intact(f, X0, o)) {
      res.face_limited = true;
      continue;
    }
    FilmEval e = f.evaluate(true);
    ++res.evaluations;
    const double phi = merit(e.area, e.volume, Vt);
    const double noise = o.roundoff * std::abs(e.area);
    const bool armijo = phi <= merit0 + o.armijo * alpha * slope;
    // At the end of a solve the predicted decrease drops below round-off: accept a step whose
    // merit change is round-off too.
    const bool roundoff = std::abs(phi - merit0) <= noise && std::abs(slope) <= 1e3 * noise;
    if (armijo || roundoff) {
      res.alpha = alpha;
      res.eval = std::move(e);
      return res;
    }
  }
  f.set_positions(X0);
  res.alpha = 0.0;
  return res;
}

}  // namespace sqfilm
