// The curvature part of the sizing field (Sizing::curvature_angle), measured on the film itself.
#pragma once
#include <vector>

#include "sqfilm/film/film.hpp"

namespace sqfilm {

// Per-vertex edge-length limit angle / kappa_v, with kappa_v the largest dihedral turning per unit
// length over the vertex's interior edges, and at least min_edge; +inf where kappa_v = 0 or
// angle <= 0.  X: one row per vertex slot of m.
std::vector<double> curvature_sizes(const HalfedgeMesh& m, const RowMatX3d& X, double angle, double min_edge);
// The same for the film with its Sizing (curvature_angle, min_edge()); +inf everywhere when
// curvature sizing is off.
std::vector<double> curvature_sizes(const Film& film);

}  // namespace sqfilm
