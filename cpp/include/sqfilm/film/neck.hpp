// The narrowest neck of an attached film: how short a closed curve on the film can be and still
// separate its contact loop from its other boundary (the wall's rim).
//
// An attached film leaves the object in two ways.  Its contact loop can shrink over the object
// to nothing (the loop_collapsed test of the solver), or, where the film leaves the object at an
// obtuse contact angle, the film itself can narrow into a neck above the loop and pinch off
// there, leaving the loop where it is.  The pinch is the same event for the model (no attached
// equilibrium: the film closes over the object), but the mesh cannot follow a neck narrower than
// its edges, so the solver has to recognise one when it is that narrow.
//
// The curves measured are the level curves of the graph distance d from the loop (Dijkstra
// along the edges, d = 0 on the loop): for every level s between 0 and the smallest d on the
// other boundary, the curve d = s (linear interpolation in each face) separates the loop from
// that boundary, so its length bounds the shortest separating curve from above.  Its length
// L(s) is linear between consecutive vertex distances (in each face the segment grows linearly
// from the face's smallest d to its middle one and shrinks to its largest), so the smallest L is
// one of those pieces' end values (limits from inside the piece); at s -> 0 it is the loop's own
// length, at the top the limit of the levels just below the other boundary's nearest vertex.
#pragma once
#include <limits>
#include <vector>

#include "sqfilm/film/film.hpp"

namespace sqfilm {

struct Neck {
  double length = std::numeric_limits<double>::infinity();  // the shortest level curve found
  double level = 0.0;  // its distance from the loop along the film
};

// Over a mesh: `loop` the vertices at distance 0, `others` the vertices of the boundary to be
// separated from.  Empty `others`: every level up to the largest distance, where the level curve
// shrinks to nothing unless the farthest vertices form a whole ring (a test's use, not a film's).
// Vertices out of reach of the loop do not count.
Neck narrowest_neck(const RowMatX3d& X, const RowMatX3i& F, const std::vector<int>& loop,
                    const std::vector<int>& others);

// Of an attached film, between its object loop and its wall loop; a free film has no neck
// (infinite length).
Neck narrowest_neck(const Film& film);

}  // namespace sqfilm
