"""The narrowest neck of a film around its contact loop (the shortest level curve of the edge
distance from the loop): the C++ kernel against its numpy twin on random and hand-made meshes,
against the closed form of a meshed surface of revolution, on converged films (where the film
widens away from the loop the neck is the loop; at an obtuse contact angle it lies above it), and
what it is for: a flat cube at an obtuse contact angle, whose film pinches off above its loop on
the top face, detaches past the fold instead of stalling the descent flow."""
import math

import numpy as np
import pytest

import sqfilm
from sqfilm import _core as C
from sqfilm.core import equilibria
from sqfilm.engine.probe import descent_poses
from sqfilm.engine.tracker import FilmTracker
from sqfilm.reference import neck as N
from sqfilm.reference.film import perturbed_disk_mesh


def revolution_mesh(radii, heights, n, twist=0.0):
    """Rings of n vertices at the given radii and heights around the z axis, joined band by band
    by two triangles per quad; ring k turned by k * twist (radians) about the axis."""
    X, F = [], []
    for k, (r, z) in enumerate(zip(radii, heights)):
        for i in range(n):
            a = 2 * math.pi * i / n + k * twist
            X.append([r * math.cos(a), r * math.sin(a), z])
    for k in range(len(radii) - 1):
        for i in range(n):
            j = (i + 1) % n
            a, b, c, d = k * n + i, (k + 1) * n + i, (k + 1) * n + j, k * n + j
            F += [[a, b, c], [a, c, d]]
    return np.array(X), np.array(F, dtype=np.int32)


def ring(k, n):
    return list(range(k * n, (k + 1) * n))


def polygon_length(P):
    """The length of the closed polygon through the points P (k, 3), in order."""
    return float(np.linalg.norm(np.roll(P, -1, 0) - P, axis=1).sum())


def kernel(X, F, loop, others):
    neck = C.narrowest_neck(np.asarray(X, float), np.asarray(F, np.int32), list(loop), list(others))
    return neck.length, neck.level


# ---------------------------------------------------------------- the kernel

@pytest.mark.parametrize("radii", [(1.0, 1.0, 1.0, 1.0), (1.0, 0.6, 0.3, 0.5, 1.2), (2.0, 1.5, 1.1, 0.8, 0.7)])
def test_a_surface_of_revolution_has_its_narrowest_ring_as_neck(radii):
    """Aligned rings (no twist) on a surface of revolution: every vertex of ring k lies at the same
    edge distance from ring 0 (the meridian edges are the shortest way up), so the level curves
    through the rings are the ring polygons and, the length being linear between rings, the neck
    is the shortest ring polygon, n 2 r sin(pi/n) for the smallest r of all the rings (the top
    ring, the other boundary, counts as the limit of the levels just below it), at that ring's
    distance along the meridian: to rounding (1e-12)."""
    n = 24
    heights = np.cumsum([0.0] + [0.3] * (len(radii) - 1))
    X, F = revolution_mesh(radii, heights, n)
    top = len(radii) - 1
    length, level = kernel(X, F, ring(0, n), ring(top, n))
    assert length == pytest.approx(n * 2 * min(radii) * math.sin(math.pi / n), rel=1e-12)
    meridian = np.cumsum([0.0] + [math.hypot(radii[i + 1] - radii[i], heights[i + 1] - heights[i])
                                  for i in range(top)])
    narrowest = meridian[np.isclose(radii, min(radii), rtol=0, atol=1e-14)]  # all rings of a cylinder
    assert np.min(np.abs(narrowest - level)) < 1e-12


@pytest.mark.parametrize("seed", range(6))
def test_kernel_matches_the_numpy_twin_on_random_meshes(seed):
    """Random meshes: perturbed disks (the distance from their second ring of vertices, whose
    level curves run both ways, around the centre and out towards the wall ring) and twisted
    surfaces of revolution with random ring radii (the edge distance then runs along diagonals
    too, and the level curves cut across faces): the C++ sweep and the twin's face-by-face
    marching give the same neck, length and level, to 1e-10 (rounding of different summation
    orders); each is a proper curve, longer than a tenth of the source ring."""
    rng = np.random.default_rng(seed)
    X, F, tags = perturbed_disk_mesh(4.0, seed, n_rings=5, dz=0.4)
    loop, others = list(range(7, 19)), list(np.flatnonzero(np.asarray(tags) == 1))  # ring 2: 12 vertices
    got = kernel(X, F, loop, others)
    assert got == pytest.approx(N.narrowest_neck(X, F, loop, others), rel=1e-10, abs=1e-12)
    assert got[0] > 0.1 * polygon_length(X[loop])
    n, m = 16, 7
    radii = rng.uniform(0.3, 1.5, m)
    heights = np.cumsum(rng.uniform(0.1, 0.5, m))
    X, F = revolution_mesh(radii, heights, n, twist=rng.uniform(0.1, 0.3))
    X += rng.normal(scale=0.02, size=X.shape)
    got = kernel(X, F, ring(0, n), ring(m - 1, n))
    assert got == pytest.approx(N.narrowest_neck(X, F, ring(0, n), ring(m - 1, n)), rel=1e-10, abs=1e-12)
    assert got[0] > 0.1 * n * 2 * radii.min() * math.sin(math.pi / n)


def test_a_level_curve_separates_the_loop_from_the_other_boundary():
    """Only the levels below the other boundary's nearest vertex separate the loop from it (and
    without another boundary every level up to the farthest vertex counts): on a hand-made
    hourglass the neck with the top ring as the other boundary is the waist, with none the waist
    too, and with the second ring as the other boundary (below the waist) that ring."""
    n = 20
    radii = (1.0, 0.5, 0.25, 0.5, 1.0)
    X, F = revolution_mesh(radii, np.linspace(0, 1.2, 5), n)
    waist = n * 2 * 0.25 * math.sin(math.pi / n)
    assert kernel(X, F, ring(0, n), ring(4, n))[0] == pytest.approx(waist, rel=1e-12)
    assert kernel(X, F, ring(0, n), [])[0] == pytest.approx(waist, rel=1e-12)
    # the other boundary below the waist: only the levels up to it count
    assert kernel(X, F, ring(0, n), ring(1, n))[0] == pytest.approx(n * 2 * 0.5 * math.sin(math.pi / n), rel=1e-12)


def test_bad_indices_are_refused():
    X, F = revolution_mesh((1.0, 1.0), (0.0, 1.0), 8)
    with pytest.raises(RuntimeError, match="narrowest_neck"):
        kernel(X, F, [99], [])
    with pytest.raises(RuntimeError, match="narrowest_neck"):
        kernel(X, F, [0], [-1])


# ---------------------------------------------------------------- on films

def test_a_right_angle_film_has_its_loop_as_neck():
    """The sphere at z0 = 4.5 on the axis: the film leaves the equator at a right angle and widens
    towards the wall, so the narrowest separating level curve is the contact loop itself (level
    0, the loop polygon's length to rounding); the twin agrees on the film's own mesh."""
    cfg = sqfilm.Config(lam=2, edge=0.16)
    film, rep = equilibria.build_film(cfg, equilibria.make_object(cfg, [0, 0, 4.5], np.eye(3)), attached=True)
    assert rep.converged
    neck = C.film_neck(film)
    X, loop = np.asarray(film.vertices), list(film.object_loop)
    assert neck.level == 0.0
    assert neck.length == pytest.approx(polygon_length(X[loop]), rel=1e-12)
    others = list(film.wall_loop)
    assert (neck.length, neck.level) == pytest.approx(N.narrowest_neck(X, film.faces, loop, others), rel=1e-10)


def test_an_obtuse_contact_angle_puts_the_neck_above_the_loop():
    """A flat lam = 10 cube at 135 degrees, low in the film (z0 = 2.7, the loop on its top face):
    the film leaves the face leaning in towards the axis, so it is narrowest above the loop: the
    neck lies more than an edge up the film and is shorter than the loop by more than 2 %
    (measured 6.26 against 6.50, 0.22 up the film)."""
    cfg = sqfilm.Config(lam=10, contact_angle="135deg")
    tr = FilmTracker(cfg)
    for c, R in descent_poses(cfg, 6.2, 2.7, 0.1):
        assert tr.step(c, R).converged
    film = tr.film
    neck = C.film_neck(film)
    X, loop = np.asarray(film.vertices), list(film.object_loop)
    loop_length = polygon_length(X[loop])
    print(f"neck {neck.length:.4f} at level {neck.level:.4f}, loop {loop_length:.4f}")
    assert neck.level > cfg.edge
    assert neck.length < 0.98 * loop_length


# ---------------------------------------------------------------- what it is for

@pytest.mark.parametrize("theta_deg, dz, z_fine", [(135, 0.002, 2.52), (120, 0.0025, 2.64)])
def test_an_obtuse_contact_angle_detaches_past_the_fold(theta_deg, dz, z_fine):
    """The flat cube at an obtuse contact angle, descending in small steps (those of a fall near
    its fold) to the first pose past the end of the attached state: the film narrows above the
    loop on the top face and pinches off there. Every pose converges, and the one past the fold
    detaches, leaving the flat free film, whose area is the tube's section pi r_c^2 (to the
    solver's tolerance, 1e-8). A descent flow that watched only the loop's length would stall in
    the pinching neck at these poses (measured: the iteration cap, after 5265 and 5273 iterations)."""
    cfg = sqfilm.Config(lam=10, contact_angle=f"{theta_deg}deg")
    tr = FilmTracker(cfg)
    poses = descent_poses(cfg, 6.2, z_fine, 0.05) + descent_poses(cfg, z_fine - dz, 2.3, dz)
    events = []
    for c, R in poses:
        r = tr.step(c, R)
        assert r.converged, f"z0 = {c[2]:.4f}: {r.reason}"
        events.append(r.event)
        if r.event == "detach":
            break
    assert events.count("attach") == 1 and events[-1] == "detach"
    assert tr.film.area() == pytest.approx(math.pi * cfg.r_c ** 2, rel=1e-8)
