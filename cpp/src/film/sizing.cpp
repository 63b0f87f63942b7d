#include "sqfilm/film/sizing.hpp"

#include <algorithm>

namespace sqfilm {

double Sizing::at(const Vec3& x, const SuperQuadric& sq) const {
  const double d = std::max(0.0, sq.distance_estimate(x));
  return std::clamp(edge_near + growth * d, edge_near, edge_far);
}

}  // namespace sqfilm
