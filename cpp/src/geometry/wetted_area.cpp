#include "sqfilm/geometry/wetted_area.hpp"

#include "fan_breaks.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace sqfilm {

double wetted_area_density(const SuperQuadric& sq, const Vec3& y) {
  // F = norm / s and |grad F| = |gradient| / s, so |grad F| F^-3 = s^2 |gradient| / norm^3.
  const double N = sq.norm(sq.rotation().transpose() * y);
  const double r = sq.scale();
  return r * r * sq.gradient(sq.centre() + y).norm() / (N * N * N);
}

namespace {

// Calls panel(lo, hi) on panels of [a, b] graded geometrically from both ends towards the middle,
// the first of length h0 (in units of [a, b]'s parameter).
template <class Panel>
void graded(double a, double b, double h0, double growth, Panel&& panel) {
  double lo = a, hi = b, h = h0;
  while (hi - lo > 2.0 * h) {
    panel(lo, lo + h);
    panel(hi - h, hi);
    lo += h;
    hi -= h;
    h *= growth;
  }
  if (hi - lo > h) {
    const double m = 0.5 * (lo + hi);
    panel(lo, m);
    panel(m, hi);
  } else {
    panel(lo, hi);
  }
}

// The breaks (fan_breaks, 0 and 1 included) of the world-frame offset segment P -> w.
int segment_breaks(const SuperQuadric& sq, const Vec3& P, const Vec3& w, double* breaks) {
  const Mat3& R = sq.rotation();
  const Vec3 inv = detail::fan_unit(sq).cwiseInverse();
  return detail::fan_breaks(sq, (R.transpose() * P).cwiseProduct(inv), (R.transpose() * (w - P)).cwiseProduct(inv),
                            breaks);
}

// int_0^1 tau g(P + tau (w - P)) dtau, split where g changes fast and graded towards each break.
double radial_integral(const SuperQuadric& sq, const Vec3& P, const Vec3& w, const ConeQuadrature& q) {
  double breaks[detail::kMaxFanBreaks];
  const int nb = segment_breaks(sq, P, w, breaks);
  const double* gx;
  const double* gw;
  gauss_legendre01(q.panel_points, gx, gw);
  double total = 0.0;
  auto panel = [&](double a, double b) {
    double s = 0.0;
    for (int k = 0; k < q.panel_points; ++k) {
      const double t = a + (b - a) * gx[k];
      s += gw[k] * t * wetted_area_density(sq, P + t * (w - P));
    }
    total += (b - a) * s;
  };
  const double h0 = q.first_panel / std::max((w - P).norm(), 1e-300);
  for (int k = 0; k + 1 < nb; ++k)
    if (breaks[k + 1] > breaks[k]) graded(breaks[k], breaks[k + 1], h0, q.growth, panel);
  return total;
}

// Flux of g(y) y through the flat triangle (A, B, C) (offsets from the centre): with
// y = A + tau (w(s) - A), w(s) = (1 - s) B + s C, y . (y_tau x y_s) = tau det(A, B, C), so the flux
// is det int int tau g.  `graded_edge`: the s integral on panels graded towards both ends of the
// edge (the whole-surface triangles, whose edges lie on the diagonal planes); otherwise one Gauss
// rule of q.edge_points (the fan's chords, short against the scale of the density).
double triangle_flux(const SuperQuadric& sq, const Vec3& A, const Vec3& B, const Vec3& C, const ConeQuadrature& q,
                     bool graded_edge) {
  const double det = A.dot(B.cross(C));
  if (det == 0.0) return 0.0;
  const double* ex;
  const double* ew;
  gauss_legendre01(q.edge_points, ex, ew);
  double I = 0.0;
  auto edge_panel = [&](double a, double b) {
    double s = 0.0;
    for (int k = 0; k < q.edge_points; ++k) {
      const double t = a + (b - a) * ex[k];
      s += ew[k] * radial_integral(sq, A, (1.0 - t) * B + t * C, q);
    }
    I += (b - a) * s;
  };
  if (graded_edge) {
    // Split where the edge itself crosses a break (the rim of a rod, which runs across the cube's
    // faces), and graded towards those and the edge's ends.
    double breaks[detail::kMaxFanBreaks];
    const int nb = segment_breaks(sq, B, C, breaks);
    const double h0 = q.first_panel / std::max((C - B).norm(), 1e-300);
    for (int k = 0; k + 1 < nb; ++k)
      if (breaks[k + 1] > breaks[k]) graded(breaks[k], breaks[k + 1], h0, q.growth, edge_panel);
  } else {
    edge_panel(0.0, 1.0);
  }
  return det * I;
}

}  // namespace

double wetted_area_change(const SuperQuadric& sq, const RowMatX3d& ref, const RowMatX3d& loop,
                          const ConeQuadrature& q) {
  const int m = static_cast<int>(loop.rows());
  if (ref.rows() != m) throw Error("wetted_area_change: the two loops differ in length");
  const Vec3& c = sq.centre();
  double strip = 0.0;
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    if (loop.row(i) == ref.row(i) && loop.row(j) == ref.row(j)) continue;
    strip += detail::strip_flux(loop.row(i).transpose() - c, loop.row(j).transpose() - c, ref.row(i).transpose() - c,
                                ref.row(j).transpose() - c, q, [&](const Vec3& X) { return wetted_area_density(sq, X); });
  }
  return -strip;  // the flux counts the upper cap; S_lower is its complement
}

double object_surface_area(const SuperQuadric& sq, const ConeQuadrature& q) {
  const Mat3& R = sq.rotation();
  // The cube |q|_inf = 1 in the scaled body coordinates: its triangles' edges lie on the breaks
  // |q_i| = |q_j| and on the coordinate planes; the graded rules find the rim inside them.
  const Vec3 unit = detail::fan_unit(sq);
  double total = 0.0;
  // Face k = +-1 of the body cube: centre e, and its 8 triangles (e, e + s1 u + ..., ...) between
  // the face's edge midpoints and corners, each oriented outward.
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {1.0, -1.0}) {
      const Vec3 e = sign * Vec3::Unit(axis);
      const Vec3 u = Vec3::Unit((axis + 1) % 3), v = Vec3::Unit((axis + 2) % 3);
      Vec3 ring[8];
      for (int k = 0; k < 8; ++k) {
        const double ang = 0.25 * M_PI * k;
        const double cu = std::round(std::cos(ang) * std::sqrt(2.0)), cv = std::round(std::sin(ang) * std::sqrt(2.0));
        ring[k] = e + std::clamp(cu, -1.0, 1.0) * u + std::clamp(cv, -1.0, 1.0) * v;
      }
      for (int k = 0; k < 8; ++k) {
        const Vec3 B = R * ring[k].cwiseProduct(unit), C = R * ring[(k + 1) % 8].cwiseProduct(unit),
                   A = R * e.cwiseProduct(unit);
        const double f = triangle_flux(sq, A, B, C, q, true);
        total += std::abs(f);  // every triangle is swept once; its orientation is the face's
      }
    }
  return total;
}

double wetted_area(const SuperQuadric& sq, const RowMatX3d& loop, const ConeQuadrature& q, double surface_area) {
  const int m = static_cast<int>(loop.rows());
  if (m < 3) return 0.0;
  const Vec3& c = sq.centre();
  std::vector<Vec3> a(m);
  for (int i = 0; i < m; ++i) a[i] = loop.row(i).transpose() - c;
  Vec3 n_up = Vec3::Zero();
  for (int i = 0; i < m; ++i) n_up += a[i].cross(a[(i + 1) % m]);
  const double nn = n_up.norm();
  if (nn == 0.0) return 0.0;
  // The pole on the side whose cap is smaller (the loop's directions spread less from it): the
  // fan's triangles then stay away from the centre, where the density is singular.
  const Vec3 up = n_up / nn;
  double min_up = 1.0, min_down = 1.0;
  for (int i = 0; i < m; ++i) {
    const double cu = a[i].dot(up) / a[i].norm();
    min_up = std::min(min_up, cu);
    min_down = std::min(min_down, -cu);
  }
  const bool pole_up = min_up > min_down;
  // On the surface, as the loop points are: the panels' lengths are in world units.
  const Vec3 P = sq.project_radial(c + (pole_up ? up : Vec3(-up))) - c;
  double fan = 0.0;
  for (int i = 0; i < m; ++i) fan += triangle_flux(sq, P, a[i], a[(i + 1) % m], q, false);
  // Seen from the pole the loop runs counter-clockwise about up: the fan is the upper cap's area
  // from the upper pole, minus the lower cap's from the lower one.
  if (!pole_up) return -fan;
  const double whole = surface_area >= 0.0 ? surface_area : object_surface_area(sq, q);
  return whole - fan;
}

RowMatX3d wetted_area_gradient(const SuperQuadric& sq, const RowMatX3d& loop, const ConeQuadrature& q) {
  const int m = static_cast<int>(loop.rows());
  RowMatX3d G = RowMatX3d::Zero(m, 3);
  if (m < 3) return G;
  const Vec3& c = sq.centre();
  const double* cx;
  const double* cw;
  gauss_legendre01(q.chord_points, cx, cw);
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    const Vec3 ai = loop.row(i).transpose() - c, aj = loop.row(j).transpose() - c;
    double g0 = 0.0, g1 = 0.0;
    for (int k = 0; k < q.chord_points; ++k) {
      const double g = wetted_area_density(sq, (1.0 - cx[k]) * ai + cx[k] * aj);
      g0 += cw[k] * (1.0 - cx[k]) * g;
      g1 += cw[k] * cx[k] * g;
    }
    const Vec3 axb = ai.cross(aj);
    G.row(i) += g0 * axb.transpose();
    G.row(j) += g1 * axb.transpose();
  }
  return G;
}

ConormalIntegrals surface_conormal(const SuperQuadric& sq, const RowMatX3d& loop, const ConeQuadrature& q) {
  ConormalIntegrals out;
  const int m = static_cast<int>(loop.rows());
  if (m < 3) return out;
  const Vec3& c = sq.centre();
  const double* ax;
  const double* aw;
  gauss_legendre01(q.arc_points, ax, aw);
  const double hs = 1e-2;  // the five-point difference of LoopIntegrals::network_force
  for (int i = 0; i < m; ++i) {
    const Vec3 X = loop.row(i).transpose(), Y = loop.row((i + 1) % m).transpose();
    auto at = [&](double t) { return sq.project(X + t * (Y - X)); };
    for (int k = 0; k < q.arc_points; ++k) {
      const double t = ax[k];
      const Vec3 P = at(t);
      const Vec3 dP = (at(t - 2 * hs) - 8.0 * at(t - hs) + 8.0 * at(t + hs) - at(t + 2 * hs)) / (12.0 * hs);
      // mu ds = n x t ds = n x dP dt: the tangent's part along n (round-off) drops out.
      const Vec3 mu_ds = aw[k] * sq.normal(P).cross(dP);
      out.force += mu_ds;
      out.torque += (P - c).cross(mu_ds);
    }
  }
  return out;
}

}  // namespace sqfilm
