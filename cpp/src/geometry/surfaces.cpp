#include "sqfilm/geometry/surfaces.hpp"

#include <algorithm>
#include <cmath>

namespace sqfilm {

namespace {
// q^n for a small non-negative integer n by repeated squaring (the exponent is lam/2 <= 10s).
inline double ipow(double q, int n) {
  double r = 1.0;
  while (n > 0) {
    if (n & 1) r *= q;
    q *= q;
    n >>= 1;
  }
  return r;
}
}  // namespace

Vec3 Cylinder::normal(const Vec3& x) const {
  const double rho = std::hypot(x.x(), x.y());
  if (rho == 0.0) return Vec3::UnitX();
  return Vec3(x.x() / rho, x.y() / rho, 0.0);
}

Vec3 Cylinder::project(const Vec3& x) const {
  const Vec3 n = normal(x);
  return Vec3(radius * n.x(), radius * n.y(), x.z());
}

double Cylinder::normal_curvature(const Vec3& x, const Vec3& d) const {
  // Only the horizontal part of d bends around the axis; curvature of the circle is 1/r.
  const Vec3 n = normal(x);
  const Vec3 dh(d.x(), d.y(), 0.0);
  const double along = (dh - dh.dot(n) * n).squaredNorm();
  return along / radius;
}

SuperQuadric::SuperQuadric(int lam, double r_s, const Vec3& centre, const Mat3& R)
    : lam_(lam), axes_(r_s, r_s, r_s), lam_h_(lam), lam_v_(lam), s_(r_s), c_(centre), R_(R) {
  if (lam < 2 || lam % 2 != 0) throw Error("lam must be an even integer >= 2, got " + std::to_string(lam));
  if (!(r_s > 0.0)) throw Error("r_s must be positive");
}

SuperQuadric::SuperQuadric(const Vec3& axes, double lam_h, double lam_v, const Vec3& centre, const Mat3& R)
    : axes_(axes), lam_h_(lam_h), lam_v_(lam_v), c_(centre), R_(R) {
  for (int i = 0; i < 3; ++i)
    if (!(axes[i] > 0.0 && std::isfinite(axes[i])))
      throw Error("the semi-axes must be positive, got " + std::to_string(axes[i]));
  if (!(lam_h >= 2.0 && std::isfinite(lam_h))) throw Error("lam_h must be a number >= 2, got " + std::to_string(lam_h));
  if (!(lam_v >= 2.0 && std::isfinite(lam_v))) throw Error("lam_v must be a number >= 2, got " + std::to_string(lam_v));
  // The paper's family goes through its own (exact, faster) formulas whichever constructor made it.
  const bool round = axes[0] == axes[1] && axes[1] == axes[2];
  const bool even = lam_h == lam_v && lam_h == std::floor(lam_h) && std::fmod(lam_h, 2.0) == 0.0 && lam_h <= 1000.0;
  if (round && even) {
    lam_ = static_cast<int>(lam_h);
    s_ = axes[0];
  } else {
    s_ = std::cbrt(axes[0] * axes[1] * axes[2]);
  }
}

SuperQuadric SuperQuadric::moved(const Vec3& centre, const Mat3& R) const {
  SuperQuadric out = *this;
  out.c_ = centre;
  out.R_ = R;
  return out;
}

namespace {
// Powers x^(e - k), k = 0, 1, 2, of x >= 0 and the root s^(1/e): by repeated squaring when e is
// an even integer (ellipsoids and the paper's exponents: no pow calls, a sqrt for e = 2), else
// std::pow.
struct Power {
  double e;
  int half;  // e / 2 for an even integer e, else 0
  explicit Power(double e_)
      : e(e_), half(e_ == std::floor(e_) && std::fmod(e_, 2.0) == 0.0 && e_ <= 1000.0 ? static_cast<int>(e_ / 2) : 0) {}
  double operator()(double x, int k) const {
    if (half == 0) return std::pow(x, e - k);
    if (k == 0) return ipow(x * x, half);
    if (k == 2) return ipow(x * x, half - 1);
    return x * ipow(x * x, half - 1);
  }
  double root(double s) const { return half == 1 ? std::sqrt(s) : std::pow(s, 1.0 / e); }
};

// ||(x, y)||_e for x, y >= 0, by the larger one first (no overflow for large e).
inline double norm2(double x, double y, const Power& P) {
  const double m = std::max(x, y);
  if (m == 0.0) return 0.0;
  return m * P.root(P(x / m, 0) + P(y / m, 0));
}

// The nested norm F and its first and second derivatives in the scaled body coordinates
// y = (p1/a, p2/b, p3/c): F = ||(H, y3)||_lv, H = ||(y1, y2)||_lh.  For a q-norm N,
// dN/dx_i = sgn x_i |x_i/N|^(q-1) and d2N/dx_i dx_j = (q-1)/N (delta_ij |x_i/N|^(q-2) - g_i g_j);
// the chain rule through H is written with yh = y/H so that it stays finite on the axis H = 0
// (where the direction of yh is taken along y1: the limit from there).
struct Nested {
  double F = 0.0, H = 0.0;
  Vec3 g = Vec3::Zero();  // dF/dy
  Mat3 h = Mat3::Zero();  // d2F/dy2
};

Nested nested(const Vec3& y, double lh, double lv, bool second) {
  const Power Ph(lh), Pv(lv);
  Nested r;
  const double u = std::abs(y[0]), v = std::abs(y[1]), w = std::abs(y[2]);
  r.H = norm2(u, v, Ph);
  r.F = norm2(r.H, w, Pv);
  if (r.F == 0.0) return r;
  const double sh = r.H / r.F, sw = w / r.F;
  const double FH = Pv(sh, 1);
  const double Fw = std::copysign(Pv(sw, 1), y[2]);
  double yh[2] = {1.0, 0.0};
  if (r.H > 0.0) {
    yh[0] = y[0] / r.H;
    yh[1] = y[1] / r.H;
  }
  double gh[2];
  for (int i = 0; i < 2; ++i) gh[i] = std::copysign(Ph(std::abs(yh[i]), 1), yh[i]);
  r.g = Vec3(FH * gh[0], FH * gh[1], Fw);
  if (!second) return r;
  const double FHH = (lv - 1.0) / r.F * (Pv(sh, 2) - FH * FH);
  const double FHw = -(lv - 1.0) / r.F * FH * Fw;
  const double Fww = (lv - 1.0) / r.F * (Pv(sw, 2) - Fw * Fw);
  // F_H d2H = (H/F)^(lv-1) (lh-1)/H (...) = (lh-1) H^(lv-2) / F^(lv-1) (...).
  const double k = (lh - 1.0) * Pv(r.H, 2) / Pv(r.F, 1);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j)
      r.h(i, j) = FHH * gh[i] * gh[j] + k * ((i == j ? Ph(std::abs(yh[i]), 2) : 0.0) - gh[i] * gh[j]);
    r.h(i, 2) = r.h(2, i) = FHw * gh[i];
  }
  r.h(2, 2) = Fww;
  return r;
}
}  // namespace

double SuperQuadric::norm(const Vec3& p) const {
  if (lam_ == 0) return s_ * nested(p.cwiseQuotient(axes_), lam_h_, lam_v_, false).F;
  const double m = p.cwiseAbs().maxCoeff();
  if (m == 0.0) return 0.0;
  const int n = lam_ / 2;
  double s = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double q = p[i] / m;
    s += ipow(q * q, n);
  }
  // The root by square roots where it is one (the sphere, lam = 4): a third of pow's time.
  if (lam_ == 2) return m * std::sqrt(s);
  if (lam_ == 4) return m * std::sqrt(std::sqrt(s));
  return m * std::pow(s, 1.0 / lam_);
}

Vec3 SuperQuadric::norm_gradient(const Vec3& p) const {
  if (lam_ == 0) return s_ * nested(p.cwiseQuotient(axes_), lam_h_, lam_v_, false).g.cwiseQuotient(axes_);
  return norm_gradient_at(p, norm(p));
}

Vec3 SuperQuadric::norm_gradient_at(const Vec3& p, double N) const {
  if (N == 0.0) return Vec3::UnitZ();
  if (lam_ == 0) return s_ * nested(p.cwiseQuotient(axes_), lam_h_, lam_v_, false).g.cwiseQuotient(axes_);
  Vec3 g;
  for (int i = 0; i < 3; ++i) {
    const double q = p[i] / N;
    g[i] = q * ipow(q * q, lam_ / 2 - 1);  // q^(lam-1), sign of q
  }
  return g;
}

Mat3 SuperQuadric::norm_hessian(const Vec3& p) const {
  return norm_hessian_at(p, lam_ == 0 ? 0.0 : norm(p));  // the nested form finds its own N
}

Mat3 SuperQuadric::norm_hessian_at(const Vec3& p, double N) const {
  if (lam_ == 0) {
    const Vec3 d = axes_.cwiseInverse();
    return s_ * (d.asDiagonal() * nested(p.cwiseQuotient(axes_), lam_h_, lam_v_, true).h * d.asDiagonal());
  }
  Vec3 q1, q2;  // q^(lam-1), q^(lam-2)
  for (int i = 0; i < 3; ++i) {
    const double q = p[i] / N;
    q2[i] = ipow(q * q, lam_ / 2 - 1);
    q1[i] = q * q2[i];
  }
  Mat3 H = Mat3(q2.asDiagonal()) - q1 * q1.transpose();
  H *= (lam_ - 1) / N;
  return H;
}

Vec3 SuperQuadric::gradient(const Vec3& x) const { return local(x, false).gradient; }

Mat3 SuperQuadric::hessian(const Vec3& x) const {
  return R_ * norm_hessian(body(x)) * R_.transpose();
}

Vec3 SuperQuadric::project_radial(const Vec3& x) const {
  const Vec3 y = x - c_;
  const double N = norm(R_.transpose() * y);
  if (N == 0.0) return c_ + axes_[2] * R_.col(2);
  return c_ + (s_ / N) * y;
}

Vec3 SuperQuadric::project(const Vec3& x) const {
  // Newton on phi along grad phi in the body frame, about the centre: in world coordinates the
  // round-off of x - c grows with |x| (1e-15 s already at the paper's film height, 7e-15 s at
  // z = 30 in a tall tube or a foam), so the tolerance 1e-15 s was never met and every
  // projection ran its 50 iterations.
  Vec3 q = body(x);
  double phi = norm(q) - s_;
  const auto radial = [&] {
    const double N = norm(q);
    q = N == 0.0 ? Vec3(0.0, 0.0, axes_[2]) : Vec3((s_ / N) * q);
    phi = norm(q) - s_;
  };
  if (std::abs(phi) > 0.1 * s_) radial();
  for (int it = 0; it < 50 && std::abs(phi) > 1e-15 * s_; ++it) {
    const Vec3 g = norm_gradient_at(q, phi + s_);
    q -= (phi / g.squaredNorm()) * g;
    phi = norm(q) - s_;
  }
  if (std::abs(phi) > 1e-13 * s_) radial();  // never leave a point off the surface
  return c_ + R_ * q;
}

double SuperQuadric::normal_curvature(const Vec3& x, const Vec3& d) const {
  const Vec3 g = gradient(x);
  return d.dot(hessian(x) * d) / g.norm();
}

double SuperQuadric::distance_estimate(const Vec3& x) const {
  const Local l = local(x, false);
  return l.level / l.gradient.norm();
}

SuperQuadric::Local SuperQuadric::local(const Vec3& x, bool with_hessian) const {
  Local l;
  const Vec3 p = body(x);
  const double N = norm(p);
  l.level = N - s_;
  l.gradient = N == 0.0 ? Vec3(R_.col(2)) : Vec3(R_ * norm_gradient_at(p, N));
  if (with_hessian) l.hessian = R_ * norm_hessian_at(p, N) * R_.transpose();
  return l;
}

double SuperQuadric::cone_density(const Vec3& y) const {
  const double N = norm(R_.transpose() * y);
  return 1.0 / (N * N * N);
}

Vec3 SuperQuadric::cone_density_gradient(const Vec3& y) const {
  const Vec3 p = R_.transpose() * y;
  const double N = norm(p);
  return (-3.0 / (N * N * N * N)) * (R_ * norm_gradient(p));
}

double SuperQuadric::volume(int lam, double r_s) {
  const double g1 = std::tgamma(1.0 + 1.0 / lam);
  return 8.0 * g1 * g1 * g1 / std::tgamma(1.0 + 3.0 / lam) * r_s * r_s * r_s;
}

double SuperQuadric::volume(const Vec3& axes, double lam_h, double lam_v) {
  const double gh = std::tgamma(1.0 + 1.0 / lam_h);
  const double area = 4.0 * gh * gh / std::tgamma(1.0 + 2.0 / lam_h);  // |u|^lh + |v|^lh <= 1
  const double height = 2.0 * std::tgamma(1.0 + 1.0 / lam_v) * std::tgamma(1.0 + 2.0 / lam_v) / std::tgamma(1.0 + 3.0 / lam_v);
  return axes[0] * axes[1] * axes[2] * area * height;
}

double SuperQuadric::volume() const { return lam_ ? volume(lam_, s_) : volume(axes_, lam_h_, lam_v_); }

double SuperQuadric::support(const Vec3& v) const {
  const Vec3 w = R_.transpose() * v;
  if (lam_ == 0) {
    const Power eh(lam_h_ / (lam_h_ - 1.0)), ev(lam_v_ / (lam_v_ - 1.0));
    const double A = norm2(axes_[0] * std::abs(w[0]), axes_[1] * std::abs(w[1]), eh);
    return norm2(A, axes_[2] * std::abs(w[2]), ev);
  }
  // Hoelder: max_{||p||_lam <= r_s} w.p = r_s ||w||_{lam*}, lam* = lam/(lam-1), w = R^T v.
  const double m = w.cwiseAbs().maxCoeff();
  if (m == 0.0) return 0.0;
  const double e = static_cast<double>(lam_) / (lam_ - 1);
  double s = 0.0;
  for (int i = 0; i < 3; ++i) s += std::pow(std::abs(w[i]) / m, e);
  return s_ * m * std::pow(s, 1.0 / e);
}

double SuperQuadric::z_min() const { return c_.z() - support(-Vec3::UnitZ()); }
double SuperQuadric::z_max() const { return c_.z() + support(Vec3::UnitZ()); }

double SuperQuadric::max_radius() const {
  if (is_sphere()) return std::hypot(c_.x(), c_.y()) + s_;
  // max over horizontal unit v of c.v + h(v): a scan at 3 degrees, then golden-section search
  // between the best sample's neighbours.  The local maxima are the outermost points of the
  // object's shadow on the horizontal plane, at least ~30 degrees apart even for the sharpest
  // corners (each a lobe of a cosine), so the scan brackets the highest one.
  auto f = [&](double a) {
    const Vec3 v(std::cos(a), std::sin(a), 0.0);
    return c_.dot(v) + support(v);
  };
  const int n = 120;
  int best = 0;
  double fb = -1e300;
  for (int i = 0; i < n; ++i) {
    const double fi = f(2 * M_PI * i / n);
    if (fi > fb) { fb = fi; best = i; }
  }
  double a = 2 * M_PI * (best - 1) / n, b = 2 * M_PI * (best + 1) / n;
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 70; ++it) {  // the bracket shrinks by 0.618 per evaluation, to ~1e-16 rad
    if (f1 > f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - gr * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + gr * (b - a);
      f2 = f(x2);
    }
  }
  return std::max({fb, f1, f2});
}

Mat3 rotation_zyx(double phi, double theta, double psi) {
  Mat3 Rx, Ry, Rz;
  const double cx = std::cos(phi), sx = std::sin(phi);
  const double cy = std::cos(theta), sy = std::sin(theta);
  const double cz = std::cos(psi), sz = std::sin(psi);
  Rx << 1, 0, 0, 0, cx, -sx, 0, sx, cx;
  Ry << cy, 0, sy, 0, 1, 0, -sy, 0, cy;
  Rz << cz, -sz, 0, sz, cz, 0, 0, 0, 1;
  return Rz * Ry * Rx;
}

}  // namespace sqfilm
