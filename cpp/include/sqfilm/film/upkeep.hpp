// Mesh upkeep between solves: edge split / collapse / flip against the sizing field, and
// tangential vertex averaging.  Every operation keeps boundary vertices on their exact surfaces
// and refuses changes that would fold the film (pmp-library style is_*_ok guards).
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

struct UpkeepOptions {
  bool split = true;
  bool collapse = true;
  bool flip = true;
  int smooth_passes = 2;  // tangential vertex averaging passes (0: none)
  double smooth_relax = 0.5;
  double split_ratio = 1.4;  // split edges longer than split_ratio * target
  double collapse_ratio = 0.55;  // collapse edges shorter than collapse_ratio * target
};

struct UpkeepReport {
  int splits = 0, collapses = 0, flips = 0;
  bool topology_changed() const { return splits + collapses + flips > 0; }
};

UpkeepReport upkeep(Film& film, const UpkeepOptions& opt);

// Per-vertex edge-length limit from the film's curvature (Sizing::curvature_angle / kappa_v, with
// kappa_v the largest dihedral turning per unit length over the vertex's edges, clamped below at
// Sizing::min_edge()); +inf everywhere when curvature sizing is off.
std::vector<double> curvature_sizes(const Film& film);
// The same for a bare mesh: limit angle / kappa_v, at least min_edge; +inf where kappa_v = 0.
std::vector<double> curvature_sizes(const HalfedgeMesh& m, const RowMatX3d& X, double angle, double min_edge);
int equiangulate(Film& film, int max_passes = 6);
void vertex_average(Film& film, int passes, double relax);

}  // namespace sqfilm
