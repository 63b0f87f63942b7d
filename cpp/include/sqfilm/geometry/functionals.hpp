// The film's energy and volume functionals on a triangle mesh (values, Cartesian gradients and,
// for the Newton method, Hessian blocks).  All are plain functions of arrays so that they can be
// cross-checked one by one against sqfilm.reference.
#pragma once
#include <array>
#include <vector>

#include "sqfilm/types.hpp"

namespace sqfilm {

using Mat9 = Eigen::Matrix<double, 9, 9>;

// Total area sum 1/2 |(x2-x1) x (x3-x1)|.  grad (optional) is resized to X's shape.
double film_area(const RowMatX3d& X, const RowMatX3i& F, RowMatX3d* grad = nullptr);
// Column volume sum (z1+z2+z3)/3 * (projected signed area): the volume between z = 0 and the
// triangles, positive for upward (counter-clockwise seen from above) triangles.
double film_column_volume(const RowMatX3d& X, const RowMatX3i& F, RowMatX3d* grad = nullptr);

// Per-triangle exact Hessians (9x9, vertex-major xyz blocks).
Mat9 triangle_area_hessian(const Vec3& x1, const Vec3& x2, const Vec3& x3);
Mat9 triangle_column_volume_hessian(const Vec3& x1, const Vec3& x2, const Vec3& x3);
// The same Hessians along one direction per vertex: H_ij = d2 A / dt_i dt_j for x_i + t_i d_i
// (3 x 3; what the Newton method on normal displacements needs, without the 9 x 9 detour).
Mat3 triangle_area_hessian_along(const Vec3 x[3], const Vec3 d[3]);
Mat3 triangle_column_volume_hessian_along(const Vec3 x[3], const Vec3 d[3]);

// Chord/arc "gap" of the wall edges E (k x 2, vertex indices, both on the cylinder of radius r):
// the film strip between a boundary chord and the wall circle, which the triangles miss.
// Area: segment(dtheta) * sqrt(1 + (dz / (r dtheta))^2); column volume: segment * (z1 + z2)/2.
// Adding both makes the flat film exact and removes the chord corner-cutting that would let
// boundary vertices bunch up.
struct GapTerms {
  double area = 0.0;
  double volume = 0.0;
};
GapTerms wall_gap(const RowMatX3d& X, const Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>& E,
                  double r, RowMatX3d* grad_area = nullptr, RowMatX3d* grad_volume = nullptr);

}  // namespace sqfilm
