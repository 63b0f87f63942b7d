// Mesh upkeep between solves: edge split / collapse / flip against the sizing field, then
// tangential vertex averaging.  Every operation keeps boundary vertices on their exact surfaces
// (free slip: a boundary vertex moves along its wall or object) and refuses changes that would
// fold the film, with the mesh's flip_ok / collapse_ok guards first.
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

// The solver asks for an upkeep when an edge is longer than this times split_ratio times its
// target: the slack keeps an edge just split from asking again as the film moves.
constexpr double kUpkeepAskSlack = 1.1;

struct UpkeepOptions {
  bool split = true;
  bool collapse = true;
  bool flip = true;
  int smooth_passes = 2;  // tangential vertex averaging passes (0: none)
  double smooth_relax = 0.5;
  double split_ratio = 1.4;  // split edges longer than split_ratio * target
  double collapse_ratio = 0.55;  // collapse edges shorter than collapse_ratio * target
  // Also collapse, where the collapse rules allow, a chord of a boundary loop (the object's or
  // the wall's) opposite a triangle's smallest angle when that angle is below this (degrees, in
  // [0, 60); 0: off): a needle on the loop, which no split removes (the apex keeps its angle) and
  // which the solver would otherwise ask about at every solve.  It is the solver's
  // UpkeepPolicy::min_angle_deg by default; change the two together.
  double needle_angle_deg = 20.0;
  // ... if that chord is shorter than this times its target (>= 0; 0: none): a loop denser than
  // its sizing asks.
  // A chord at its target stays (near detachment on a rounded edge, where the curvature sizing
  // wants the contact line fine, collapsing such chords moved the corrected force by 2.8e-3).
  // Such a collapse may leave edges up to the length at which the solver asks for a split
  // (kUpkeepAskSlack split_ratio), not only up to the split length: the needle comes from a first
  // ring that far out, and the next upkeep splits what it then finds too long.
  double needle_chord_ratio = 0.8;
};

struct UpkeepReport {
  int splits = 0, collapses = 0, flips = 0;
  bool topology_changed() const { return splits + collapses + flips > 0; }
};

// In order: split the long edges (longest first), collapse the short ones (shortest first) and
// then the bases of needles, flip towards Delaunay, then, with smooth_passes > 0, average and
// flip again.
UpkeepReport upkeep(Film& film, const UpkeepOptions& opt);

// Flips interior edges whose opposite angles sum beyond pi (up to max_passes passes, while any
// edge flips); returns the number of flips.
int equiangulate(Film& film, int max_passes = 6);

}  // namespace sqfilm
