// The quadrature the pole fans of the cone volume (contact.cpp) and the wetted area
// (wetted_area.cpp) share: where their integrands change fast along a segment, so that both split
// their radial integrals at the same places, and the rule over the strip between two loops.
#pragma once
#include <algorithm>
#include <cmath>

#include "sqfilm/geometry/contact.hpp"
#include "sqfilm/geometry/surfaces.hpp"

namespace sqfilm::detail {

// The most breaks fan_breaks writes, 0 and 1 included.
constexpr int kMaxFanBreaks = 48;

// The per-axis lengths of the scaled body coordinates q = p / unit: the semi-axes, or ones for
// the paper's family (whose planes are the same in p itself, and its products then exact).
inline Vec3 fan_unit(const SuperQuadric& sq) { return sq.paper_family() ? Vec3::Ones() : sq.axes(); }

// Sorted parameters t of [0, 1] (0 and 1 included) where the scaled body-frame segment
// q0 + t dq crosses a place where the gauge's integrand changes fast: the planes |q_i| = |q_j|
// when lam_h = lam_v (the cube's diagonal planes for the paper's family), otherwise the plane
// |q1| = |q2| (the horizontal section's corners) and the rim ||(q1, q2)||_lam_h = |q3|, where the
// horizontal and the vertical terms trade places; and the coordinate planes of every exponent
// that is not an even integer.  Returns their number (at most kMaxFanBreaks).
int fan_breaks(const SuperQuadric& sq, const Vec3& q0, const Vec3& dq, double* breaks);

// The flux of g(X) X through the bilinear patch with corners a_i, a_j (v = 0) and r_i, r_j
// (v = 1), offsets from the centre, oriented by its boundary a_i -> a_j -> r_j -> r_i.  The patch
// is a thin strip, so a tensor Gauss rule with few points across it is as accurate as the long
// rays of a fan: points across as the strip widens, along as many as the fan puts on a chord,
// more for long chords (coarse meshes), where the integrand of a large-lam object varies on a
// scale s/lam.
template <class Density>
double strip_flux(const Vec3& ai, const Vec3& aj, const Vec3& ri, const Vec3& rj, const ConeQuadrature& q,
                  Density g) {
  const double width = std::max((ri - ai).norm(), (rj - aj).norm());
  const double chord = std::max((aj - ai).norm(), (rj - ri).norm());
  const int nv = std::clamp(static_cast<int>(std::ceil(width / q.strip_spacing)), 2, 32);
  const int nu = std::clamp(static_cast<int>(std::ceil(chord / (2.0 * q.strip_spacing))), q.edge_points, 32);
  const double *ux, *uw, *vx, *vw;
  gauss_legendre01(nu, ux, uw);
  gauss_legendre01(nv, vx, vw);
  double I = 0.0;
  for (int b = 0; b < nv; ++b) {
    const double v = vx[b];
    const Vec3 Xu = (1.0 - v) * (aj - ai) + v * (rj - ri);
    for (int k = 0; k < nu; ++k) {
      const double u = ux[k];
      const Vec3 X = (1.0 - v) * ((1.0 - u) * ai + u * aj) + v * ((1.0 - u) * ri + u * rj);
      const Vec3 Xv = (1.0 - u) * (ri - ai) + u * (rj - aj);
      I += vw[b] * uw[k] * X.dot(Xu.cross(Xv)) * g(X);
    }
  }
  return I;
}

}  // namespace sqfilm::detail
