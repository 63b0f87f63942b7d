"""Curvature-based sizing: where the film is strongly curved its edges are limited to
curvature_angle / kappa. The C++ kernel against its numpy twin on random and hand-made meshes, the
curvature of a cylinder, and what it does to a film."""

import math

import numpy as np
import pytest

import sqfilm
from sqfilm import reference as ref

C = pytest.importorskip("sqfilm._core")


def _i32(F):
    return np.ascontiguousarray(F, dtype=np.int32)


def _cylinder_strip(radius, n_around, n_along, length):
    """An open cylinder of the given radius (axis z), n_around x n_along quads split in two."""
    th = 2 * math.pi * np.arange(n_around) / n_around
    z = np.linspace(0.0, length, n_along + 1)
    X = np.array([[radius * math.cos(t), radius * math.sin(t), zz] for zz in z for t in th])
    F = []
    for j in range(n_along):
        for i in range(n_around):
            a, b = j * n_around + i, j * n_around + (i + 1) % n_around
            c, d = a + n_around, b + n_around
            F += [(a, b, d), (a, d, c)]
    return X, np.array(F)


@pytest.mark.parametrize("seed", range(6))
def test_kernel_matches_the_reference_on_random_films(seed):
    """Perturbed disks (random heights and in-plane jitter): the same sizes to 1e-12 relative."""
    X, F, _ = ref.perturbed_disk_mesh(4.0, seed, n_rings=5)
    got = np.array(C.curvature_sizes_of(X, _i32(F), 0.3, 0.01))
    want = ref.curvature_sizes(X, F, 0.3, 0.01)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    fin = np.isfinite(want)
    assert fin.sum() > 0.5 * len(X)
    assert np.abs(got[fin] - want[fin]).max() <= 1e-12 * want[fin].max()


def test_flat_film_is_not_refined():
    """A flat film has no curvature: every limit is +inf (the flat film stays exact)."""
    X, F = ref.disk_mesh(4.0, 4, z=5.0)[:2]
    assert np.all(np.isinf(C.curvature_sizes_of(X, _i32(F), 0.3, 0.01)))
    assert np.all(np.isinf(ref.curvature_sizes(X, F, 0.3, 0.01)))


def test_off_switch_and_floor():
    """angle = 0 switches the limit off; min_edge floors it."""
    X, F = _cylinder_strip(0.05, 32, 4, 0.1)
    assert np.all(np.isinf(C.curvature_sizes_of(X, _i32(F), 0.0, 0.01)))
    assert np.min(C.curvature_sizes_of(X, _i32(F), 0.3, 0.04)) == 0.04


@pytest.mark.parametrize("radius", [0.5, 1.0, 2.0])
def test_cylinder_curvature_is_one_over_its_radius(radius):
    """On a fine cylinder (128 around) the limit at an interior vertex is angle * radius to 1 %: the
    dihedral estimate of the normal curvature across the circumferential edges is 1/radius up to
    O((pi/n)^2)."""
    X, F = _cylinder_strip(radius, 128, 6, 0.5 * radius)
    size = np.array(C.curvature_sizes_of(X, _i32(F), 0.3, 1e-6))
    inner = (X[:, 2] > 0.01 * radius) & (X[:, 2] < 0.49 * radius)
    assert size[inner] == pytest.approx(0.3 * radius, rel=0.01)


def test_strongly_curved_film_gets_finer_edges():
    """The lam = 10 cube just above detachment (z0 = 3.1: a narrow, strongly curved neck of film)
    at the coarse edge 0.16: with curvature sizing (0.2 rad per edge) the film has more vertices
    (measured 780 against 577) and a lower area, nearer the fine-mesh minimum (measured: 0.0102
    lower, the area error against edge 0.03 falling from 2.9e-2 to 1.8e-2; the bound is half that
    gain). The flat film at z0 = 6.2 has no curvature and is meshed exactly as without it."""
    base = sqfilm.Config(lam=10, edge=0.16)
    films = {a: sqfilm.equilibrium(base.replace(curvature_angle=a), centre=[0, 0, 3.1], attached=True)
             for a in (0.0, 0.2)}
    assert films[0.2].converged and films[0.0].converged
    assert films[0.2].n_vertices > 1.2 * films[0.0].n_vertices
    assert films[0.2].area < films[0.0].area - 0.005
    flat = [sqfilm.equilibrium(base.replace(curvature_angle=a), centre=[0, 0, 6.2]) for a in (0.0, 0.3)]
    assert flat[0].n_vertices == flat[1].n_vertices and flat[0].area == flat[1].area
