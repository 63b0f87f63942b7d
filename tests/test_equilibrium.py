"""Physics of the static film: closed forms, exact symmetric states, mesh refinement.

Every test checks a fact that does not come from sqfilm itself: the flat film's height from the
volume constraint alone, the sphere at mid-height (flat annulus, zero pressure jump), and
convergence under mesh refinement.
"""

import math

import numpy as np
import pytest

import sqfilm
from sqfilm.core import equilibria
from sqfilm.core.native import native


def _film(cfg, z0, attached=None, x0=0.0):
    obj = equilibria.make_object(cfg, [x0, 0.0, z0], cfg.initial_rotation())
    film, _ = equilibria.build_film(cfg, obj, attached)
    report = equilibria.solve(cfg, film)
    return film, report


@pytest.mark.parametrize("lam, height", [(2, 4.958333333), (10, 4.92365)])
def test_free_film_above_the_object_is_flat_at_the_volume_height(lam, height):
    """Object above the film: the film is the plane z = h/2 - V_obj/(2 pi r_c^2) (4.9583 for
    lam = 2, 4.9237 for lam = 10) to 1e-6, its area pi r_c^2 (the wall gap terms make the chord
    polygon exact, so 1e-10 relative), and the pressure jump vanishes (|dp| < 1e-8)."""
    cfg = sqfilm.Config(lam=lam)
    res = sqfilm.equilibrium(cfg, centre=[0, 0, 6.5])
    assert not res.attached and res.converged
    assert abs(cfg.flat_height_above - height) < 5e-5
    assert np.abs(res.vertices[:, 2] - cfg.flat_height_above).max() < 1e-6
    assert res.area == pytest.approx(math.pi * cfg.r_c**2, rel=1e-10)
    assert abs(res.dp) < 1e-8
    assert res.volume_lower == pytest.approx(cfg.target_volume, rel=1e-11)


def test_free_film_below_the_object_is_flat_at_the_raised_height():
    """Object entirely in the lower bubble (attached=False): flat at h/2 + V_obj/(2 pi r_c^2)."""
    cfg = sqfilm.Config(lam=10)
    res = sqfilm.equilibrium(cfg, centre=[0, 0, 2.5], attached=False)
    assert np.abs(res.vertices[:, 2] - cfg.flat_height_below).max() < 1e-6
    assert abs(res.dp) < 1e-8


def test_sphere_at_mid_height_gives_the_flat_annulus():
    """Sphere centred at z0 = 5: by symmetry the film is the flat annulus z = 5 with dp = 0 and no
    force or torque (1e-8). Its discrete area is pi r_c^2 (exact with the wall gaps) minus the
    contact polygon minus the chord slivers (2/3 chord x sag); against the exact annulus
    pi (r_c^2 - r_s^2) the only error left is segment - sliver per chord, O(chord^5), which the
    test computes from the loop (agreement 1e-9) and which is below 1e-6 here."""
    cfg = sqfilm.Config(lam=2)
    film, rep = _film(cfg, 5.0)
    X = film.vertices
    assert np.abs(X[:, 2] - 5.0).max() < 1e-9
    assert abs(film.dp) < 1e-8
    f = film.forces()
    for key in ("Fn", "Fp", "taun", "taup"):
        assert np.abs(getattr(f, key)).max() < 1e-8, key
    loop = X[film.object_loop][:, :2]
    nxt = np.roll(loop, -1, axis=0)
    cross = loop[:, 0] * nxt[:, 1] - loop[:, 1] * nxt[:, 0]
    dth = np.arctan2(np.abs(cross), np.einsum("ij,ij->i", loop, nxt))
    segment = 0.5 * (dth - np.sin(dth))
    sliver = (2.0 / 3.0) * 2 * np.sin(dth / 2) * (1 - np.cos(dth / 2))
    exact = math.pi * (cfg.r_c**2 - cfg.r_s**2)
    assert film.area() == pytest.approx(exact + np.sum(segment - sliver), abs=1e-9)
    assert abs(film.area() - exact) < 1e-6


def test_attached_state_below_rest_plane_sphere_forces_have_the_paper_signs():
    """Sphere below the film centre (z0 = 4.5): the film pulls up (Fn_z > 0) and the pressure
    force is about ten times smaller with the same sign; above (z0 = 5.6) both pull down."""
    cfg = sqfilm.Config(lam=2)
    lo = sqfilm.equilibrium(cfg, centre=[0, 0, 4.5])
    hi = sqfilm.equilibrium(cfg, centre=[0, 0, 5.6])
    assert lo.Fn[2] > 0 and lo.Fp[2] > 0 and hi.Fn[2] < 0 and hi.Fp[2] < 0
    for r in (lo, hi):
        assert 5 < abs(r.Fn[2] / r.Fp[2]) < 40


def test_metastable_attached_state_by_continuation_beats_the_free_film():
    """Sphere just above the film (z0 = 6.0, bottom 0.04 above it): the attached state reached
    by continuation from a piercing pose has less area than the free flat film (pi r_c^2), and
    its contact line lies well above the sphere's bottom (the main state, not the small neck)."""
    cfg = sqfilm.Config(lam=2)
    res = sqfilm.equilibrium(cfg, centre=[0, 0, 6.0], attached=True)
    assert res.attached and res.converged
    assert res.area < math.pi * cfg.r_c**2
    free = sqfilm.equilibrium(cfg, centre=[0, 0, 6.0])
    assert not free.attached
    # The main state: contact line 0.43 above the bottom (measured); the small neck would sit
    # within a few hundredths of it.
    film, _ = _film(cfg, 6.0, attached=True)
    loop_z = film.vertices[film.object_loop, 2]
    assert loop_z.min() - film.object.z_min() > 0.3


def test_film_is_valid_after_equilibrium():
    """Connectivity valid, boundary vertices on their surfaces to 1e-12, minimum angle above the
    stated bound of 15 degrees, no self-intersection (CGAL), for a tilted off-centre cube."""
    cfg = sqfilm.Config(lam=10, phi0=0.2 * math.pi, theta0=0.3 * math.pi)
    film, rep = _film(cfg, 4.8, x0=1.0)
    film.validate(1e-12)
    assert film.quality().min_angle_deg > 15.0
    assert not film.self_intersects()


def test_gradient_method_reaches_the_newton_area():
    """The projected conjugate-gradient reference method and Newton reach the same area, to the
    1e-5 relative that their different remeshing histories allow at this coarse edge (0.16).  The
    gradient method starts from the equilibrium 0.1 higher with the object moved down to the pose
    (contact vertices carried with it: a film 1e-2 off in area), so it has a real descent to do."""
    cfg = sqfilm.Config(lam=2, edge=0.16)
    newton = sqfilm.equilibrium(cfg, centre=[0, 0, 4.5])
    film, _ = equilibria.build_film(cfg, equilibria.make_object(cfg, [0, 0, 4.6], np.eye(3)), attached=True)
    film.set_object_pose(np.array([0.0, 0.0, 4.5]), np.eye(3))
    start = film.area()
    report = equilibria.solve(cfg.replace(method="gradient", grad_tol=1e-5, max_solver_iterations=5000), film)
    print(f"gradient method: area {start:.6f} -> {report.area:.6f} in {report.iterations} iterations; "
          f"Newton {newton.area:.6f}")
    assert report.converged and abs(start - newton.area) > 1e-3
    assert report.area == pytest.approx(newton.area, rel=1e-5)


@pytest.mark.parametrize("limit", [1, 37, 120, None])
def test_gradient_method_stops_at_its_iteration_limit(limit):
    """A gradient solve takes no more iterations than max_solver_iterations allows, whatever the
    sweep it is in (a sweep of the flow may take up to 200 steps: the limit must cut it short),
    and within a sweep the film its last allowed step leaves is still tested: a limit of exactly
    the steps the flow needs converges, one fewer does not. The descent of
    test_gradient_method_reaches_the_newton_area takes 165 steps, all in one sweep and without
    upkeep, so 1, 37 and 120 are reached and the solve says so; None stands for that exact need,
    measured here without a limit."""
    cfg = sqfilm.Config(lam=2, edge=0.16)

    def solve(max_iterations):
        film, _ = equilibria.build_film(cfg, equilibria.make_object(cfg, [0, 0, 4.6], np.eye(3)), attached=True)
        film.set_object_pose(np.array([0.0, 0.0, 4.5]), np.eye(3))
        flow = cfg.replace(method="gradient", grad_tol=1e-5, max_solver_iterations=max_iterations)
        return equilibria.solve(flow, film)

    if limit is None:
        need = solve(5000)
        assert need.converged and need.iterations > 120 and need.sweeps == 1 and need.upkeeps == 0
        exact = solve(need.iterations)
        assert exact.converged and exact.iterations == need.iterations
        short = solve(need.iterations - 1)
        assert not short.converged and short.iterations == need.iterations - 1
        return
    report = solve(limit)
    assert not report.converged and report.status == native().SolveStatus.max_iterations
    assert report.iterations == limit


@pytest.mark.parametrize("centre, field", [([3.5, 0, 4.5], "wall"), ([0, 0, 0.5], "tube"),
                                           ([float("nan"), 0, 5], "centre")])
def test_pose_outside_the_tube_is_rejected(centre, field):
    """A pose outside the cylinder or NaN: ValueError naming what is wrong, before any work."""
    with pytest.raises(ValueError, match=field):
        sqfilm.equilibrium(sqfilm.Config(lam=2), centre=centre)


def test_the_object_of_a_pose_is_made_once_and_bad_poses_are_still_refused():
    """make_object keeps the last object it made (a fall step asks for it three times): the same
    pose and config give the same object (also as lists of the same numbers); another config or
    another pose give a new one, and a pose outside the tube, a NaN or a wrong shape after a good
    pose is refused naming what is wrong."""
    cfg = sqfilm.Config(lam=2)
    centre, R = np.array([0.0, 0.0, 4.5]), np.eye(3)
    obj = equilibria.make_object(cfg, centre, R)
    assert equilibria.make_object(cfg, centre.copy(), R.copy()) is obj
    assert equilibria.make_object(cfg, [0, 0, 4.5], R.tolist()) is obj
    other = equilibria.make_object(sqfilm.Config(lam=4), centre, R)
    assert other is not obj and other.lam == 4
    moved = equilibria.make_object(cfg, [0.0, 0.0, 4.6], R)
    assert moved.centre[2] == 4.6
    for bad, field in (([3.5, 0, 4.5], "wall"), ([float("nan"), 0, 4.5], "centre"), ([0, 0, 4.5, 0], "centre")):
        equilibria.make_object(cfg, centre, R)
        with pytest.raises(ValueError, match=field):
            equilibria.make_object(cfg, bad, R)
    with pytest.raises(ValueError, match="rotation"):
        equilibria.make_object(cfg, centre, 2 * R)


def test_free_film_through_the_object_is_rejected():
    with pytest.raises(ValueError, match="attached=False"):
        sqfilm.equilibrium(sqfilm.Config(lam=2), centre=[0, 0, 5.0], attached=False)
