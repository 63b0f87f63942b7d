// The wetted area |S_lower| (the object's surface below the contact loop, contact.hpp) and its
// gradient with respect to the loop points, from the loop alone; and the surface conormal along
// the contact curve, which the contact angle adds to the line force.
//
// Let F be the object's gauge: degree-one homogeneous, the surface F(y) = 1 (y = x - c); here
// F(y) = norm(R^T y) / s and grad F = gradient(x) / s (s the object's scale()).  A surface point x = u / F(u) over the
// unit direction u is at distance rho = 1 / F(u), and x . n = 1 / |grad F(x)| (Euler: x . grad F =
// F = 1), so dA = rho^2 dOmega / (n . u) = |grad F(u)| F(u)^-3 dOmega.  The density
// g(y) = |grad F(y)| F(y)^-3 is homogeneous of degree -3, so g(y) y is divergence-free and its
// flux through any surface spanning a cone of directions is the area the cone cuts from the
// object.  |S_lower| is therefore the cone volume's pole fan (contact.cpp) with g in place of
// F^-3 / 3, and its gradient the same one-dimensional chord integral.  For a sphere of radius r,
// g = r^2 / |y|^3: |S_lower| = r^2 Omega_lower = 3 V_cone / r.
#pragma once
#include "sqfilm/geometry/contact.hpp"

namespace sqfilm {

// The whole surface area of the object: the flux of g y through the 48 triangles into which the
// planes |q_i| = |q_j| cut the faces of the cube |q|_inf = 1 in the scaled body coordinates
// q = p / axes (a rule graded towards every edge of them in both directions, and towards the
// rim, where the rim of a lam_h != lam_v object crosses them).  Independent of the pose.
double object_surface_area(const SuperQuadric& sq, const ConeQuadrature& q = ConeQuadrature());

// |S_lower| for the loop (m, 3): a fan of flat triangles from a pole inside the smaller of the two
// caps, the upper cap's area subtracted from the whole when the pole is up.  surface_area: the
// object's object_surface_area if known (negative: computed here, when needed).
double wetted_area(const SuperQuadric& sq, const RowMatX3d& loop, const ConeQuadrature& q = ConeQuadrature(),
                   double surface_area = -1.0);

// wetted_area(loop) - wetted_area(ref) for two loops of one length (loop[i] moved from ref[i]):
// the flux of g y through the strip of bilinear patches between them, as cone_volume_change
// (contact.hpp) does for the cone volume, at a fraction of a fresh fan's cost.
double wetted_area_change(const SuperQuadric& sq, const RowMatX3d& ref, const RowMatX3d& loop,
                          const ConeQuadrature& q = ConeQuadrature());

// d|S_lower| / d loop point (m, 3): moving a_i sweeps the arcs (a_{i-1}, a_i) and (a_i, a_{i+1})
// over the sphere of directions, so the row is (a_i x a_{i+1}) int_0^1 (1 - s) g(w) ds along the
// chord w(s) = (1 - s) a_i + s a_{i+1}, plus the mirror term of the previous chord: positive
// towards the upper side, zero along a_i (a radial move changes no direction).
RowMatX3d wetted_area_gradient(const SuperQuadric& sq, const RowMatX3d& loop,
                               const ConeQuadrature& q = ConeQuadrature());

// int mu ds and int (x - c) x mu ds along the contact curve of LoopIntegrals::network_force (the
// chords projected onto the surface, the same Gauss points and arc element), where
// mu = n x t is the unit conormal of S_lower at its boundary pointing out of it (tangent to the
// object, normal to the curve, towards the upper side; t the curve's unit tangent in loop order).
struct ConormalIntegrals {
  Vec3 force = Vec3::Zero();
  Vec3 torque = Vec3::Zero();
};
ConormalIntegrals surface_conormal(const SuperQuadric& sq, const RowMatX3d& loop,
                                   const ConeQuadrature& q = ConeQuadrature());

// g(y) = |grad F(y)| F(y)^-3 for a world-frame offset y from the centre (see above).
double wetted_area_density(const SuperQuadric& sq, const Vec3& y);

}  // namespace sqfilm
