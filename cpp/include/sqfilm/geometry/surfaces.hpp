// The two analytic constraint surfaces: the tube wall and the super-quadric object.
#pragma once
#include "sqfilm/types.hpp"

namespace sqfilm {

// Cylinder x^2 + y^2 = r^2, axis z, base at z = 0, top at z = h.  Outward = away from the axis.
struct Cylinder {
  double radius = 4.0;
  double height = 10.0;

  double level(const Vec3& x) const { return std::hypot(x.x(), x.y()) - radius; }
  Vec3 normal(const Vec3& x) const;  // outward unit normal (horizontal)
  Vec3 project(const Vec3& x) const;  // closest point on the wall (exact)
  // Normal curvature of the wall along a unit tangent direction d (1/r for horizontal d).
  double normal_curvature(const Vec3& x, const Vec3& d) const;
};

// Super-quadric |p1|^lam + |p2|^lam + |p3|^lam = r_s^lam with p = R^T (x - c), lam = 2n.
// The level set used everywhere is phi(x) = ||p||_lam - r_s, which is positive outside, has a
// unit-order gradient, and is homogeneous of degree one in p (so radial projection is exact).
class SuperQuadric {
 public:
  SuperQuadric(int lam, double r_s, const Vec3& centre, const Mat3& R);

  int lam() const { return lam_; }
  double r_s() const { return r_s_; }
  const Vec3& centre() const { return c_; }
  const Mat3& rotation() const { return R_; }

  Vec3 body(const Vec3& x) const { return R_.transpose() * (x - c_); }
  // ||p||_lam for a body-frame vector, computed without overflow.
  double norm(const Vec3& p) const;
  double level(const Vec3& x) const { return norm(body(x)) - r_s_; }
  Vec3 gradient(const Vec3& x) const;  // grad phi (world frame)
  Mat3 hessian(const Vec3& x) const;  // Hessian of phi (world frame)
  Vec3 normal(const Vec3& x) const { return gradient(x).normalized(); }
  // Exact projection onto the surface along the local normal (Newton on phi along grad phi);
  // the result satisfies |phi| < 1e-14 r_s.
  Vec3 project(const Vec3& x) const;
  // Radial projection c + r_s (x - c)/||p|| : exact in one step.
  Vec3 project_radial(const Vec3& x) const;
  // Normal curvature (second fundamental form) of the surface at x along unit tangent d.
  double normal_curvature(const Vec3& x, const Vec3& d) const;
  // Signed distance estimate phi/|grad phi| (exact on the surface to first order).
  double distance_estimate(const Vec3& x) const;

  // g(y) = ||R^T y||_lam^{-3} for a world-frame offset y from the centre, and its gradient.
  // Cone integrals of the object are integrals of g over flat triangles (see contact.hpp).
  double cone_density(const Vec3& y) const;
  Vec3 cone_density_gradient(const Vec3& y) const;

  double volume() const;  // 8 Gamma(1+1/lam)^3 / Gamma(1+3/lam) r_s^3
  static double volume(int lam, double r_s);
  // Lowest and highest z of the object (support function with the dual exponent lam/(lam-1)).
  double z_min() const;
  double z_max() const;
  // Largest distance of the object from the z axis (for the wall check).
  double max_radius() const;
  // Support function h(v) = max over the object of v.(x - c).
  double support(const Vec3& v) const;

 private:
  int lam_;
  double r_s_;
  Vec3 c_;
  Mat3 R_;
};

// R = R_z(psi) R_y(theta) R_x(phi) (the paper's eq. rotation_matrix1).
Mat3 rotation_zyx(double phi, double theta, double psi);

}  // namespace sqfilm
