// First-order continuation of the equilibrium in the object's pose: the predictor of a warm solve.
//
// At the current film (an equilibrium, or nearly one, at the object's pose p0) the Newton model at
// the new pose p1 = p0 + dp is, to first order in dp,
//     K t - dmu b = -(r + dr/dp dp),    b . t = verr + dverr/dp dp,
// with K a factorised reduced Hessian near the current film (the one the last pose ended with,
// when the mesh is the same: Film::Linearisation), r = g - mu b the Lagrangian gradient and
// verr = V_t - V the volume error.  dr/dp dp and dverr/dp dp are the change of the model when
// the object moves by dp carrying the contact vertices with it; they come from a one-sided
// difference over a small fraction of the move (one extra evaluation).  The predicted film is the
// carried film moved by t along the (carried) directions: its error is second order in dp, where
// carrying alone leaves a first-order error at the contact line.
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

struct PredictorOptions {
  bool enabled = true;
  // The difference quotient moves the object's surface by this much (world units).
  double fd_displacement = 1e-6;
  // A factorisation that needed a larger shift than this (units of RegularisationOptions) is no
  // model of the response (an indefinite or near-singular Hessian: close to a fold); the film is
  // then only carried with the object.
  double max_shift = 1e-2;
  // The model's Hessian is the factorisation the film's last solve ended with (Film::Linearisation:
  // the first corrector step's, at that pose's prediction), as long as the mesh is the same: the
  // prediction then costs a difference quotient and a solve, no factorisation.  Off, or without
  // one (a new mesh; a pose that converged at its prediction), the Hessian is assembled and
  // factorised at the film as it stands, which counts as a Newton iteration.
  bool reuse_factorisation = true;
  // The first corrector step may reuse the prediction's factorisation (the Hessian of the previous
  // pose), as SolverOptions::reuse_steps allows.  Off by default: the first corrector step
  // converges quadratically only on the new Hessian (measured, lam = 10 descent at dz = 0.01:
  // 2.9 steps per pose with a new factorisation first, 3.6 with the old one reused).
  bool corrector_reuses = false;
  // Second order: the corrector's share of a pose is the path's curvature term, which changes
  // little from one pose to the next along a fall or a descent.  The last warm pose's share
  // (Film::path_term), scaled by s^2 with s this move's length along that pose's move, is added
  // to the first-order prediction when the two moves point the same way (the cosine of their
  // angle at least min_alignment, s in [1/2, 2]) and the mesh is the same; the residual left for
  // the corrector then drops from second to third order in the move.
  bool second_order = true;
  double min_alignment = 0.95;
};

struct SolverOptions;
struct SolveReport;
namespace detail {
struct SolveWorkspace;
}

// Moves the object of `film` to (centre, R) and the film to its prediction there (first order,
// plus the path term where it applies); leaves the multiplier estimate, and the first-order
// prediction that the pose's correction is measured from, in the workspace.  Counts its evaluation, factorisation and step.
void predict_pose(Film& film, const Vec3& centre, const Mat3& R, const SolverOptions& opt,
                  detail::SolveWorkspace& ws, SolveReport& rep);

// The largest displacement of a contact vertex when the object moves from its current pose to
// (centre, R) carrying them.
double contact_displacement(const Film& film, const Vec3& centre, const Mat3& R);

// The pose a fraction s of the way from (c0, R0) to (c1, R1): the straight line for the centre,
// the geodesic for the rotation.
void pose_between(const Vec3& c0, const Mat3& R0, const Vec3& c1, const Mat3& R1, double s, Vec3& c, Mat3& R);

}  // namespace sqfilm
