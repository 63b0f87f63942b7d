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
    : lam_(lam), r_s_(r_s), c_(centre), R_(R) {
  if (lam < 2 || lam % 2 != 0) throw Error("lam must be an even integer >= 2, got " + std::to_string(lam));
  if (!(r_s > 0.0)) throw Error("r_s must be positive");
}

double SuperQuadric::norm(const Vec3& p) const {
  const double m = p.cwiseAbs().maxCoeff();
  if (m == 0.0) return 0.0;
  const int n = lam_ / 2;
  double s = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double q = p[i] / m;
    s += ipow(q * q, n);
  }
  return m * std::pow(s, 1.0 / lam_);
}

Vec3 SuperQuadric::gradient(const Vec3& x) const {
  const Vec3 p = body(x);
  const double N = norm(p);
  if (N == 0.0) return R_.col(2);
  Vec3 g;
  for (int i = 0; i < 3; ++i) {
    const double q = p[i] / N;
    g[i] = q * ipow(q * q, lam_ / 2 - 1);  // q^(lam-1), sign of q
  }
  return R_ * g;
}

Mat3 SuperQuadric::hessian(const Vec3& x) const {
  const Vec3 p = body(x);
  const double N = norm(p);
  Vec3 q1, q2;  // q^(lam-1), q^(lam-2)
  for (int i = 0; i < 3; ++i) {
    const double q = p[i] / N;
    q2[i] = ipow(q * q, lam_ / 2 - 1);
    q1[i] = q * q2[i];
  }
  Mat3 H = Mat3(q2.asDiagonal()) - q1 * q1.transpose();
  H *= (lam_ - 1) / N;
  return R_ * H * R_.transpose();
}

Vec3 SuperQuadric::project_radial(const Vec3& x) const {
  const Vec3 y = x - c_;
  const double N = norm(R_.transpose() * y);
  if (N == 0.0) return c_ + r_s_ * R_.col(2);
  return c_ + (r_s_ / N) * y;
}

Vec3 SuperQuadric::project(const Vec3& x) const {
  Vec3 y = x;
  double phi = level(y);
  if (std::abs(phi) > 0.1 * r_s_) {
    y = project_radial(y);
    phi = level(y);
  }
  for (int it = 0; it < 50 && std::abs(phi) > 1e-15 * r_s_; ++it) {
    const Vec3 g = gradient(y);
    y -= (phi / g.squaredNorm()) * g;
    phi = level(y);
  }
  if (std::abs(phi) > 1e-13 * r_s_) y = project_radial(y);  // never leave a point off the surface
  return y;
}

double SuperQuadric::normal_curvature(const Vec3& x, const Vec3& d) const {
  const Vec3 g = gradient(x);
  return d.dot(hessian(x) * d) / g.norm();
}

double SuperQuadric::distance_estimate(const Vec3& x) const {
  return level(x) / gradient(x).norm();
}

double SuperQuadric::cone_density(const Vec3& y) const {
  const double N = norm(R_.transpose() * y);
  return 1.0 / (N * N * N);
}

Vec3 SuperQuadric::cone_density_gradient(const Vec3& y) const {
  const Vec3 p = R_.transpose() * y;
  const double N = norm(p);
  Vec3 g;
  for (int i = 0; i < 3; ++i) {
    const double q = p[i] / N;
    g[i] = q * ipow(q * q, lam_ / 2 - 1);
  }
  return (-3.0 / (N * N * N * N)) * (R_ * g);
}

double SuperQuadric::volume(int lam, double r_s) {
  const double g1 = std::tgamma(1.0 + 1.0 / lam);
  return 8.0 * g1 * g1 * g1 / std::tgamma(1.0 + 3.0 / lam) * r_s * r_s * r_s;
}

double SuperQuadric::volume() const { return volume(lam_, r_s_); }

double SuperQuadric::support(const Vec3& v) const {
  // Hoelder: max_{||p||_lam <= r_s} w.p = r_s ||w||_{lam*}, lam* = lam/(lam-1), w = R^T v.
  const Vec3 w = R_.transpose() * v;
  const double m = w.cwiseAbs().maxCoeff();
  if (m == 0.0) return 0.0;
  const double e = static_cast<double>(lam_) / (lam_ - 1);
  double s = 0.0;
  for (int i = 0; i < 3; ++i) s += std::pow(std::abs(w[i]) / m, e);
  return r_s_ * m * std::pow(s, 1.0 / e);
}

double SuperQuadric::z_min() const { return c_.z() - support(-Vec3::UnitZ()); }
double SuperQuadric::z_max() const { return c_.z() + support(Vec3::UnitZ()); }

double SuperQuadric::max_radius() const {
  // max over horizontal unit v of c.v + h(v): coarse scan, then golden-section refinement.
  auto f = [&](double a) {
    const Vec3 v(std::cos(a), std::sin(a), 0.0);
    return c_.dot(v) + support(v);
  };
  const int n = 720;
  int best = 0;
  double fb = -1e300;
  for (int i = 0; i < n; ++i) {
    const double fi = f(2 * M_PI * i / n);
    if (fi > fb) { fb = fi; best = i; }
  }
  double a = 2 * M_PI * (best - 1) / n, b = 2 * M_PI * (best + 1) / n;
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 60; ++it) {
    const double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
    if (f(x1) > f(x2)) b = x2; else a = x1;
  }
  return std::max(fb, f(0.5 * (a + b)));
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
