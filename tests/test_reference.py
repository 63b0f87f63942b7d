"""Self-tests of the pure-numpy reference twin ``sqfilm.reference``.

Every test states the fact it checks and why its tolerance is what it is.  Facet-sum tolerances
are measured discretisation errors of the cube-sphere triangulation (inscribed polyhedron, error
O(h^2) in the facet size h) with a margin of about 2.
"""
import math

import numpy as np
import pytest

from sqfilm import reference as ref

R_C = 4.0


def _perturbed_disk(seed, **kw):
    return ref.perturbed_disk_mesh(R_C, seed, **kw)


def _fd_gradient(f, X, h=1e-6):
    G = np.zeros_like(X)
    for i in range(X.shape[0]):
        for k in range(3):
            Xp = X.copy()
            Xm = X.copy()
            Xp[i, k] += h
            Xm[i, k] -= h
            G[i, k] = (f(Xp) - f(Xm)) / (2 * h)
    return G


def _rel_err(G, Gfd):
    return np.abs(G - Gfd).max() / np.abs(Gfd).max()


def _wavy_loop(lam, c, R, m, tilt=(0.3, -0.2, 0.1), amp=0.15, z=-0.2, k=3):
    """A non-planar, non-convex loop of m points on the object (directions from c)."""
    phi = 2 * np.pi * (np.arange(m) + 0.37) / m
    U = np.stack([np.cos(phi), np.sin(phi), z + amp * np.sin(k * phi)], axis=1)
    U = U @ ref.rotation_zyx(*tilt).T
    return ref.radial_point(lam, 1.0, c, R, U)


def _full_surface_sums(lam, c, R, n):
    X, F = ref.triangulate_superquadric(lam, 1.0, c, R, n)
    x1, x2, x3 = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    Av = 0.5 * np.cross(x2 - x1, x3 - x1)
    xb = (x1 + x2 + x3) / 3.0
    return np.concatenate([[np.einsum("ij,ij", xb - c, Av) / 3.0], Av.sum(0),
                           np.cross(xb - c, Av).sum(0), [(xb[:, 2] * Av[:, 2]).sum()],
                           [np.linalg.norm(Av, axis=1).sum()]])


def _as_vec(d):
    return np.concatenate([[d["cone_volume_lower"]], d["vector_area_lower"], d["moment_lower"],
                           [d["z_content_lower"], d["area_lower"]]])


# --------------------------------------------------------------------- super-quadric
@pytest.mark.parametrize("lam", list(range(2, 22, 2)))
def test_superquadric_volume_closed_form_vs_quadrature(lam):
    """The closed-form volume 8 G(1+1/l)^3/G(1+3/l) r^3 equals the cube-map Gauss-Legendre
    integral of the cone volume element.  The integrand is analytic on [0,1]^2, 8x8 panels of
    24 nodes converge to rounding (~1e-15), so 1e-10 relative is a strict bound."""
    for r_s in (1.0, 0.7):
        v = ref.superquadric_volume(lam, r_s)
        vn = ref.superquadric_volume_numeric(lam, r_s)
        assert abs(v - vn) <= 1e-10 * v
    if lam == 2:
        assert abs(ref.superquadric_volume(2, 1.0) - 4.0 / 3.0 * math.pi) < 1e-14


def test_superquadric_volume_rejects_odd_lam():
    """lam must be an even integer >= 2 (odd lam is not a closed convex body in this model)."""
    for bad in (1, 3, 2.5, 0):
        with pytest.raises(ValueError):
            ref.superquadric_volume(bad)


def test_rotation_zyx_convention():
    """rotation_zyx(phi, theta, psi) = Rz(psi) Ry(theta) Rx(phi), a proper rotation; the x
    rotation by pi/2 maps e_y to e_z (right-hand rule).  Exact up to rounding (1e-15)."""
    Rm = ref.rotation_zyx(0.3, -0.7, 1.1)
    assert np.allclose(Rm @ Rm.T, np.eye(3), atol=1e-15)
    assert abs(np.linalg.det(Rm) - 1.0) < 1e-14
    assert np.abs(Rm - ref.rotation_z(1.1) @ ref.rotation_y(-0.7) @ ref.rotation_x(0.3)).max() < 1e-15
    assert np.allclose(ref.rotation_x(math.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    assert np.allclose(ref.rotation_y(math.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    assert np.allclose(ref.rotation_z(math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_axis_rotations_are_scipys():
    """The rotations about the world axes, written out with cos and sin, equal scipy's rotation by
    the rotation vector angle * e_axis (an implementation of their own), over angles of several
    turns: 1e-15 (rounding; measured 3.3e-16). A non-integer or out-of-range axis is refused."""
    from scipy.spatial.transform import Rotation

    from sqfilm.core.rotations import axis_rotation
    for axis in range(3):
        for angle in np.linspace(-7.0, 7.0, 57):
            rotvec = np.zeros(3)
            rotvec[axis] = angle
            assert np.abs(axis_rotation(axis, angle) - Rotation.from_rotvec(rotvec).as_matrix()).max() < 1e-15
    for bad in (1.0, True, 3, -1):
        with pytest.raises(ValueError, match="axis must be 0, 1 or 2"):
            axis_rotation(bad, 0.1)


def test_orthonormalize_is_the_nearest_rotation():
    """orthonormalize(M) is the polar factor U V^T of M's SVD, the rotation nearest M in the
    Frobenius norm: for M off a rotation by round-off (a fall's product of steps: no Newton-Schulz
    step or one), by 1e-9 to 0.05 per entry (a few steps) and by 0.3 per entry or with a singular
    value of 0.01-0.5 (the SVD), to 1e-14: the iteration and the reference SVD each round to a
    few ulps times the polar factor's conditioning, 2 / (s_2 + s_3) <= 2 for these matrices
    (measured up to 5e-15); a step short of convergence is off by 1e-9 or more. The result is
    orthonormal with det +1 to 2e-15. A
    product of two rotations changes only by rounding (1e-15). det <= 0 is a ValueError: no
    rotation is nearest."""
    from sqfilm.core.rotations import orthonormalize, rotation_zyx

    rng = np.random.default_rng(3)
    cases = []
    for scale in (1e-16, 1e-9, 1e-3, 0.05, 0.3):
        for _ in range(50):
            R = rotation_zyx(*rng.uniform(-math.pi, math.pi, 3))
            cases.append(R + scale * rng.normal(size=(3, 3)))
    # A small singular value along (1, 1, 1)/sqrt(3) keeps every entry of R^T R - I below 1/3
    # (the iteration's range) while the iteration itself would crawl.
    diagonal, _ = np.linalg.qr(np.column_stack([np.ones(3), rng.normal(size=(3, 2))]))
    diagonal *= np.sign(np.linalg.det(diagonal))
    for sigma in (0.01, 0.1, 0.5):
        for V in (rotation_zyx(*rng.uniform(-math.pi, math.pi, 3)), diagonal):
            cases.append(rotation_zyx(*rng.uniform(-math.pi, math.pi, 3)) @ np.diag([sigma, 1.0, 1.0]) @ V.T)
    checked = 0
    for M in cases:
        u, sv, vt = np.linalg.svd(M)
        if np.linalg.det(M) <= 0 or sv[1] < 0.5:  # keep the conditioning bounded (see above)
            continue
        Q = orthonormalize(M)
        assert np.abs(Q - u @ vt).max() < 1e-14
        assert np.abs(Q.T @ Q - np.eye(3)).max() < 2e-15 and abs(np.linalg.det(Q) - 1) < 2e-15
        checked += 1
    assert checked >= 200
    A, B = rotation_zyx(0.3, -0.7, 1.1), rotation_zyx(-2.0, 0.4, 2.9)
    assert np.abs(orthonormalize(A @ B) - A @ B).max() < 1e-15
    for bad in (-np.eye(3), np.diag([1.0, 1.0, 0.0])):
        with pytest.raises(ValueError, match="det"):
            orthonormalize(bad)


@pytest.mark.parametrize("lam", [2, 10])
def test_triangulation_closed_outward_on_surface(lam):
    """The cube-sphere triangulation is a closed 2-manifold (every edge in exactly 2 faces), its
    vertices lie on the surface (|phi| < 1e-13, rounding), it is outward (divergence volume
    positive) and its volume converges to V_obj at second order in the facet size (error ratio
    between n = 16 and n = 32 within [3.5, 4.5])."""
    c = np.array([0.2, -0.1, 5.0])
    Rm = ref.rotation_zyx(0.4, 0.7, -0.3)
    errs = []
    for n in (16, 32):
        X, F = ref.triangulate_superquadric(lam, 1.0, c, Rm, n)
        assert len(F) == 12 * n * n
        e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
        _, cnt = np.unique(e, axis=0, return_counts=True)
        assert np.all(cnt == 2)
        assert np.abs(ref.level(X, lam, 1.0, c, Rm)).max() < 1e-13
        errs.append(_full_surface_sums(lam, c, Rm, n)[0] - ref.superquadric_volume(lam))
    assert errs[0] < 0 and errs[1] < 0   # inscribed polyhedron of a convex body
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_level_gradient_and_normal():
    """grad phi equals the central FD of phi (step 1e-6, error ~1e-9 relative), and for the sphere
    the unit normal is (x - c)/|x - c| to rounding."""
    rng = np.random.default_rng(3)
    c = np.array([0.1, 0.2, 5.0])
    Rm = ref.rotation_zyx(0.5, -0.4, 0.9)
    x = c + 0.8 * rng.standard_normal((5, 3))
    for lam in (2, 6, 10):
        g = ref.level_gradient(x, lam, 1.0, c, Rm)
        gfd = np.zeros_like(x)
        for k in range(3):
            d = np.zeros(3)
            d[k] = 1e-6
            gfd[:, k] = (ref.level(x + d, lam, 1.0, c, Rm) - ref.level(x - d, lam, 1.0, c, Rm)) / 2e-6
        assert np.abs(g - gfd).max() < 1e-7 * np.abs(gfd).max()
    n2 = ref.outward_normal(x, 2, 1.0, c, Rm)
    assert np.allclose(n2, (x - c) / np.linalg.norm(x - c, axis=1)[:, None], atol=1e-15)


# ------------------------------------------------------------------ film gradients
@pytest.mark.parametrize("seed", [0, 1])
def test_film_gradients_vs_fd(seed):
    """Analytic area and column-volume gradients equal central FD (step 1e-6) on a randomly
    perturbed disk.  FD truncation ~h^2 f''' ~ 1e-12 and rounding ~1e-16 |f|/h ~ 1e-9 relative,
    so 1e-6 relative (to the largest component) is a safe bound."""
    X, F, _ = _perturbed_disk(seed)
    G = ref.film_area_gradient(X, F)
    assert _rel_err(G, _fd_gradient(lambda Y: ref.film_area(Y, F), X)) < 1e-6
    G = ref.film_column_volume_gradient(X, F)
    assert _rel_err(G, _fd_gradient(lambda Y: ref.film_column_volume(Y, F), X)) < 1e-6


@pytest.mark.parametrize("on_circle", [True, False])
def test_wall_gap_gradients_vs_fd(on_circle):
    """Analytic wall-gap area and volume gradients equal central FD (step 1e-6, 1e-6 relative as
    above), with the wall vertices at different heights (dz != 0 exercises the slope factor), on
    the circle and off it (the formula's dtheta depends on the xy directions only)."""
    X, F, tags = _perturbed_disk(2, wall_on_circle=on_circle)
    E = ref.boundary_edges(F)
    _, _, ga, gv = ref.wall_gap(X, E, R_C)
    assert _rel_err(ga, _fd_gradient(lambda Y: ref.wall_gap(Y, E, R_C)[0], X)) < 1e-6
    assert _rel_err(gv, _fd_gradient(lambda Y: ref.wall_gap(Y, E, R_C)[1], X)) < 1e-6


def test_wall_gap_exact_flat_polygon():
    """For a flat polygon inscribed in the circle, film area + gap area = pi r^2 and column volume
    + gap volume = pi r^2 z exactly (the segments fill the disk), 1e-12 relative (rounding)."""
    for n_rings in (1, 3, 7):
        for z in (0.0, 2.5, 5.0):
            X, F, tags = ref.disk_mesh(R_C, n_rings, z)
            E = ref.boundary_edges(F)
            assert len(E) == 6 * n_rings and np.all(tags[E] == 1)
            ga, gv, _, _ = ref.wall_gap(X, E, R_C)
            disk = math.pi * R_C ** 2
            assert abs(ref.film_area(X, F) + ga - disk) <= 1e-12 * disk
            assert abs(ref.film_column_volume(X, F) + gv - disk * z) <= 1e-12 * disk * max(z, 1)


# ------------------------------------------------------------------------- Hessians
def test_triangle_hessians_symmetric_and_consistent():
    """The FD Hessians (step 1e-6) of the triangle area and column volume are symmetric (FD
    rounding ~1e-16/1e-6 = 1e-10, bound 1e-8), annihilate the exact zero modes (translations
    for the area; x and y translations for the column volume; 1e-8), and predict the gradient
    change along a random direction (central difference at 1e-4 along |d| ~ 3: truncation
    ~(1e-4 |d|)^2 ~ 1e-7, bound 1e-6)."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        x1, x2, x3 = rng.standard_normal((3, 3))
        for H, grad in ((ref.triangle_area_hessian(x1, x2, x3), ref.triangle_area_gradient),
                        (ref.triangle_column_volume_hessian(x1, x2, x3),
                         ref.triangle_column_volume_gradient)):
            assert H.shape == (9, 9)
            assert np.abs(H - H.T).max() < 1e-8
            for k in (0, 1):
                t = np.zeros(9)
                t[k::3] = 1.0
                assert np.abs(H @ t).max() < 1e-8
            d = rng.standard_normal(9)
            x0 = np.concatenate([x1, x2, x3])
            eps = 1e-4
            xp, xm = x0 + eps * d, x0 - eps * d
            dg = (grad(xp[:3], xp[3:6], xp[6:]).ravel() - grad(xm[:3], xm[3:6], xm[6:]).ravel()) / (2 * eps)
            assert np.abs(dg - H @ d).max() < 1e-6 * max(1.0, np.abs(H @ d).max())
        Ha = ref.triangle_area_hessian(x1, x2, x3)
        t = np.zeros(9)
        t[2::3] = 1.0
        assert np.abs(Ha @ t).max() < 1e-8


# ------------------------------------------------------------------- loop integrals
C0 = np.array([0.1, -0.2, 5.0])


def test_sphere_equator_loop():
    """Sphere, loop on the equator z = c_z: S_lower is the lower hemisphere, so the cone volume is
    V_obj/2, the vector area (0, 0, -pi r^2) and the moment 0.  The facet sums carry the
    inscribed-polyhedron error, measured at n = 64: cone volume -6.2e-4, vector area z +3.5e-4
    (relative 3e-4 and 1.1e-4), moment 3e-17 (symmetry); tolerances 1.5e-3, 1e-3, 1e-12.  The
    error is second order: n = 32 -> 64 divides it by 4 (ratio within [3.5, 4.5])."""
    R = np.eye(3)
    loop = ref.horizontal_loop(2, 1.0, C0, R, C0[2], 64, phase=0.37)
    res = {n: ref.loop_integrals_facets(2, 1.0, C0, R, loop, n, return_info=True) for n in (32, 64)}
    r = res[64]
    assert r["n_fallback"] == 0
    assert np.allclose(r["n_up"], [0, 0, 1], atol=1e-14)
    v_half = 0.5 * ref.superquadric_volume(2, 1.0)
    assert abs(r["cone_volume_lower"] - v_half) < 1.5e-3
    assert np.abs(r["vector_area_lower"] - [0, 0, -math.pi]).max() < 1e-3
    assert np.abs(r["moment_lower"]).max() < 1e-12
    e32 = res[32]["cone_volume_lower"] - v_half
    e64 = r["cone_volume_lower"] - v_half
    assert 3.5 < e32 / e64 < 4.5
    # exact geodesic-polygon values (here the boundary planes are all z = c_z)
    ex = ref.sphere_loop_integrals_exact(1.0, C0, loop)
    assert abs(ex["cone_volume_lower"] - v_half) < 1e-12
    assert np.abs(ex["vector_area_lower"] - [0, 0, -math.pi]).max() < 1e-12
    zc = 2 * math.pi / 3 - math.pi * C0[2]   # int z n_z over the lower hemisphere
    assert abs(ex["z_content_lower"] - zc) < 1e-12
    assert abs(r["z_content_lower"] - zc) < 3e-3   # measured 1.15e-3 at n = 64
    assert abs(r["area_lower"] - 2 * math.pi) < 2e-3   # measured 9.1e-4 at n = 64


@pytest.mark.parametrize("lam", [4, 10, 20])
def test_flat_superquadric_equator_loop(lam):
    """Flat super-quadric (R = I), loop at z = c_z (m = 256): S_lower is the lower half, so the
    cone volume is V_obj/2 and the vector area is -(superellipse section area) e_z with section
    4 G(1+1/l)^2/G(1+2/l) r^2 (the boundary planes are all z = c_z, whatever m); lateral
    components and the moment vanish by symmetry (rounding, 1e-12).  Measured facet errors at
    n = 64: volume -7.6e-4 .. -9.3e-4, vector area z 3.2e-4 for lam = 4..20; tolerances 2e-3 and
    1e-3; second order (error ratio n = 32 -> 64 within [3.5, 4.5])."""
    R = np.eye(3)
    loop = ref.horizontal_loop(lam, 1.0, C0, R, C0[2], 256, phase=0.37)
    sec = 4 * math.gamma(1 + 1 / lam) ** 2 / math.gamma(1 + 2 / lam)
    v_half = 0.5 * ref.superquadric_volume(lam)
    errs = []
    for n in (32, 64):
        r = ref.loop_integrals_facets(lam, 1.0, C0, R, loop, n, return_info=True)
        assert r["n_fallback"] == 0
        assert np.abs(r["vector_area_lower"][:2]).max() < 1e-12
        assert np.abs(r["moment_lower"]).max() < 1e-12
        errs.append(r["cone_volume_lower"] - v_half)
    assert abs(errs[1]) < 2e-3
    assert abs(r["vector_area_lower"][2] + sec) < 1e-3
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_sphere_cap_loop():
    """Sphere, horizontal loop at z = c_z - 0.5 (m = 400 points): S_lower approximates the
    spherical cap of height h = 0.5 (cos beta = 0.5): area 2 pi r h = pi, cone volume
    r^3/3 * 2 pi (1 - cos beta) = pi/3, vector area -(pi rho^2) e_z with rho^2 = 0.75 (the cap
    closes on the disk of the loop), moment 0.  The exact geodesic-polygon values (great-circle
    boundary) differ from the small-circle cap by slivers O(1/m^2): measured 4.8e-5 (area),
    1.6e-5 (volume), 2.4e-5 (vector area) at m = 400; tolerances 1e-4, 5e-5, 5e-5.  The facet
    sums at n = 64 add the polyhedral error: measured 4.1e-4 (area), 3.0e-4 (volume), 4.2e-4
    (vector area), 9e-6 (moment); tolerances 1e-3, 1e-3, 1e-3, 1e-4."""
    R = np.eye(3)
    loop = ref.horizontal_loop(2, 1.0, C0, R, C0[2] - 0.5, 400, phase=0.37)
    ex = ref.sphere_loop_integrals_exact(1.0, C0, loop)
    vec_cap = np.array([0.0, 0.0, -0.75 * math.pi])
    assert abs(ex["area_lower"] - math.pi) < 1e-4
    assert abs(ex["solid_angle_lower"] - 2 * math.pi * (1 - 0.5)) < 1e-4
    assert abs(ex["cone_volume_lower"] - math.pi / 3) < 5e-5
    assert np.abs(ex["vector_area_lower"] - vec_cap).max() < 5e-5
    r = ref.loop_integrals_facets(2, 1.0, C0, R, loop, 64, return_info=True)
    assert r["n_fallback"] == 0
    assert abs(r["area_lower"] - math.pi) < 1e-3
    assert abs(r["cone_volume_lower"] - math.pi / 3) < 1e-3
    assert np.abs(r["vector_area_lower"] - vec_cap).max() < 1e-3
    assert np.abs(r["moment_lower"]).max() < 1e-4


def test_sphere_wavy_loop_vs_exact():
    """Sphere, tilted non-planar non-convex loop (coarse m = 12, and m = 100): the facet sums equal
    the exact geodesic-polygon integrals to the polyhedral error at n = 48, measured 9.1e-4
    (volume), 9.4e-4 (vector area), 3.8e-3 (z content); tolerances 2e-3, 2e-3, 8e-3."""
    c = np.array([0.3, 0.1, 5.2])
    R = ref.rotation_zyx(0.4, 0.7, -0.3)
    for m in (12, 100):
        loop = _wavy_loop(2, c, R, m)
        r = ref.loop_integrals_facets(2, 1.0, c, R, loop, 48, return_info=True)
        ex = ref.sphere_loop_integrals_exact(1.0, c, loop)
        assert r["n_fallback"] == 0
        assert abs(r["cone_volume_lower"] - ex["cone_volume_lower"]) < 2e-3
        assert np.abs(r["vector_area_lower"] - ex["vector_area_lower"]).max() < 2e-3
        assert abs(r["z_content_lower"] - ex["z_content_lower"]) < 8e-3


@pytest.mark.parametrize("lam,m", [(2, 12), (10, 12), (10, 300)])
def test_lower_plus_upper_is_whole_surface(lam, m):
    """Reversing the loop swaps S_lower and its complement (same boundary planes), so the two
    facet sums add up exactly to the closed polyhedron's sums (cone volume = polyhedral volume,
    vector area 0, moment sum, z content = polyhedral volume, area sum) -- a check of the exact clipping
    (single arc, corners, recursive splits for a loop finer than the facets).  Rounding only:
    1e-12."""
    c = np.array([0.3, 0.1, 5.2])
    R = ref.rotation_zyx(0.4, 0.7, -0.3)
    n = 32
    loop = _wavy_loop(lam, c, R, m)
    a = ref.loop_integrals_facets(lam, 1.0, c, R, loop, n, return_info=True)
    b = ref.loop_integrals_facets(lam, 1.0, c, R, loop[::-1], n, return_info=True)
    assert a["n_fallback"] == 0 and b["n_fallback"] == 0
    full = _full_surface_sums(lam, c, R, n)
    assert np.abs(_as_vec(a) + _as_vec(b) - full).max() < 1e-12
    assert abs(full[7] - full[0]) < 1e-12 and np.abs(full[1:4]).max() < 1e-12
    # both parts are genuine (non-trivial) pieces
    assert 0.2 * full[0] < a["cone_volume_lower"] < 0.8 * full[0]


def test_cap_column_volume_horizontal_loop():
    """For a horizontal loop at height z0 (ccw from above) the fan to c has column volume
    polygon_area * (2 z0 + c_z)/3 exactly (each fan triangle's mean height); 1e-12."""
    R = ref.rotation_zyx(0.2, 0.1, 0.3)
    for lam in (2, 10):
        z0 = C0[2] - 0.3
        loop = ref.horizontal_loop(lam, 1.0, C0, R, z0, 50)
        x, y = loop[:, 0], loop[:, 1]
        poly = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        assert poly > 0
        assert abs(ref.cap_column_volume(C0, loop) - poly * (2 * z0 + C0[2]) / 3) < 1e-12


def test_network_force_sphere_closed_form():
    """Sphere, horizontal loop of m points at z = c_z - 0.5 with radius rho: each chord has length
    2 rho sin(pi/m), midpoint offset (rho cos(pi/m) e_r, -0.5), so Fn = (0, 0, -0.5 m l / |m - c|)
    and taun = 0 (n parallel to m - c) exactly, which the arc rule reproduces to its quadrature
    error (3e-11; the projected chords are great-circle arcs).  Its m -> infinity limit is
    -pi rho."""
    m = 40
    loop = ref.horizontal_loop(2, 1.0, C0, np.eye(3), C0[2] - 0.5, m)
    rho = math.sqrt(0.75)
    l = 2 * rho * math.sin(math.pi / m)
    d = math.sqrt((rho * math.cos(math.pi / m)) ** 2 + 0.25)
    Fn, taun = ref.network_force(2, 1.0, C0, np.eye(3), loop)
    assert np.abs(Fn - [0, 0, -0.5 * m * l / d]).max() < 1e-10  # the 4-point Gauss rule on the arcs
    assert np.abs(taun).max() < 1e-12
    assert abs(Fn[2] + math.pi * rho) < 5e-3   # O(1/m^2) chord error


def test_network_force_arcs_equal_midpoint_rule_on_the_sphere():
    """On a sphere the projected chords are great-circle arcs, and int over one of the unit
    normal is 2 sin(dtheta/2) times the midpoint direction = l n(m) exactly: the arc rule and
    the chord midpoint rule agree on a wavy, tilted loop to the 4-point Gauss rule's error on
    arcs of ~0.17 rad (measured 6e-11 relative, bound 1e-10)."""
    R = ref.rotation_zyx(0.3, -0.2, 0.5)
    loop = _wavy_loop(2, C0, R, 37)
    a = ref.network_force(2, 1.0, C0, R, loop)
    b = ref.network_force_midpoint(2, 1.0, C0, R, loop)
    scale = np.abs(b[0]).max()  # the force; the torque is ~0 on a sphere
    for u, v in zip(a, b):
        assert np.abs(u - v).max() < 1e-10 * scale


def test_network_force_arc_rule_converges_with_the_loop():
    """lam = 10, horizontal sections through the rounded top edges (z = c_z + 0.84): the arc rule
    and the chord-midpoint rule converge to the same limit (a 8192-point loop) at second order in
    the spacing (error ratio 3.9-4.1 per doubling of the points; the arcs and the section differ
    by O(spacing^2)), and 4 Gauss points per chord agree with 8 to 1e-5 |F| (measured 2e-6 on
    the 80-point loop, whose chords turn by up to ~0.3 rad at the rounded corners: far below the
    rule's O(spacing^2) error)."""
    z = C0[2] + 0.84
    fine = ref.network_force(10, 1.0, C0, np.eye(3), ref.horizontal_loop(10, 1.0, C0, np.eye(3), z, 8192))[0]
    errs = {"arc": [], "mid": []}
    for m in (80, 160, 320):
        loop = ref.horizontal_loop(10, 1.0, C0, np.eye(3), z, m)
        errs["arc"].append(abs(ref.network_force(10, 1.0, C0, np.eye(3), loop)[0][2] - fine[2]))
        errs["mid"].append(abs(ref.network_force_midpoint(10, 1.0, C0, np.eye(3), loop)[0][2] - fine[2]))
    for e in errs.values():
        assert 3.7 < e[0] / e[1] < 4.3 and 3.7 < e[1] / e[2] < 4.3
    loop = ref.horizontal_loop(10, 1.0, C0, np.eye(3), z, 80)
    a4 = ref.network_force(10, 1.0, C0, np.eye(3), loop)[0]
    a8 = ref.network_force(10, 1.0, C0, np.eye(3), loop, points=8)[0]
    assert np.abs(a4 - a8).max() < 1e-5 * np.abs(a8).max()


def test_network_force_symmetric_cube_has_no_lateral_force_or_torque():
    """Flat rounded cube (lam = 10, R = I) and a horizontal loop with 4-fold symmetric points
    below the centre: the lateral force and the torque vanish by symmetry (rounding, 1e-12), and
    the vertical force is negative (the normals at the loop point downwards there)."""
    loop = ref.horizontal_loop(10, 1.0, C0, np.eye(3), C0[2] - 0.4, 64)
    Fn, taun = ref.network_force(10, 1.0, C0, np.eye(3), loop)
    assert np.abs(Fn[:2]).max() < 1e-12 and np.abs(taun).max() < 1e-12
    assert Fn[2] < 0


# ------------------------------------------------------------------------ minimiser
def test_projected_gradient_free_film_goes_flat():
    """A randomly perturbed disk (seeded; heights +-0.1, interior radii 3 %, wall angles 0.02)
    relaxes to the flat film at z = V_t/(pi r_c^2) with energy pi r_c^2 (exact for any flat film
    with the gap terms) and zero pressure jump.  The energy error is quadratic in the height
    error, the solver stops at a projected gradient of 1e-9: heights to 1e-6, energy to 1e-9
    relative, volume to 1e-10 relative."""
    X, F, tags = _perturbed_disk(11, n_rings=6, dz=0.1, dr=0.03, dang=0.02)
    disk = math.pi * R_C ** 2
    v_t = disk * 4.9583
    res = ref.minimize_projected_gradient(X, F, tags, R_C, v_t)
    assert res["converged"]
    Y = res["X"]
    assert np.abs(Y[:, 2] - v_t / disk).max() < 1e-6
    assert abs(res["energy"] - disk) < 1e-9 * disk
    assert abs(res["volume"] - v_t) < 1e-10 * v_t
    assert abs(res["dp"]) < 1e-6
    wall = tags == 1
    assert np.abs(np.hypot(Y[wall, 0], Y[wall, 1]) - R_C).max() < 1e-12
    # the energy really went down from the perturbed start
    E = ref.boundary_edges(F)
    e0 = ref.film_area(X, F) + ref.wall_gap(X, E, R_C)[0]
    assert e0 > disk + 1e-3
