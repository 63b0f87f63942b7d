// Tangential vertex averaging: moves vertices towards the sizing-weighted centroid of their faces
// within the film's tangent plane, and boundary vertices along their loop, which evens out the
// triangles without changing the film's shape to first order.
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

struct VertexAverageOptions {
  int passes = 2;
  double relax = 0.5;  // fraction of the way to the target point moved in one pass
};

// An interior vertex moves relax times the tangential part of the way to the centroid of its
// faces weighted by area / target^2 (so that it drifts to where the sizing wants smaller
// triangles); a boundary vertex moves along its loop towards the midpoint of its two boundary
// neighbours and is projected back onto its surface.
void vertex_average(Film& film, const VertexAverageOptions& opt);

}  // namespace sqfilm
