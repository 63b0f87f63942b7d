// Integrals over the part of the object's surface below the contact loop, computed from the loop
// and the analytic surface alone (no mesh of the object).
//
// The loop a_0..a_{m-1} (world points on the object, in the order of the film's inner boundary
// halfedges: counter-clockwise seen from the upper bubble) is closed on the object by the arcs
// where the planes through (c, a_i, a_{i+1}) cut the surface.  S_lower is the surface on the side
// away from sum a_i x a_{i+1} (relative to c); C_lower is the cone from c over S_lower.
//
// Two identities make everything one-dimensional except the cone volume:
//  * homogeneity: the radial function is rho(u) = s / N(R^T u) (SuperQuadric: N = s F, degree
//    one), so a cone over a flat triangle (P, A, B) holds det(P, A, B)/3 * int_ref-triangle
//    s^3 N(R^T y)^-3 of the object;
//  * sectors: S_lower and the planar sectors (c, arc_i) close C_lower, so int n dA and
//    int (x - c) x n dA over S_lower are minus the sector sums, each a 1D integral along a chord.
// The cone volume is a signed fan of flat triangles from a pole P inside the smaller cap, with a
// Gauss rule split where the integration path crosses the surfaces where the integrand of a
// large-exponent object changes fast (the cube's diagonal planes |p_i| = |p_j| for the paper's
// family, see radial_integral); its gradient is a 1D chord integral.
#pragma once
#include "sqfilm/geometry/surfaces.hpp"

namespace sqfilm {

struct LoopIntegrals {
  double length = 0.0;  // of the contact curve of network_force
  double cap_column_volume = 0.0;  // column volume of the fan triangles (a_i, a_{i+1}, c)
  double cone_volume_lower = 0.0;  // object volume inside the cone from c over S_lower
  Vec3 vector_area_lower = Vec3::Zero();  // int_{S_lower} n dA
  Vec3 moment_lower = Vec3::Zero();  // int_{S_lower} (x - c) x n dA
  // int n ds and int (x - c) x n ds (times 2 gamma = 1) along the contact curve: each chord
  // projected onto the surface along the normal (SuperQuadric::project), arc_points Gauss points
  // per chord, the arc element by a difference quotient of the projection; for the sphere these
  // equal sum l_i n(m_i) and sum l_i (m_i - c) x n(m_i) over the chords (l_i length, m_i
  // midpoint).
  Vec3 network_force = Vec3::Zero();
  Vec3 network_torque = Vec3::Zero();
  // Film strip between each chord and the object surface (the chord lies inside the convex
  // object, so the triangles overshoot the true contact line by it): 2/3 * chord * sag.
  double sliver_area = 0.0;
  RowMatX3d grad_sliver_area;  // (m, 3)
  RowMatX3d grad_cap_column_volume;  // (m, 3) w.r.t. the loop points
  RowMatX3d grad_cone_volume_lower;  // (m, 3)
};

struct ConeQuadrature {
  int edge_points = 4;  // Gauss points along each chord for the 2D fan integral
  int panel_points = 8;  // Gauss points per radial panel
  double first_panel = 0.08;  // length of the radial panels next to a break, world units
  double growth = 3.0;  // geometric growth of the panels away from a break
  int chord_points = 8;  // Gauss points for the 1D chord integrals
  int arc_points = 4;  // Gauss points per chord for the network force and torque (see LoopIntegrals)
  // cone_volume_change: Gauss points across a strip, width / this (>= 2); along it, chord / (2 this)
  // (>= edge_points).
  double strip_spacing = 0.01;
  // The rule for the fan a Film adds its strips to, computed about once per solve (see Film):
  // twice the chord points and half the first panel, so that the fan's error (up to 5e-7 for
  // lam = 20 on coarse loops, with a sign that flips with the pole) does not set the volume's
  // accuracy.
  static ConeQuadrature reference_fan() {
    ConeQuadrature q;
    q.edge_points = 8;
    q.first_panel = 0.04;
    return q;
  }
};

// with_cone = false skips the cone volume (the only 2D quadrature), for area-only and force
// evaluations.
LoopIntegrals loop_integrals(const SuperQuadric& sq, const RowMatX3d& loop, bool gradients,
                             const ConeQuadrature& q = ConeQuadrature(), bool with_cone = true);

// The terms of the film's energy and volume alone (sliver_area, cap_column_volume and, with_cone,
// cone_volume_lower, with their gradients), the others left zero: what every evaluation of the
// minimiser needs.  The force terms (five projections onto the surface at each of a chord's
// arc_points, and the sector integrals) cost several times the energy terms and are needed once
// per pose.
LoopIntegrals loop_energy_terms(const SuperQuadric& sq, const RowMatX3d& loop, bool gradients,
                                const ConeQuadrature& q = ConeQuadrature(), bool with_cone = true);

// The cone_volume_lower of loop_integrals alone (the pole fan).
double cone_volume_lower(const SuperQuadric& sq, const RowMatX3d& loop,
                         const ConeQuadrature& q = ConeQuadrature());

// cone_volume_lower(loop) - cone_volume_lower(ref) for two loops of the same length (loop[i] moved
// from ref[i]), as the flux through the strip between them: short rays instead of the pole fan's
// long ones, so it costs a fraction of a fresh fan when the loop has moved little.
double cone_volume_change(const SuperQuadric& sq, const RowMatX3d& ref, const RowMatX3d& loop,
                          const ConeQuadrature& q = ConeQuadrature());

// Gauss-Legendre nodes/weights on [0, 1] (cached, n <= 32).
void gauss_legendre01(int n, const double*& x, const double*& w);

}  // namespace sqfilm
