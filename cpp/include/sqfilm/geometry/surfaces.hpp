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

// Barr's super-ellipsoid in its body frame p = R^T (x - c):
//   F(p) = ((|p1/a|^lh + |p2/b|^lh)^(lv/lh) + |p3/c|^lv)^(1/lv) = 1,
// semi-axes a, b, c > 0, real exponents lh (horizontal, in the body's p1-p2 plane) and lv >= 2.
// F is homogeneous of degree one.  The level set used everywhere is phi(x) = s (F(p) - 1) =
// N(p) - s with N = s F, where the length s (scale()) makes phi a length: r_s for the paper's
// family a = b = c = r_s, lh = lv = lam (there phi = ||p||_lam - r_s, computed exactly as that),
// the geometric mean (a b c)^(1/3) otherwise.  phi is positive outside and homogeneous of degree
// one in p, so radial projection is exact; the radial function is rho(u) = s / N(R^T u) and the
// cone density s^3 / N(R^T y)^3.
class SuperQuadric {
 public:
  // The paper's object |p1|^lam + |p2|^lam + |p3|^lam = r_s^lam, lam even.
  SuperQuadric(int lam, double r_s, const Vec3& centre, const Mat3& R);
  // The general super-ellipsoid with semi-axes (a, b, c) and exponents lam_h, lam_v >= 2.
  SuperQuadric(const Vec3& axes, double lam_h, double lam_v, const Vec3& centre, const Mat3& R);

  const Vec3& axes() const { return axes_; }
  double lam_h() const { return lam_h_; }
  double lam_v() const { return lam_v_; }
  // The level set's length scale s (see the class comment).
  double scale() const { return s_; }
  // s under the paper's name: the object size r_s for the paper's family.
  double r_s() const { return s_; }
  // The paper's exponent for the paper's family (a = b = c, lam_h = lam_v even), else 0.
  int lam() const { return lam_; }
  bool paper_family() const { return lam_ != 0; }
  // The sphere: its radial function is constant (closed-form cone volumes by solid angles).
  bool is_sphere() const { return lam_ == 2; }
  // lam_h = lam_v = 2 (an ellipsoid): the cone density is smooth, no fast-changing zones.
  bool is_ellipsoid() const { return lam_h_ == 2.0 && lam_v_ == 2.0; }
  const Vec3& centre() const { return c_; }
  const Mat3& rotation() const { return R_; }
  // The same shape at another pose.
  SuperQuadric moved(const Vec3& centre, const Mat3& R) const;

  Vec3 body(const Vec3& x) const { return R_.transpose() * (x - c_); }
  // N(p) = s F(p) for a body-frame vector, computed without overflow (||p||_lam for the paper's
  // family).
  double norm(const Vec3& p) const;
  // grad N and the Hessian of N in the body frame at p != 0.
  Vec3 norm_gradient(const Vec3& p) const;
  Mat3 norm_hessian(const Vec3& p) const;
  double level(const Vec3& x) const { return norm(body(x)) - s_; }
  Vec3 gradient(const Vec3& x) const;  // grad phi (world frame)
  Mat3 hessian(const Vec3& x) const;  // Hessian of phi (world frame)
  Vec3 normal(const Vec3& x) const { return gradient(x).normalized(); }
  // Exact projection onto the surface along the local normal (Newton on phi along grad phi);
  // the result satisfies |phi| < 1e-14 s.
  Vec3 project(const Vec3& x) const;
  // Radial projection c + s (x - c)/N(p) : exact in one step.
  Vec3 project_radial(const Vec3& x) const;
  // Normal curvature (second fundamental form) of the surface at x along unit tangent d.
  double normal_curvature(const Vec3& x, const Vec3& d) const;
  // Signed distance estimate phi/|grad phi| (exact on the surface to first order).
  double distance_estimate(const Vec3& x) const;
  // phi, grad phi and, with_hessian, the Hessian of phi at x (world frame) from one evaluation of
  // the norm: level(x), gradient(x) and hessian(x) each evaluate it again.
  struct Local {
    double level = 0.0;
    Vec3 gradient = Vec3::Zero();
    Mat3 hessian = Mat3::Zero();
  };
  Local local(const Vec3& x, bool with_hessian) const;

  // g(y) = N(R^T y)^{-3} (= F^-3 / s^3) for a world-frame offset y from the centre, and its
  // gradient.  Cone integrals of the object are s^3 times integrals of g over flat triangles (see
  // contact.hpp).
  double cone_density(const Vec3& y) const;
  Vec3 cone_density_gradient(const Vec3& y) const;

  // abc 8 G(1+1/lh)^2/G(1+2/lh) G(1+1/lv) G(1+2/lv)/G(1+3/lv) (G = Gamma): the area of the unit
  // super-ellipse |u|^lh + |v|^lh <= 1 times int (1 - |t|^lv)^(2/lv) dt over [-1, 1].
  double volume() const;
  static double volume(int lam, double r_s);  // 8 Gamma(1+1/lam)^3 / Gamma(1+3/lam) r_s^3
  static double volume(const Vec3& axes, double lam_h, double lam_v);
  // Lowest and highest z of the object (the support function along -+z).
  double z_min() const;
  double z_max() const;
  // Largest distance of the object from the z axis (for the wall check).
  double max_radius() const;
  // Support function h(v) = max over the object of v.(x - c): the dual of the nested norm,
  // ||( ||(a w1, b w2)||_{lh*}, c |w3| )||_{lv*} with w = R^T v and q* = q/(q-1) (each level of
  // the nesting is an absolute norm, so Hoelder's inequality applies level by level).
  double support(const Vec3& v) const;

 private:
  // grad N at p given N = N(p) (e_z where N = 0, as gradient() gives): for the paper's family
  // without a second power of the sum.
  Vec3 norm_gradient_at(const Vec3& p, double N) const;
  Mat3 norm_hessian_at(const Vec3& p, double N) const;  // the same for the Hessian
  int lam_ = 0;  // the paper's even exponent, 0 outside its family
  Vec3 axes_;
  double lam_h_, lam_v_;
  double s_;
  Vec3 c_;
  Mat3 R_;
};

// R = R_z(psi) R_y(theta) R_x(phi) (the paper's eq. rotation_matrix1).
Mat3 rotation_zyx(double phi, double theta, double psi);

}  // namespace sqfilm
