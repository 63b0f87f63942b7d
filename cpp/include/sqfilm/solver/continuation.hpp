// Continuation in the object's pose with automatic step control, and the attached equilibrium
// from scratch by continuation from a pose where it is known exactly.
//
// Each step is a warm solve (predictor + Newton, solver/predictor.hpp) from the previous
// converged film.  A solve in at most easy_iterations Newton iterations lets the next step grow,
// one in more than hard_iterations makes it shrink; a failed one is undone and retried at a
// shorter step; a step that would have to shrink below min_step ends the branch there (near a
// fold of the attached state, where it ceases to exist).
#pragma once
#include <cmath>

#include "sqfilm/film/film.hpp"

namespace sqfilm {

// Steps are measured by the largest displacement of a contact vertex carried with the object.
struct ContinuationOptions {
  double first_step = 0.05;
  double max_step = 0.4;
  double min_step = 1e-3;
  double grow = 1.6;
  int easy_iterations = 4;
  int hard_iterations = 8;
  double slow_down = 0.7;  // after a hard step
  double shrink = 0.5;  // after a failed step
  int max_step_iterations = 12;  // Newton iterations of one step before it counts as failed
  // A branch that would end (not by a collapse) is followed on from there: first with twice the
  // iterations per step, then on the mesh as it stands (no upkeep); only a branch that ends in
  // every attempt ends.  0: none, 1: the first, 2: both.
  int finish_attempts = 2;
  // attached_by_continuation starts where the flat film meets the object within this much of a
  // right angle (the largest |n_z| of the object's normal along the cut).
  double start_slope = 0.05;
  // ... and first keeps the mesher's film, spaces its boundary loops evenly and averages its
  // interior this many more passes.
  int start_smoothing = 8;
  // ... and follows the path on a mesh coarser by halvings of the edge, up to this edge near the
  // object, refining it at the pose (a finer sizing than this costs the path at its fine mesh).
  double coarse_edge = 0.08;
  // ... and starts the object, and turns it from its start rotation to its own, where it and every
  // rotation on the way keep this far from the tube wall [L]: nearer the axis than its target, if
  // need be (an object sliding along the wall), and carries it out to its place with the rest of
  // the path.
  double wall_clearance = 0.25;
};

struct SolverOptions;
struct SolveReport;
enum class SolveStatus;

// Follows the film's equilibrium from its object's current pose to (centre, R): the centre on a
// straight line, the rotation on the geodesic, both at the same pace.  Each step's solve gets at
// most min(opt.max_iterations, max_step_iterations) iterations (20 times max_step_iterations for
// the gradient method, whose steps are many and cheap).  Returns Converged at the
// target, or BranchEnded (LoopCollapsed when the last failure was a collapse) when the step had
// to shrink below min_step (after the attempts of co.finish_attempts to go on):
// the film is then the last converged one.  Adds its work to `rep`.
SolveStatus continue_to_pose(Film& film, const Vec3& centre, const Mat3& R, const SolverOptions& opt,
                             const ContinuationOptions& co, SolveReport& rep);

// The rotation whose body axes are the world's axes (a signed permutation) nearest to R: the start
// of the path to R (for the paper's family the same surface as R's up to the smallest rotation,
// a symmetry of |p1|^lam + |p2|^lam + |p3|^lam).  For the sphere (lam = 2), R itself; any other
// lam (0 for objects outside the paper's family) gives the signed permutation.
Mat3 symmetric_start_rotation(int lam, const Mat3& R);

// The attached equilibrium at (object's centre, rotation) from scratch.  Start: the object in
// symmetric_start_rotation above (x0, y0), at the height nearest to the target's at which the flat
// film z = rest_height (h/2 for the one film of a tube) meets its vertical faces within start_slope of a right angle (for the sphere only
// its equator, z0 = rest_height; for a cube the band of its flat faces).  That film is an equilibrium
// up to the volume, which one Newton step puts right by a small vertical shift (at z0 = rest_height:
// half the object lies below it).  Then continuation (by Newton, whatever opt.method): the
// rotation about the centre to R, then the centre to its target (where the object above (x0, y0),
// or turning it there, would bring it within co.wall_clearance of the wall, the start and the turn
// are moved towards the axis until it clears the wall all the way).  rep.status
// is Converged at the target; otherwise the branch ended before it (no attached state there) and
// the film is the last converged one on the way.
// contact_angle: the film's (Film::contact_angle); away from pi/2 the start is first followed in
// the angle from pi/2 (continue_contact_angle), at the start pose, before the pose is.
Film attached_by_continuation(const Cylinder& wall, const SuperQuadric& object, double rest_height,
                              double target_volume, const Sizing& sizing, const SolverOptions& opt,
                              SolveReport& rep, double contact_angle = M_PI / 2);
// Follows the film's equilibrium at its pose from its contact angle to `theta`, with the step
// control of continue_to_pose (steps in radians; first_step and min_step are read as radians
// times r_s, the scale by which the contact line moves).  Returns Converged or BranchEnded.
SolveStatus continue_contact_angle(Film& film, double theta, const SolverOptions& opt, const ContinuationOptions& co,
                                   SolveReport& rep);

}  // namespace sqfilm
