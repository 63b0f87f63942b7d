// Mesh quality figures (angles, edge lengths relative to the sizing field) and the CGAL
// self-intersection test.
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

struct MeshQuality {
  double min_angle_deg, max_angle_deg;
  double min_edge_ratio, max_edge_ratio;  // edge length / local target
};

// True if the angle between u and v is below a bound under 90 degrees whose cosine is cos_bound:
// cos(angle) above cos(bound), with no trigonometry (the solver's small-angle test and the
// upkeep's needle test are this one).
inline bool angle_below(const Vec3& u, const Vec3& v, double cos_bound) {
  const double d = u.dot(v);
  return d > 0 && d * d > cos_bound * cos_bound * u.squaredNorm() * v.squaredNorm();
}

MeshQuality mesh_quality(const Film& film);
double min_angle_deg(const Film& film);  // the smallest triangle angle alone (cheap)
bool self_intersects(const Film& film);

}  // namespace sqfilm
