#include "sqfilm/geometry/contact.hpp"

#include "fan_breaks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>
#include <vector>

namespace sqfilm {

void gauss_legendre01(int n, const double*& x, const double*& w) {
  static std::array<std::vector<double>, 33> xs, ws;
  static std::once_flag once;
  std::call_once(once, [] {
    for (int m = 1; m <= 32; ++m) {
      xs[m].resize(m);
      ws[m].resize(m);
      for (int i = 0; i < m; ++i) {
        // Newton on P_m from the Chebyshev-like guess.
        double z = std::cos(M_PI * (i + 0.75) / (m + 0.5)), pp = 0.0;
        for (int it = 0; it < 100; ++it) {
          double p1 = 1.0, p2 = 0.0;
          for (int j = 1; j <= m; ++j) {
            const double p3 = p2;
            p2 = p1;
            p1 = ((2.0 * j - 1.0) * z * p2 - (j - 1.0) * p3) / j;
          }
          pp = m * (z * p1 - p2) / (z * z - 1.0);
          const double dz = p1 / pp;
          z -= dz;
          if (std::abs(dz) < 1e-16) break;
        }
        xs[m][i] = 0.5 * (1.0 - z);
        ws[m][i] = 1.0 / ((1.0 - z * z) * pp * pp);  // = 2/((1-z^2)P'^2) / 2 on [0, 1]
      }
    }
  });
  if (n < 1 || n > 32) throw Error("gauss_legendre01: n must be in 1..32");
  x = xs[n].data();
  w = ws[n].data();
}

namespace {

// Signed solid angle of the spherical triangle (p, a, b) (Van Oosterom & Strackee).
double solid_angle(const Vec3& p, const Vec3& a, const Vec3& b) {
  const double lp = p.norm(), la = a.norm(), lb = b.norm();
  const double num = p.dot(a.cross(b));
  const double den = lp * la * lb + p.dot(a) * lb + p.dot(b) * la + a.dot(b) * lp;
  return 2.0 * std::atan2(num, den);
}

// int_0^1 tau G(P + tau (w - P)) dtau with G = s^3 N(R^T y)^-3, split where the integrand of a
// large-exponent object changes fast (fan_breaks, in the scaled body coordinates) and graded
// geometrically towards every break.
double radial_integral(const SuperQuadric& sq, const Vec3& P, const Vec3& w, const ConeQuadrature& q) {
  const Mat3& R = sq.rotation();
  const Vec3 unit = detail::fan_unit(sq);
  const Vec3 inv = unit.cwiseInverse();
  const Vec3 p0 = (R.transpose() * P).cwiseProduct(inv), dp = (R.transpose() * (w - P)).cwiseProduct(inv);
  const double len = (w - P).norm();
  double breaks[detail::kMaxFanBreaks];
  const int nb = detail::fan_breaks(sq, p0, dp, breaks);
  const double* gx;
  const double* gw;
  gauss_legendre01(q.panel_points, gx, gw);
  const double r3 = sq.scale() * sq.scale() * sq.scale();
  double total = 0.0;
  auto panel = [&](double a, double b) {
    double s = 0.0;
    for (int k = 0; k < q.panel_points; ++k) {
      const double t = a + (b - a) * gx[k];
      const Vec3 pb = (p0 + t * dp).cwiseProduct(unit);
      const double N = sq.norm(pb);
      s += gw[k] * t / (N * N * N);
    }
    total += (b - a) * s;
  };
  const double h0 = q.first_panel / std::max(len, 1e-300);
  for (int k = 0; k + 1 < nb; ++k) {
    const double a = breaks[k], b = breaks[k + 1];
    if (b - a <= 0.0) continue;
    if (sq.is_ellipsoid()) {  // smooth integrand (never the sphere's, whose fans are solid angles)
      const int n = std::max(1, static_cast<int>(std::ceil((b - a) / (2 * h0))));
      for (int i = 0; i < n; ++i) panel(a + (b - a) * i / n, a + (b - a) * (i + 1) / n);
      continue;
    }
    // Geometric grading from both ends towards the middle.
    double lo = a, hi = b, h = h0;
    while (hi - lo > 2.0 * h) {
      panel(lo, lo + h);
      panel(hi - h, hi);
      lo += h;
      hi -= h;
      h *= q.growth;
    }
    if (hi - lo > h) {
      const double m = 0.5 * (lo + hi);
      panel(lo, m);
      panel(m, hi);
    } else {
      panel(lo, hi);
    }
  }
  return r3 * total;
}

// Flux of s^3 N(R^T y)^-3 y / 3 (y relative to the centre) through the flat triangle (A, B, C):
// the signed object volume in the cone from c over the triangle (one term of the pole fan).
double triangle_flux(const SuperQuadric& sq, const Vec3& A, const Vec3& B, const Vec3& C,
                     const ConeQuadrature& q) {
  // Parametrise the triangle as A + tau (w(s) - A), w(s) = (1 - s) B + s C: then
  // x . (dx/dtau x dx/ds) = tau det(A, B, C), and the flux is det/3 * int int tau G.
  const double det = A.dot(B.cross(C));
  if (det == 0.0) return 0.0;
  const double* ex;
  const double* ew;
  gauss_legendre01(q.edge_points, ex, ew);
  double I = 0.0;
  for (int k = 0; k < q.edge_points; ++k) I += ew[k] * radial_integral(sq, A, (1.0 - ex[k]) * B + ex[k] * C, q);
  return det / 3.0 * I;
}

}  // namespace

double cone_volume_change(const SuperQuadric& sq, const RowMatX3d& ref, const RowMatX3d& loop,
                          const ConeQuadrature& q) {
  const int m = static_cast<int>(loop.rows());
  if (ref.rows() != m) throw Error("cone_volume_change: the two loops differ in length");
  const Vec3& c = sq.centre();
  // The flux of a divergence-free field through the fan over the loop changes by its flux through
  // the strip swept from the reference loop, one quad (a_i, a_j, r_j, r_i) per chord.
  double strip = 0.0;
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    if (loop.row(i) == ref.row(i) && loop.row(j) == ref.row(j)) continue;
    const Vec3 ai = loop.row(i).transpose() - c, aj = loop.row(j).transpose() - c;
    const Vec3 ri = ref.row(i).transpose() - c, rj = ref.row(j).transpose() - c;
    if (sq.is_sphere()) {
      strip += sq.scale() * sq.scale() * sq.scale() / 3.0 * (solid_angle(ai, aj, rj) + solid_angle(ai, rj, ri));
    } else {
      const Mat3& R = sq.rotation();
      strip += sq.scale() * sq.scale() * sq.scale() / 3.0 * detail::strip_flux(ai, aj, ri, rj, q, [&](const Vec3& X) {
                 const double N = sq.norm(R.transpose() * X);
                 return 1.0 / (N * N * N);
               });
    }
  }
  return -strip;  // the fan counts the upper side; C_lower is its complement
}

namespace {

LoopIntegrals loop_terms(const SuperQuadric& sq, const RowMatX3d& loop, bool gradients, const ConeQuadrature& q,
                         bool with_cone, bool with_forces) {
  LoopIntegrals out;
  const int m = static_cast<int>(loop.rows());
  if (gradients) {
    out.grad_cap_column_volume.setZero(m, 3);
    out.grad_cone_volume_lower.setZero(m, 3);
    out.grad_sliver_area.setZero(m, 3);
  }
  if (m < 3) return out;
  const Vec3& c = sq.centre();
  const double r_s = sq.scale();  // the length s of the level set (r_s for the paper's family)
  std::vector<Vec3> a(m);
  for (int i = 0; i < m; ++i) a[i] = loop.row(i).transpose() - c;

  const double* cx;
  const double* cw;
  gauss_legendre01(q.chord_points, cx, cw);

  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    const Vec3& ai = a[i];
    const Vec3& aj = a[j];
    const Vec3 X = loop.row(i).transpose(), Y = loop.row(j).transpose();
    const Vec3 axb = ai.cross(aj);
    const double l = (Y - X).norm();
    const Vec3 mid = 0.5 * (X + Y);
    // Network force and torque along the chord's projection onto the surface (SuperQuadric::
    // project, along the normal), the contact curve the film's triangles see between a_i and
    // a_j: the slivers are measured along the same normals.  On the rounded edges and corners of
    // a large-lam object the normal turns fast along a chord and the midpoint rule l n(m) errs by
    // O(l^2 kappa^2); for the sphere the projection is radial and both are exact.
    if (with_forces) {
      const double* ax;
      const double* aw;
      gauss_legendre01(q.arc_points, ax, aw);
      // Five-point difference of the projection along the chord parameter: truncation h^4 ~1e-8
      // times (l kappa)^4, rounding ~1e-13.
      const double hs = 1e-2;
      auto at = [&](double t) { return sq.project(X + t * (Y - X)); };
      for (int k = 0; k < q.arc_points; ++k) {
        const double t = ax[k];
        const Vec3 P = at(t);
        const Vec3 dP = (at(t - 2 * hs) - 8.0 * at(t - hs) + 8.0 * at(t + hs) - at(t + 2 * hs)) / (12.0 * hs);
        const double ds = aw[k] * dP.norm();
        const Vec3 n = sq.normal(P);
        out.length += ds;
        out.network_force += ds * n;
        out.network_torque += ds * (P - c).cross(n);
      }
    }
    {
      // Sag of the chord midpoint below the surface, to first order in the sag:
      // sag = -phi(m)/|grad phi(m)|, d sag/dm = -n + phi H n / |grad phi|^2.
      const SuperQuadric::Local at_mid = sq.local(mid, gradients);
      const Vec3& gm = at_mid.gradient;
      const double gn = gm.norm();
      const double phi = at_mid.level;
      const double sag = -phi / gn;
      out.sliver_area += (2.0 / 3.0) * l * sag;
      if (gradients && l > 0) {
        const Vec3 e = (Y - X) / l;
        const Vec3 n = gm / gn;
        const Vec3 dsag = 0.5 * (-n + (phi / (gn * gn)) * (at_mid.hessian * n));  // per endpoint
        out.grad_sliver_area.row(i) += ((2.0 / 3.0) * (-sag * e + l * dsag)).transpose();
        out.grad_sliver_area.row(j) += ((2.0 / 3.0) * (sag * e + l * dsag)).transpose();
      }
    }
    // Cap triangle (X, Y, c): column volume (z1+z2+z3)/6 * projected doubled area.
    {
      const double s = (Y.x() - X.x()) * (c.y() - X.y()) - (c.x() - X.x()) * (Y.y() - X.y());
      const double zs = X.z() + Y.z() + c.z();
      out.cap_column_volume += zs * s / 6.0;
      if (gradients) {
        // ds/dX = (Y.y - c.y, c.x - Y.x), ds/dY = (c.y - X.y, X.x - c.x)
        out.grad_cap_column_volume(i, 0) += zs * (Y.y() - c.y()) / 6.0;
        out.grad_cap_column_volume(i, 1) += zs * (c.x() - Y.x()) / 6.0;
        out.grad_cap_column_volume(i, 2) += s / 6.0;
        out.grad_cap_column_volume(j, 0) += zs * (c.y() - X.y()) / 6.0;
        out.grad_cap_column_volume(j, 1) += zs * (X.x() - c.x()) / 6.0;
        out.grad_cap_column_volume(j, 2) += s / 6.0;
      }
    }
    if (!with_forces && !gradients) continue;
    // Sector integrals along the chord w(s) = (1-s) a_i + s a_j.
    double s2 = 0.0, g0 = 0.0, g1 = 0.0;
    Vec3 s3 = Vec3::Zero();
    for (int k = 0; k < q.chord_points; ++k) {
      const Vec3 w = (1.0 - cx[k]) * ai + cx[k] * aj;
      const double N = sq.norm(sq.rotation().transpose() * w);
      const double iN2 = 1.0 / (N * N), iN3 = iN2 / N;
      s2 += cw[k] * iN2;
      s3 += cw[k] * iN3 * w;
      g0 += cw[k] * (1.0 - cx[k]) * iN3;
      g1 += cw[k] * cx[k] * iN3;
    }
    if (with_forces) {
      out.vector_area_lower -= 0.5 * r_s * r_s * s2 * axb;
      out.moment_lower -= (r_s * r_s * r_s / 3.0) * s3.cross(axb);
    }
    if (gradients) {
      // Moving a_i sweeps the arcs (a_i, a_j) and (a_h, a_i) over the sphere of directions:
      // d(vol)/da_i = (a_i x a_j)/3 int (1-s) G(w) ds along the chord (and the mirror term for
      // the previous chord), independent of the pole; positive towards the upper side.
      const double r3 = r_s * r_s * r_s / 3.0;
      out.grad_cone_volume_lower.row(i) += (r3 * g0) * axb.transpose();
      out.grad_cone_volume_lower.row(j) += (r3 * g1) * axb.transpose();
    }
  }

  if (with_cone) out.cone_volume_lower = cone_volume_lower(sq, loop, q);
  return out;
}

}  // namespace

LoopIntegrals loop_integrals(const SuperQuadric& sq, const RowMatX3d& loop, bool gradients,
                             const ConeQuadrature& q, bool with_cone) {
  return loop_terms(sq, loop, gradients, q, with_cone, true);
}

LoopIntegrals loop_energy_terms(const SuperQuadric& sq, const RowMatX3d& loop, bool gradients,
                                const ConeQuadrature& q, bool with_cone) {
  return loop_terms(sq, loop, gradients, q, with_cone, false);
}

double cone_volume_lower(const SuperQuadric& sq, const RowMatX3d& loop, const ConeQuadrature& q) {
  const int m = static_cast<int>(loop.rows());
  if (m < 3) return 0.0;
  const Vec3& c = sq.centre();
  const double r3 = sq.scale() * sq.scale() * sq.scale() / 3.0;
  std::vector<Vec3> a(m);
  for (int i = 0; i < m; ++i) a[i] = loop.row(i).transpose() - c;
  Vec3 n_up = Vec3::Zero();
  for (int i = 0; i < m; ++i) n_up += a[i].cross(a[(i + 1) % m]);
  // Fan from the pole on the side whose cap is smaller (points less spread).
  const double nn = n_up.norm();
  if (nn == 0.0) return 0.0;
  const Vec3 up = n_up / nn;
  double min_up = 1.0, min_down = 1.0;  // smallest cosine of loop directions with +-up
  for (int i = 0; i < m; ++i) {
    const double cu = a[i].dot(up) / a[i].norm();
    min_up = std::min(min_up, cu);
    min_down = std::min(min_down, -cu);
  }
  const bool pole_up = min_up > min_down;
  const Vec3 dir = pole_up ? up : Vec3(-up);
  const Vec3 P = sq.project_radial(c + dir) - c;
  double fan = 0.0;
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    fan += sq.is_sphere() ? r3 * solid_angle(P, a[i], a[j]) : triangle_flux(sq, P, a[i], a[j], q);
  }
  return pole_up ? sq.volume() - fan : -fan;
}

}  // namespace sqfilm
