// The leading error of the piecewise-linear film: how much the flat triangles' Lagrangian exceeds
// the smooth film's, estimated from the mesh itself.
//
// Over a triangle T, let q_T be the smooth film's height above T's plane (zero at T's vertices,
// to second order a quadratic).  Expanding the area about T's plane, the discrete Lagrangian
// A_h - mu V_h of the vertex-interpolating mesh exceeds the smooth A - mu V by
//     e = sum_T 1/2 int_T |grad q_T|^2 + O(h^3)
// (the mean-curvature part of the area error cancels against mu times the volume error).
// q_T is taken as the quadratic through T's three vertices and the three vertices opposite T
// across its edges: q_T = -1/2 sum_k beta_k lambda_i lambda_j (lambda the barycentric
// coordinates, beta_k = e_k^T K e_k the second difference along edge k), whose three betas
// match the heights of the opposite vertices above T's plane.  Faces with a boundary edge (no
// opposite vertex) contribute nothing, and a face whose fit is ill-conditioned (its six points
// leave the quadratic nearly undetermined) has its term faded out smoothly as the fit degenerates.
#pragma once
#include "sqfilm/types.hpp"

namespace sqfilm {

// For each face k and each of its corners j, the vertex opposite face k across the edge facing
// corner j (the edge (F(k, j+1), F(k, j+2))), or -1 on a boundary edge.  Faces must be a
// consistently oriented manifold mesh.
RowMatX3i face_opposite_vertices(const RowMatX3i& F, int n_vertices);

// Sum of the per-face excess terms; per_face (optional) is resized to F.rows().
double interpolation_excess(const RowMatX3d& X, const RowMatX3i& F, const RowMatX3i& opposite,
                            VecXd* per_face = nullptr);

}  // namespace sqfilm
