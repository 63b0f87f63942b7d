// Initial films, meshed in 2D by CGAL's Delaunay mesher and lifted to a horizontal plane:
// the free disk spanning the tube, or the annulus whose inner loop is the cut of the object by
// the plane (the static attached state of any pose that pierces the plane).
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

// Plane z = z_plane; the object is only used for sizing.
Film make_free_film(const Cylinder& wall, const SuperQuadric& object, double z_plane,
                    double target_volume, const Sizing& sizing);

// Throws Error if the plane does not cut the object.
Film make_attached_film(const Cylinder& wall, const SuperQuadric& object, double z_plane,
                        double target_volume, const Sizing& sizing);

// The closed curve where the plane z = z_plane cuts the object, sampled at (about) equal arc
// length with spacing <= spacing, counter-clockwise seen from above.  Empty if no cut.
RowMatX3d plane_section(const SuperQuadric& object, double z_plane, double spacing);

}  // namespace sqfilm
