// Where the integrands of the pole fans (the cone volume, contact.cpp, and the wetted area,
// wetted_area.cpp) change fast along a segment: shared so that both split their radial integrals
// at the same places.
#pragma once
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

}  // namespace sqfilm::detail
