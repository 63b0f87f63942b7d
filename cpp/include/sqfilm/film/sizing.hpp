// The sizing field: the target edge length of the film at a point.
#pragma once
#include "sqfilm/geometry/surfaces.hpp"

namespace sqfilm {

// Target edge length: edge_near at the object, growing linearly with the distance from it, capped
// at edge_far; and, where the film is strongly curved, no longer than curvature_angle / kappa (an
// edge spans at most that angle of the surface's turning; 0 switches it off), but not below
// edge_min (0: edge_near / 2), which bounds the cost of a thin neck.  The curvature part is
// evaluated on the film itself (curvature_sizing.hpp).
struct Sizing {
  double edge_near = 0.08;
  double edge_far = 0.4;
  double growth = 0.3;
  double curvature_angle = 0.0;
  double edge_min = 0.0;
  // The distance part at x: edge_near + growth * distance to the object, within [edge_near, edge_far].
  double at(const Vec3& x, const SuperQuadric& sq) const;
  double min_edge() const { return edge_min > 0 ? edge_min : 0.5 * edge_near; }
};

}  // namespace sqfilm
