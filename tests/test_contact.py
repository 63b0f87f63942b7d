"""The object against the tube: closest points, the frictionless unilateral step, and a fall that
slides along the wall and detaches.

The geometry is checked against facts independent of the step's algorithm: the core's own gap
functions (max radius, z_min), the Lagrange condition at a closest point (the object's normal is
the tube's there) and, for a sphere, closed forms.
"""

import math

import numpy as np
import pytest

import sqfilm
from sqfilm.core.native import native
from sqfilm.core.rotations import orthonormalize, rotation_step, rotation_zyx
from sqfilm.engine.contact import (Body, ContactOptions, base_contact, constrained_step, support_point, wall_contact,
                                   wall_contacts)
from sqfilm.engine.fall import simulate

EPS = 1.0 / (400 * 1.95)
D_C = 0.05


def _poses(n, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        lam = int(rng.choice([2, 4, 10, 20]))
        R = rotation_zyx(*rng.uniform(-math.pi, math.pi, 3))
        a = rng.uniform(0, 2 * math.pi)
        r = rng.uniform(1.5, 2.3)
        yield lam, np.array([r * math.cos(a), r * math.sin(a), rng.uniform(1.6, 3.0)]), R


def test_support_point_is_on_the_surface_and_gives_the_cores_support():
    """h(v) = max v.(x - c) equals the core's support function to 1e-13 and is reached at a point
    of the surface (level 0 to 1e-12) whose normal is v (the supporting plane)."""
    C = native()
    rng = np.random.default_rng(0)
    for lam, c, R in _poses(20):
        obj = C.SuperQuadric(lam, 1.0, c, R)
        v = rng.normal(size=3)
        v /= np.linalg.norm(v)
        h, p = support_point(Body.paper(lam, 1.0), R, v)
        assert h == pytest.approx(obj.support(v), abs=1e-13)
        x = (c + p)[None]
        assert abs(obj.level(x)[0]) < 1e-12
        assert np.allclose(obj.normal(x)[0], v, atol=1e-6)


#: Super-ellipsoids beyond the paper's family: a prolate spheroid, an oblate one, a rod with
#: rounded ends, a plate with non-integer exponents and unequal axes.
BODIES = [Body((0.7, 0.7, 1.4), 2.0, 2.0), Body((1.2, 1.2, 0.6), 2.0, 2.0), Body((0.5, 0.5, 1.5), 2.0, 12.0),
          Body((1.1, 0.8, 0.4), 7.3, 3.5)]


@pytest.mark.parametrize("body", BODIES, ids=["prolate", "oblate", "rod", "plate"])
def test_support_point_of_a_super_ellipsoid_is_the_cores(body):
    """For super-ellipsoids the nested dual norm h(v) equals the core's support function to 1e-12,
    and its gradient is a point of the surface (level 0 to 1e-10; the powers of a plate's non-integer
    exponents cost digits) whose normal is v; the contact's core object has the true shape (its
    volume is the closed form's)."""
    C = native()
    rng = np.random.default_rng(1)
    assert body.core(np.zeros(3), np.eye(3)).volume() == pytest.approx(
        C.superellipsoid_volume(np.asarray(body.axes), body.lam_h, body.lam_v), rel=1e-14)
    for _ in range(20):
        R = rotation_zyx(*rng.uniform(-math.pi, math.pi, 3))
        c = rng.normal(size=3)
        obj = body.core(c, R)
        v = rng.normal(size=3)
        v /= np.linalg.norm(v)
        h, p = support_point(body, R, v)
        assert h == pytest.approx(obj.support(v), rel=1e-12, abs=1e-12)
        x = (c + p)[None]
        assert abs(obj.level(x)[0]) < 1e-10
        assert np.allclose(obj.normal(x)[0], v, atol=1e-6)


def test_closest_points_to_the_wall_and_the_base():
    """The wall gap is r_c minus the core's max radius and the base gap its z_min; the closest point
    lies on the object with its normal along the tube's (radial at the wall, -e_z at the base): the
    Lagrange condition of the closest point, to 1e-6. A sphere's point is its centre plus r_s along
    the radial direction of its centre."""
    C = native()
    for lam, c, R in _poses(20):
        obj = C.SuperQuadric(lam, 1.0, c, R)
        w, b = wall_contact(Body.paper(lam, 1.0), 4.0, c, R), base_contact(Body.paper(lam, 1.0), c, R)
        assert w.gap == pytest.approx(4.0 - obj.max_radius(), abs=1e-12) and b.gap == obj.z_min()
        for ct in (w, b):
            x = ct.point[None]
            assert abs(obj.level(x)[0]) < 1e-12
            assert np.allclose(obj.normal(x)[0], ct.normal, atol=1e-6)
        assert np.hypot(*w.point[:2]) == pytest.approx(obj.max_radius(), abs=1e-12)
        assert b.point[2] == pytest.approx(obj.z_min(), abs=1e-12)
    c = np.array([1.2, -2.1, 3.0])
    w = wall_contact(Body.paper(2, 1.0), 4.0, c, np.eye(3))
    radial = np.array([c[0], c[1], 0.0]) / np.hypot(c[0], c[1])
    assert np.allclose(w.point, c + radial, atol=1e-7) and w.gap == pytest.approx(3.0 - np.hypot(c[0], c[1]))


def test_a_flat_cube_leans_on_the_round_wall_with_two_corners():
    """A flat lam = 10 cube tilted about y with its centre on the x axis touches the round wall at
    two corners, mirror images in y (y -> -y), at the same gap to 1e-12; a sphere at one point."""
    R = rotation_zyx(0.0, 0.45, 0.0)
    points = wall_contacts(Body.paper(10, 1.0), 4.0, np.array([2.6, 0.0, 1.7]), R, within=1e-9)
    assert len(points) == 2
    assert points[0].gap == pytest.approx(points[1].gap, abs=1e-12)
    assert points[0].point[1] == pytest.approx(-points[1].point[1], abs=1e-7)
    assert len(wall_contacts(Body.paper(2, 1.0), 4.0, np.array([2.6, 0.0, 1.7]), np.eye(3), within=0.01)) == 1


def _pose_after(c, R, eps=EPS):
    return lambda F, T: (c + eps * F, orthonormalize(rotation_step(T, eps) @ R))


def test_a_free_step_gets_no_reaction():
    """A step that keeps both gaps >= d_c is left exactly as it is (reaction 0.0, not small)."""
    c, R = np.array([1.0, 0.0, 4.0]), np.eye(3)
    st = constrained_step(Body.paper(10, 1.0), 4.0, c, R, np.array([0.5, 0.2, -7.0]), np.array([0.1, 0.0, 0.3]), EPS,
                          _pose_after(c, R), ContactOptions(D_C))
    assert st.wall == 0.0 and st.base == 0.0 and not np.any(st.force) and not np.any(st.torque)


@pytest.mark.parametrize("lam, c, R", list(_poses(12, seed=11)))
def test_a_step_into_the_tube_slides_along_it(lam, c, R):
    """Forces and torques that would push the object into the wall and the base (from gaps of 0.06,
    a step of 0.03 outwards and down, and a twist of 0.004 rad, the size of a fall's steps at the
    wall): after the step with the reaction, both gaps are >= d_c and those of the pushing contacts
    within 2e-12 above it; each reaction is >= 0 (the twist may turn the object off one of them) and
    the reaction points into the tube."""
    C = native()
    radial = np.array([c[0], c[1], 0.0]) / np.hypot(c[0], c[1])
    obj = C.SuperQuadric(lam, 1.0, c, R)
    c = c + (4.0 - obj.max_radius() - 0.06) * radial  # both gaps 0.06
    c[2] += 0.06 - obj.z_min()
    F = (0.03 / EPS) * (radial - np.array([0.0, 0.0, 1.0]))
    T = np.array([1.0, -2.0, 0.5]) * (0.004 / (EPS * math.sqrt(5.25)))
    st = constrained_step(Body.paper(lam, 1.0), 4.0, c, R, F, T, EPS, _pose_after(c, R), ContactOptions(D_C))
    c1, R1 = _pose_after(c, R)(F + st.force, T + st.torque)
    obj1 = C.SuperQuadric(lam, 1.0, c1, R1)
    assert st.wall >= 0 and st.base >= 0 and st.wall + st.base > 0
    for reaction, gap in ((st.wall, 4.0 - obj1.max_radius()), (st.base, obj1.z_min())):
        assert gap >= D_C
        if reaction > 0:
            assert gap <= D_C + 2e-12
    assert st.force[2] >= 0 and st.force @ radial <= 0  # up from the base, in from the wall


def test_a_sphere_pressed_on_the_wall_keeps_its_fall():
    """A sphere pressed radially onto the wall: its centre's normal push goes through the centre,
    so the reaction is radial, no torque; the vertical and tangential moves are those of the free
    step exactly, and the gap after it is d_c."""
    c, R = np.array([2.9, 0.0, 5.0]), np.eye(3)
    F = np.array([80.0, 3.0, -4.0])
    st = constrained_step(Body.paper(2, 1.0), 4.0, c, R, F, np.zeros(3), EPS, _pose_after(c, R), ContactOptions(D_C))
    c1, _ = _pose_after(c, R)(F + st.force, st.torque)
    assert np.linalg.norm(st.torque) < 1e-6 * st.wall
    assert st.force[2] == 0.0
    assert c1[2] == pytest.approx(c[2] + EPS * F[2], abs=1e-15)
    assert 4.0 - 1.0 - np.hypot(c1[0], c1[1]) == pytest.approx(D_C, abs=2e-12)


@pytest.fixture(scope="module")
def wall_fall():
    """The flat lam = 10 cube from x0 = 1 (r_xy/r_c = 0.25): without the contact its fall ended at
    the wall (status 'failed: the object reached the tube wall', gap 0.047 at z0 = 1.71, edge 0.2).
    Edge 0.2 and twice the paper's step factor, to keep it short."""
    cfg = sqfilm.Config(lam=10, x0=1.0, edge=0.2, epsilon=2 * EPS)
    return cfg, simulate(cfg, progress=False)


def test_an_off_centre_cube_slides_down_the_wall_and_detaches(wall_fall):
    """The cube meets the wall, slides down it, and the film detaches: status detached, a
    wall_contact event before the detach; the wall's reaction >= 0 on every step and > 0 while in
    contact; the object never closer than d_c to the wall or the base (the core's gaps); the wall's
    force horizontal and pointing in (the base not reached)."""
    cfg, traj = wall_fall
    C = native()
    assert traj.status.text == "detached", traj.status.text
    kinds = [k for k, _ in traj.events]
    assert "wall_contact" in kinds and kinds.index("wall_contact") < kinds.index("detach")
    reaction = np.array([r["wall_reaction"] for r in traj.rows])
    assert reaction.min() >= 0.0 and (reaction > 0).sum() >= 3
    for r in traj.rows:
        obj = C.SuperQuadric(cfg.lam, cfg.r_s, r["centre"], r["R"])
        assert cfg.r_c - obj.max_radius() >= cfg.d_c and obj.z_min() >= cfg.d_c
        if r["wall_reaction"] > 0:
            assert r["Fc"][2] == 0.0 and r["Fc"][:2] @ r["centre"][:2] < 0
    i = int(np.argmax(reaction > 0))
    row = traj.rows[i]
    print(f"wall contact at step {row['step']} (z0 = {row['centre'][2]:.3f}, r_xy = "
          f"{np.hypot(*row['centre'][:2]):.3f}), {int((reaction > 0).sum())} steps at the wall, largest "
          f"reaction {reaction.max():.3f}; detached at z0 = {traj.rows[-1]['centre'][2]:.3f}")


def _in_the_corner(rng):
    """A nearly flat lam = 10 cube 0.05-0.0501 from both the wall and the base (a face on each),
    with a step of 0.008 out and 0.013 down and a twist of about 0.004 rad: the size of a fall's
    step at the bottom of a short foam."""
    C = native()
    R = rotation_zyx(*(rng.normal(size=3) * 0.01))
    a = rng.uniform(0, 2 * math.pi)
    u = np.array([math.cos(a), math.sin(a), 0.0])
    c = 2.7 * u + np.array([0.0, 0.0, 2.0])
    c = c + (4.0 - C.SuperQuadric(10, 1.0, c, R).max_radius() - D_C - 1e-4 * rng.uniform()) * u
    c[2] += D_C + 1e-4 * rng.uniform() - C.SuperQuadric(10, 1.0, c, R).z_min()
    F = 3.0 * u + np.array([0.0, 0.0, -5.0]) + rng.normal(size=3)
    T = rng.normal(size=3)
    return c, R, F, T, u


def test_a_cube_pressed_into_the_wall_and_the_base_at_once_is_held_off_both():
    """Forty such steps, faces pressed on the round wall and the flat base at once (where a contact
    point that jumps across a face as it tilts made the reactions fail to converge): each step is
    held at gaps >= d_c from both, the one that pushes within 1e-9 of d_c (the target is d_c +
    1e-12, raised by at most round-off where a face bulges between the points); the reactions are
    >= 0 and their total force points up and in."""
    eps = 2 * EPS
    C = native()
    rng = np.random.default_rng(2)
    for _ in range(40):
        c, R, F, T, u = _in_the_corner(rng)
        st = constrained_step(Body.paper(10, 1.0), 4.0, c, R, F, T, eps, _pose_after(c, R, eps), ContactOptions(D_C))
        c1, R1 = _pose_after(c, R, eps)(F + st.force, T + st.torque)
        obj = C.SuperQuadric(10, 1.0, c1, R1)
        gaps = {"wall": 4.0 - obj.max_radius(), "base": obj.z_min()}
        assert st.wall >= 0 and st.base >= 0 and st.wall + st.base > 0
        for kind, gap in gaps.items():
            assert gap >= D_C
            if st.reactions[kind] > 0:
                assert gap <= D_C + 1e-9, (kind, gap)
        assert st.force[2] >= 0 and st.force @ u <= 0


def _pinches(film):
    """Edges inside the film joining a vertex of the object's loop to one of the wall's (tags 2
    and 1): the film cut through between them."""
    tags = np.asarray(film.tags)
    F = np.asarray(film.faces)
    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    unique, count = np.unique(edges, axis=0, return_counts=True)
    inner = unique[count == 2]  # an edge of two faces is inside the film
    t = np.sort(tags[inner], axis=1)
    return int(np.sum((t[:, 0] == 1) & (t[:, 1] == 2)))


@pytest.mark.parametrize("lam, tilt, azimuth", [(10, 0.2, 0.0), (10, 0.7, 0.0), (10, 0.2, 45.0), (10, 0.0, 0.0),
                                                (10, 0.0, 31.0), (10, 0.0, 45.0), (2, 0.0, 0.0), (2, 0.0, 31.0),
                                                (2, 0.0, 45.0)])
def test_an_object_against_the_wall_attaches_from_scratch(lam, tilt, azimuth):
    """The flat lam = 10 cube tilted by `tilt` about y (as it leaves a film it slid down the wall
    with), the flat cube itself and the sphere, held d_c from the wall in the direction `azimuth`
    (degrees from x), the lowest point d_c/2 above the flat film: where it meets the next film of a
    foam. The attached state there exists (it is reached from the centred one) and the film runs
    between the object and the wall all along, closer than an edge: turning the object at the
    wall swept its corners through that film, remeshing it pinched the film to an edge, and the
    plane's cut of the unturned object there (the flat cube and the sphere at 31 and 45 degrees)
    was no film the mesher could build (two contact loops on the object). From scratch at the
    default edge: converged at the pose itself, a valid mesh, no edge across the gap."""
    from sqfilm.core import equilibria

    cfg = sqfilm.Config(lam=lam)
    R = rotation_zyx(0.0, tilt, 0.0)
    C = native()
    u = np.array([math.cos(math.radians(azimuth)), math.sin(math.radians(azimuth)), 0.0])

    def gap(s):  # the object's gap to the wall at s u + (0, 0, 6)
        return cfg.r_c - C.SuperQuadric(lam, 1.0, s * u + np.array([0.0, 0.0, 6.0]), R).max_radius()

    lo, hi = 0.0, 3.0
    for _ in range(60):  # the distance from the axis at which the gap is d_c
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) > cfg.d_c else (lo, mid)
    z = 6.0 - (C.SuperQuadric(lam, 1.0, lo * u + np.array([0.0, 0.0, 6.0]), R).z_min() - 0.5 * cfg.h) + 0.5 * cfg.d_c
    obj = equilibria.make_object(cfg, lo * u + np.array([0.0, 0.0, z]), R)
    film, report = equilibria.build_film(cfg, obj, attached=True)
    assert report.status == C.SolveStatus.converged, report.reason
    assert np.array_equal(np.asarray(film.object.centre), obj.centre) and np.array_equal(np.asarray(film.object.R), R)
    film.validate()
    assert _pinches(film) == 0
    assert cfg.r_c - film.object.max_radius() == pytest.approx(cfg.d_c, abs=1e-9)


@pytest.mark.parametrize("x0", [2.9, 2.94])
def test_the_gap_a_film_passes_next_to_the_wall_is_measured(x0):
    """A sphere from scratch at (x0, 0, 4.5), its equator a gap g = r_c - x0 - r_s from the wall
    (0.1 and 0.06, under the default edge 0.08 for the second): squeezed_gap finds the film's
    vertices within an edge of both and measures g from above (a point's distances to the wall
    and to the object add up to at least g) to within 5 % (the nearest vertex lies off the
    radius); the centred sphere's film passes no such gap."""
    from sqfilm.core import equilibria
    from sqfilm.engine.tracker import squeezed_gap
    cfg = sqfilm.Config(lam=2)
    film, rep = equilibria.build_film(cfg, equilibria.make_object(cfg, [x0, 0, 4.5], np.eye(3)), attached=True)
    assert rep.converged
    g = cfg.r_c - x0 - cfg.r_s
    assert g * (1 - 1e-9) <= squeezed_gap(film, cfg.r_c) <= 1.05 * g
    centred, _ = equilibria.build_film(cfg, equilibria.make_object(cfg, [0, 0, 4.5], np.eye(3)), attached=True)
    assert squeezed_gap(centred, cfg.r_c) is None


@pytest.mark.parametrize("x0, squeezed", [(2.94, True), (0.0, False)])
def test_a_failed_step_says_when_the_film_is_squeezed_against_the_wall(x0, squeezed):
    """A step that fails (here made to: one Newton iteration and no fallback) with the film through
    a gap under one edge between the object and the wall says so in its reason, which a failed
    run prints and stores; away from the wall the reason is the solver's alone."""
    from sqfilm.engine.probe import descent_poses
    from sqfilm.engine.tracker import FilmTracker
    cfg = sqfilm.Config(lam=2, x0=x0)
    tr = FilmTracker(cfg)
    for c, R in descent_poses(cfg, 6.2, 4.6, 0.1):
        assert tr.step(c, R).converged
    plain = tr.solver_options

    def starved(warm=False):
        o = plain(warm)
        o.max_iterations = 1
        fb = o.fallback
        fb.substeps = fb.fixed_mesh = fb.descent_flow = False
        o.fallback = fb
        return o

    tr.solver_options = starved
    r = tr.step(np.array([x0, 0.0, 4.3]), np.eye(3))
    assert not r.converged
    assert ("squeezed between the object and the tube wall" in r.reason) == squeezed, r.reason
