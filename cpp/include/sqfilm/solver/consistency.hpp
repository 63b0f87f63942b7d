// A posteriori correction of an equilibrated film for the leading error of its piecewise-linear
// discretisation.
//
// At a discrete equilibrium the discrete energy E_h = A_h exceeds the smooth film's E by the
// interpolation excess e of its Lagrangian (interpolation_error.hpp) plus terms of higher order.
// Forces, torques and the pressure jump are derivatives of the equilibrium energy along the
// object's pose and the lower volume (F = -dE/dc, tau = -dE/dtheta, dp = dE/dV_t), so each has
// the error de/dpose: the corrected values are
//     A - e,   dp - de/dV_t,   F + de/dc,   tau + de/dtheta.
// de/dpose is taken along the equilibrium path: for each of the six rigid motions of the object
// (contact vertices projected onto the moved object from where they were, see consistency.cpp)
// and for a change of V_t, the film's first-order response is found by Newton steps of the
// constrained problem from the rigidly moved film (along the current normals, as the solver
// moves it), all with the factorisation of the equilibrium's own reduced Hessian, and e is
// differenced over the step.
#pragma once
#include "sqfilm/film/film.hpp"

namespace sqfilm {

struct CorrectionOptions {
  // Forward differences: the O(step) error is ~0.1 de/dpose per unit step (measured), so 1e-5
  // leaves ~1e-6 of it; rounding stays near 1e-10.
  double step = 1e-5;  // pose step (translation in world units, rotation in radians)
  double volume_step = 1e-5;  // V_t step (world units^3)
  // Newton steps of each linear response (see consistency.cpp).  One leaves the chord step's
  // error, which moves the correction by under 5e-4 of itself (4.3e-4 at most along the lam = 10
  // descent against two steps), far below its own accuracy, for a quarter less time than two
  // (4.8 against 6.4 ms per pose there).
  int response_steps = 1;
};

// The amounts to add to the film's area, pressure jump, total force and total torque.
struct Correction {
  double area = 0.0;  // -e
  double dp = 0.0;  // -de/dV_t
  Vec3 force = Vec3::Zero();  // de/dc
  Vec3 torque = Vec3::Zero();  // de/dtheta about the object's centre
  double excess = 0.0;  // e
};

// Zero for a film without contact (flat at equilibrium, e = 0).  The film must be at a converged
// equilibrium (its pressure_jump the multiplier); throws Error if its reduced Hessian cannot be
// factorised.
Correction consistency_correction(const Film& film, const CorrectionOptions& opt = CorrectionOptions());

// Forces with the correction applied: Fp and taup with the corrected pressure jump on the same
// S_lower, Fn and taun the rest of the corrected totals.
Forces corrected_forces(const Film& film, const Correction& c);

}  // namespace sqfilm
