// Mesh quality figures (angles, edge lengths relative to the sizing field) and the CGAL
// self-intersection test.
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

struct MeshQuality {
  double min_angle_deg, max_angle_deg;
  double min_edge_ratio, max_edge_ratio;  // edge length / local target
};

MeshQuality mesh_quality(const Film& film);
double min_angle_deg(const Film& film);  // the smallest triangle angle alone (cheap)
bool self_intersects(const Film& film);

}  // namespace sqfilm
