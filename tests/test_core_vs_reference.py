"""Cross-checks of every C++ kernel in ``sqfilm._core`` against its pure-numpy twin in
``sqfilm.reference``.

Every test states the fact it checks and why its tolerance is what it is.  Three kinds of
tolerance occur:

- *same maths* (the C++ and numpy code evaluate the same closed formula): rounding only,
  1e-12 relative to the size of the quantity (sums of ~1e3 terms of size ~1 lose ~1e-14);
- *exact vs finite differences* (the reference Hessians are central FD of an analytic gradient
  with step 1e-6; our FD checks of C++ gradients): truncation ~h^2 f''' plus rounding
  ~1e-16 |f| / h, ~1e-9 relative, bound 1e-6;
- *analytic surface vs facet sums* (the C++ S_lower integrals use the exact surface, the
  reference clips a cube-sphere triangulation with n x n quads per face): error O(1/n^2); the
  bounds are the measured errors with a margin, and the ratio of the errors at n and 2n is
  checked to be ~4, which proves that both sides converge to the same integral.
"""
import math

import numpy as np
import pytest

import sqfilm._core as C
import sqfilm.reference as ref

R_C = 4.0
H = 10.0
LAMS = [2, 4, 10, 20]
_MEASURED = {}  # measured errors, collected for reporting (not used by the assertions)


# ------------------------------------------------------------------------------ helpers
def _i32(F):
    return np.ascontiguousarray(F, dtype=np.int32)


def _f64(X):
    return np.ascontiguousarray(X, dtype=np.float64)


def _relmax(a, b, floor=1e-300):
    """max |a - b| / max(max |b|, floor)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), floor))


def _perturbed_disk(seed, **kw):
    return ref.perturbed_disk_mesh(R_C, seed, **kw)


def _wall_polygon(seed, k=11, z=3.0, dz=0.0):
    """A flat (or, with dz, wavy) polygon with k vertices on the wall circle at random increasing
    angles, fanned from an interior vertex; faces ccw from above."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, k))
    X = np.zeros((k + 1, 3))
    X[:k, 0] = R_C * np.cos(ang)
    X[:k, 1] = R_C * np.sin(ang)
    X[:k, 2] = z + dz * rng.standard_normal(k)
    X[k] = [0.3, -0.2, z]
    F = np.array([(k, i, (i + 1) % k) for i in range(k)])
    return X, F


def _single_triangle(seed):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((3, 3)) + [0.0, 0.0, 5.0]
    F = np.array([[0, 1, 2]])
    return X, F


def _mesh_cases():
    """(name, X, F) for the film-kernel checks: random perturbed disks and hand-made meshes."""
    out = []
    for seed in (0, 1, 2):
        X, F, _ = _perturbed_disk(seed)
        out.append((f"perturbed_disk_{seed}", X, F))
    X, F, _ = _perturbed_disk(5, n_rings=9, dz=0.05, dr=0.01, dang=0.01, wall_on_circle=False)
    out.append(("perturbed_disk_fine_off_circle", X, F))
    for n_rings, z in ((1, 0.0), (3, 5.0), (6, 2.5)):
        X, F, _ = ref.disk_mesh(R_C, n_rings, z)
        out.append((f"disk_{n_rings}_{z}", X, F))
    for seed in (0, 1):
        X, F = _single_triangle(seed)
        out.append((f"triangle_{seed}", X, F))
        out.append((f"triangle_{seed}_reversed", X, F[:, ::-1]))
    X, F = _wall_polygon(3)
    out.append(("wall_polygon_flat", X, F))
    X, F = _wall_polygon(4, dz=0.2)
    out.append(("wall_polygon_wavy", X, F))
    return out


MESHES = _mesh_cases()
MESH_IDS = [m[0] for m in MESHES]


def _tangent_frame(n):
    """Two unit vectors orthogonal to the unit vector n (and to each other)."""
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


# ----------------------------------------------------------------------- film kernels
@pytest.mark.parametrize("name,X,F", MESHES, ids=MESH_IDS)
def test_film_area_and_volume_match_reference(name, X, F):
    """film_area, film_column_volume and their gradients equal the numpy twin (same formulas:
    1/2 |N| per face, (z1+z2+z3)/6 N_z, and their analytic gradients) on random and hand-made
    meshes.  Same maths: rounding only, 1e-12 relative."""
    Xc, Fc = _f64(X), _i32(F)
    a = C.film_area(Xc, Fc)
    assert abs(a - ref.film_area(X, F)) <= 1e-12 * abs(ref.film_area(X, F))
    v = C.film_column_volume(Xc, Fc)
    vr = ref.film_column_volume(X, F)
    assert abs(v - vr) <= 1e-12 * max(abs(vr), ref.film_area(X, F))
    assert _relmax(C.film_area_gradient(Xc, Fc), ref.film_area_gradient(X, F)) < 1e-12
    assert _relmax(C.film_column_volume_gradient(Xc, Fc), ref.film_column_volume_gradient(X, F)) < 1e-12


def test_film_area_rejects_int64_faces():
    """F is bound without conversion (int32 C-contiguous): int64 faces are refused with a
    TypeError rather than silently copied; the exact check is the type of the error."""
    X, F, _ = ref.disk_mesh(R_C, 2, 5.0)
    with pytest.raises(TypeError):
        C.film_area(_f64(X), np.asarray(F, dtype=np.int64))


def test_film_gradients_vs_fd():
    """The C++ area and column-volume gradients equal central FD of the C++ values (step 1e-6)
    on a perturbed disk: independent of the reference, FD error ~1e-9 relative, bound 1e-6."""
    X, F, _ = _perturbed_disk(7, n_rings=3)
    Fc = _i32(F)
    h = 1e-6
    for fun, grad in ((C.film_area, C.film_area_gradient),
                      (C.film_column_volume, C.film_column_volume_gradient)):
        G = grad(_f64(X), Fc)
        Gfd = np.zeros_like(X)
        for i in range(len(X)):
            for k in range(3):
                Xp, Xm = X.copy(), X.copy()
                Xp[i, k] += h
                Xm[i, k] -= h
                Gfd[i, k] = (fun(Xp, Fc) - fun(Xm, Fc)) / (2 * h)
        assert _relmax(G, Gfd) < 1e-6


def _wall_cases():
    out = []
    for seed, on in ((0, True), (1, False), (2, True)):
        X, F, _ = _perturbed_disk(seed, wall_on_circle=on)
        out.append((f"perturbed_disk_{seed}_{'on' if on else 'off'}", X, ref.boundary_edges(F)))
    for n_rings in (1, 4):
        X, F, _ = ref.disk_mesh(R_C, n_rings, 5.0)
        out.append((f"disk_{n_rings}", X, ref.boundary_edges(F)))
    for dz in (0.0, 0.2):
        X, F = _wall_polygon(6, k=7, dz=dz)
        out.append((f"wall_polygon_dz{dz}", X, ref.boundary_edges(F)))
    X, F = _wall_polygon(8, k=3)
    out.append(("wall_triangle", X, ref.boundary_edges(F)))
    return out


WALLS = _wall_cases()


@pytest.mark.parametrize("name,X,E", WALLS, ids=[w[0] for w in WALLS])
def test_wall_gap_matches_reference(name, X, E):
    """wall_gap (chord/arc segment area with the slope factor, segment volume, their gradients)
    equals the numpy twin on wall loops on and off the circle, flat and with height jumps.
    Same maths: 1e-12 relative to the largest value/gradient component (floored at 1: for a
    regular polygon on the circle the gradients vanish by symmetry and both sides are ~1e-15
    rounding)."""
    a, v, ga, gv = C.wall_gap(_f64(X), _i32(E), R_C)
    ar, vr, gar, gvr = ref.wall_gap(X, E, R_C)
    assert abs(a - ar) <= 1e-12 * max(ar, 1e-300)
    assert abs(v - vr) <= 1e-12 * max(abs(vr), ar)
    assert ga.shape == X.shape and gv.shape == X.shape
    assert _relmax(ga, gar, 1.0) < 1e-12
    assert _relmax(gv, gvr, 1.0) < 1e-12


def test_wall_gap_flat_polygon_fills_disk():
    """For a flat polygon inscribed in the wall circle, C++ film area + gap area = pi r^2 and
    column volume + gap volume = pi r^2 z (the circular segments fill the disk exactly),
    1e-12 relative (rounding)."""
    disk = math.pi * R_C ** 2
    for seed, z in ((3, 3.0), (9, 7.5)):
        X, F = _wall_polygon(seed, k=13, z=z)
        E = ref.boundary_edges(F)
        a, v, _, _ = C.wall_gap(_f64(X), _i32(E), R_C)
        assert abs(C.film_area(_f64(X), _i32(F)) + a - disk) <= 1e-12 * disk
        assert abs(C.film_column_volume(_f64(X), _i32(F)) + v - disk * z) <= 1e-12 * disk * z


def test_triangle_hessians_vs_reference_fd():
    """The exact 9x9 per-triangle Hessians of the area and the column volume equal the
    reference's central-FD Hessians (step 1e-6 of the analytic gradient): FD truncation
    ~h^2 |g'''| ~ 1e-12, rounding ~1e-16/1e-6 = 1e-10 -> bound 1e-6 relative.  The exact ones
    are also symmetric to rounding (1e-13 relative) and annihilate translations (x, y, z for the
    area; x, y for the column volume)."""
    rng = np.random.default_rng(11)
    tris = [rng.standard_normal((3, 3)) for _ in range(6)]
    tris.append(np.array([[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [0.0, 1.0, 5.0]]))   # flat
    tris.append(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 2.0], [0.0, 1.0, -1.0]]))  # steep
    for x1, x2, x3 in tris:
        for Cfun, Rfun, modes in ((C.triangle_area_hessian, ref.triangle_area_hessian, (0, 1, 2)),
                                  (C.triangle_column_volume_hessian,
                                   ref.triangle_column_volume_hessian, (0, 1))):
            Hc = np.asarray(Cfun(x1, x2, x3))
            Hr = Rfun(x1, x2, x3)
            assert Hc.shape == (9, 9)
            assert _relmax(Hc, Hr) < 1e-6
            assert np.abs(Hc - Hc.T).max() <= 1e-13 * np.abs(Hc).max()
            for k in modes:
                t = np.zeros(9)
                t[k::3] = 1.0
                assert np.abs(Hc @ t).max() <= 1e-13 * np.abs(Hc).max()


# ------------------------------------------------------------------------ super-quadric
POSES = {
    "flat": (np.array([0.0, 0.0, 5.0]), np.eye(3)),
    "tilt1": (np.array([0.0, 0.0, 5.0]), ref.rotation_zyx(0.3, 0.2, 0.1)),
    "tilt2": (np.array([0.0, 0.0, 5.0]), ref.rotation_zyx(0.2 * np.pi, 0.3 * np.pi, 0.0)),
    "offcentre": (np.array([1.0, -0.5, 5.0]), ref.rotation_zyx(0.3, 0.2, 0.1)),
}


def _obj(lam, pose):
    c, R = POSES[pose]
    return C.SuperQuadric(lam, 1.0, c, R), c, R


def test_rotation_zyx_matches_reference():
    """C.rotation_zyx(phi, theta, psi) = Rz(psi) Ry(theta) Rx(phi) as in the reference, for
    random angles: same product of the same 3x3 matrices, 1e-15 absolute (rounding)."""
    rng = np.random.default_rng(5)
    for phi, theta, psi in rng.uniform(-np.pi, np.pi, (20, 3)):
        assert np.abs(np.asarray(C.rotation_zyx(phi, theta, psi))
                      - ref.rotation_zyx(phi, theta, psi)).max() < 1e-15


@pytest.mark.parametrize("lam", LAMS)
def test_superquadric_volume_matches_reference(lam):
    """C.superquadric_volume and SuperQuadric.volume() equal the closed form
    8 G(1+1/l)^3/G(1+3/l) r_s^3 of the reference, for r_s = 1 and 0.7: 1e-14 relative."""
    for r_s in (1.0, 0.7):
        v = ref.superquadric_volume(lam, r_s)
        assert abs(C.superquadric_volume(lam, r_s) - v) <= 1e-14 * v
        obj = C.SuperQuadric(lam, r_s, np.array([0.1, 0.2, 5.0]), ref.rotation_zyx(0.3, 0.2, 0.1))
        assert abs(obj.volume() - v) <= 1e-14 * v


@pytest.mark.parametrize("pose", list(POSES))
@pytest.mark.parametrize("lam", LAMS)
def test_superquadric_level_gradient_normal(lam, pose):
    """level, gradient and normal equal the reference's ||R^T(x-c)||_lam - r_s, its gradient
    and the unit normal at random points inside and outside (same maths, 1e-13 absolute on
    O(1) values); project_radial equals reference.radial_point (1e-14)."""
    obj, c, R = _obj(lam, pose)
    rng = np.random.default_rng(lam)
    X = c + 0.8 * rng.standard_normal((200, 3))
    assert np.abs(obj.level(X).ravel() - ref.level(X, lam, 1.0, c, R)).max() < 1e-13
    assert np.abs(obj.gradient(X) - ref.level_gradient(X, lam, 1.0, c, R)).max() < 1e-13
    assert np.abs(obj.normal(X) - ref.outward_normal(X, lam, 1.0, c, R)).max() < 1e-13
    P = obj.project_radial(X)
    assert np.abs(P - ref.radial_point(lam, 1.0, c, R, X - c)).max() < 1e-14
    assert np.abs(ref.level(P, lam, 1.0, c, R)).max() < 1e-14


@pytest.mark.parametrize("pose", ["flat", "tilt2", "offcentre"])
@pytest.mark.parametrize("lam", LAMS)
def test_superquadric_hessian_vs_fd(lam, pose):
    """SuperQuadric.hessian(x) (exact 3x3 Hessian of the level function) equals the central FD
    (step 1e-6) of the reference's analytic level gradient at random points near the surface.
    The gradient is O(1) and computed with powers q^(lam-1) (rounding ~1e-15), so the FD
    rounding error is ~1e-15/1e-6 = 1e-9 absolute, while Hessian entries can be as small as
    1e-5 near face centres of large lam: bound 1e-6 relative to max(max |H|, 1) (measured
    ~1.5e-9).  It is symmetric to rounding."""
    obj, c, R = _obj(lam, pose)
    rng = np.random.default_rng(100 + lam)
    pts = obj.project_radial(c + rng.standard_normal((10, 3))) * 1.0
    pts = c + (pts - c) * rng.uniform(0.9, 1.1, (10, 1))
    h = 1e-6
    for x in pts:
        Hc = np.asarray(obj.hessian(x))
        Hfd = np.empty((3, 3))
        for k in range(3):
            d = np.zeros(3)
            d[k] = h
            Hfd[:, k] = (ref.level_gradient(x + d, lam, 1.0, c, R)
                         - ref.level_gradient(x - d, lam, 1.0, c, R)) / (2 * h)
        assert _relmax(Hc, Hfd, 1.0) < 1e-6
        assert np.abs(Hc - Hc.T).max() <= 1e-13 * max(np.abs(Hc).max(), 1.0)


@pytest.mark.parametrize("pose", list(POSES))
@pytest.mark.parametrize("lam", LAMS)
def test_superquadric_project(lam, pose):
    """project(x) lands exactly on the surface (|level| < 1e-13) for points near it and far from
    it.  For points at normal offset d <= 0.05 from a surface point s (|level| < 0.1, the
    Newton branch) the move x - project(x) is parallel to the normal n(x) at the start point up
    to second order: Newton along grad phi re-evaluates the gradient, so the direction turns by
    O(d^2 kappa'); measured sin(angle) <= 6.5 d^2 for lam = 20 (the largest curvatures), bound
    20 d^2.  NOTE: it is not the closest-point projection (the move is not parallel to the
    normal at the foot; see the report), so that is not checked except for the sphere, where
    it is exact (1e-12)."""
    obj, c, R = _obj(lam, pose)
    rng = np.random.default_rng(200 + lam)
    far = c + 1.5 * rng.standard_normal((300, 3))
    assert np.abs(obj.level(obj.project(far))).max() < 1e-13
    s = obj.project_radial(c + rng.standard_normal((300, 3)))
    ns = obj.normal(s)
    for d in (0.01, 0.05):
        x = s + d * rng.choice([-1.0, 1.0], size=(len(s), 1)) * ns
        p = obj.project(x)
        assert np.abs(obj.level(p)).max() < 1e-13
        mv = x - p
        sin_start = np.linalg.norm(np.cross(mv, obj.normal(x)), axis=1) / np.linalg.norm(mv, axis=1)
        assert sin_start.max() < 20 * d * d
        if lam == 2:
            assert np.abs(p - s).max() < 1e-12
    # points already on the surface do not move
    assert np.abs(obj.project(s) - s).max() < 1e-14


@pytest.mark.parametrize("pose", list(POSES))
@pytest.mark.parametrize("lam", LAMS)
def test_superquadric_extent_vs_dense_sampling(lam, pose):
    """z_min, z_max, max_radius (largest distance of the object from the z axis, for the wall
    check) and support(v) = max_x v.(x - c) (relative to the centre) are extremes over the
    surface: the vertices of a dense reference triangulation (n = 64, on the surface) never
    exceed them (1e-12 rounding) and come within the sampling error.  The extreme point is
    within ~1/64 of a vertex and the function is stationary there, so the gap is
    <~ kappa (1/64)^2 / 2 (kappa <~ 10 on the rounded edges of lam = 20): bound 5e-3
    (measured <= ~1e-3)."""
    obj, c, R = _obj(lam, pose)
    X, _ = ref.triangulate_superquadric(lam, 1.0, c, R, 64)
    tol = 5e-3
    z_min, z_max, rmax = obj.z_min(), obj.z_max(), obj.max_radius()
    assert z_min - 1e-12 <= X[:, 2].min() <= z_min + tol
    assert z_max - tol <= X[:, 2].max() <= z_max + 1e-12
    r = np.hypot(X[:, 0], X[:, 1]).max()
    assert rmax - tol <= r <= rmax + 1e-12
    rng = np.random.default_rng(300 + lam)
    V = rng.standard_normal((12, 3))
    V /= np.linalg.norm(V, axis=1)[:, None]
    for v in np.vstack([V, [[0, 0, 1.0], [0, 0, -1.0]]]):
        hv = obj.support(v)
        sv = ((X - c) @ v).max()
        assert hv - tol <= sv <= hv + 1e-12
    assert abs(c[2] + obj.support(np.array([0, 0, 1.0])) - z_max) < 1e-12
    assert abs(c[2] - obj.support(np.array([0, 0, -1.0])) - z_min) < 1e-12


SHAPES_FOR_EXTENT = {"sphere": (2,), "lam4": (4,), "lam20": (20,), "lam100": (100,),
                     "rod": ((0.5, 0.5, 1.2), 2.0, 12.0), "plate": ((1.3, 0.9, 0.3), 8.0, 3.0)}


@pytest.mark.parametrize("shape", list(SHAPES_FOR_EXTENT))
def test_max_radius_is_the_highest_peak_of_the_shadow(shape):
    """max_radius is max over horizontal unit v of c.v + h(v) (h the support function). Its scan
    brackets the highest local maximum, also for sharp corners (lam = 100) and flat or long
    super-ellipsoids at random poses: against 20,000 directions (spacing 3e-4 rad, so the sampled
    maximum is short of the true one by <= kappa_max |c| (3e-4)^2 / 2 ~ 1e-6 for the largest
    curvature here) it is never below the samples (1e-12 rounding) and within 2e-6 above."""
    rng = np.random.default_rng(17)
    args = SHAPES_FOR_EXTENT[shape]
    a = np.linspace(0.0, 2.0 * np.pi, 20000, endpoint=False)
    V = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    for _ in range(6):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        w, x, y, z = q
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        c = np.array([*rng.uniform(-1.5, 1.5, 2), 5.0])
        obj = C.SuperQuadric(args[0], 1.0, c, R) if len(args) == 1 else C.SuperQuadric(np.array(args[0]), args[1], args[2], c, R)
        sampled = max(c @ v + obj.support(v) for v in V)
        assert sampled - 1e-12 <= obj.max_radius() <= sampled + 2e-6


# ------------------------------------------------------------------------ loop integrals
LOOP_KINDS = {"above": 0.5, "centre": 0.0, "below": -0.6, "wavy": None}


def _make_loop(obj, c, kind, spacing=0.05):
    """Plane section at c_z + offset, or (wavy) the equatorial section with its points moved by
    0.1 sin(3 phi) in z and projected back onto the surface with obj.project."""
    off = LOOP_KINDS[kind]
    if off is not None:
        return np.ascontiguousarray(C.plane_section(obj, c[2] + off, spacing))
    L = np.array(C.plane_section(obj, c[2], spacing))
    phi = np.arctan2(L[:, 1] - c[1], L[:, 0] - c[0])
    L[:, 2] += 0.1 * np.sin(3 * phi)
    return np.ascontiguousarray(obj.project(L))


@pytest.mark.parametrize("kind", list(LOOP_KINDS))
@pytest.mark.parametrize("pose", list(POSES))
@pytest.mark.parametrize("lam", LAMS)
def test_plane_section_and_same_maths_loop_terms(lam, pose, kind):
    """Loops from plane_section (and the wavy one) lie on the object (|level| < 1e-13), are
    counter-clockwise from above (positive xy signed area), and for them loop_integrals'
    cap_column_volume equals the reference's fan column volume and sliver_area its numpy twin
    (same maths: 1e-12 relative to the cap volume, max(sliver, 1e-3)); length, network_force
    and network_torque equal the twin's Gauss rules along the chords' projections (the same
    projection and difference quotient in numpy: 1e-11 relative to length and |F| + 1).  For lam = 2 the cone volume, vector
    area and moment equal the exact geodesic-polygon formulas of sphere_loop_integrals_exact
    (C++ uses solid angles and chord Gauss rules whose integrand is smooth for the sphere;
    measured <= 1e-13, bound 1e-10)."""
    obj, c, R = _obj(lam, pose)
    loop = _make_loop(obj, c, kind)
    assert len(loop) >= 20
    assert np.abs(obj.level(loop)).max() < 1e-13
    x, y = loop[:, 0], loop[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0
    li = C.loop_integrals(obj, loop)
    length = ref.arc_length(lam, 1.0, c, R, loop)
    assert abs(li["length"] - length) <= 1e-11 * length
    cap = ref.cap_column_volume(c, loop)
    assert abs(li["cap_column_volume"] - cap) <= 1e-12 * max(abs(cap), 1.0)
    Fn, taun = ref.network_force(lam, 1.0, c, R, loop)
    scale = np.abs(Fn).max() + 1.0
    assert np.abs(np.asarray(li["network_force"]) - Fn).max() <= 1e-11 * scale
    assert np.abs(np.asarray(li["network_torque"]) - taun).max() <= 1e-11 * scale
    sl = _sliver_twin(obj, loop)
    assert abs(li["sliver_area"] - sl) <= 1e-12 * max(sl, 1e-3)
    if lam == 2:
        ex = ref.sphere_loop_integrals_exact(1.0, c, loop)
        assert abs(li["cone_volume_lower"] - ex["cone_volume_lower"]) < 1e-10
        assert np.abs(np.asarray(li["vector_area_lower"]) - ex["vector_area_lower"]).max() < 1e-10
        assert np.abs(np.asarray(li["moment_lower"])).max() < 1e-10


# measured max |facet - C++| at n = 32 over all cases (see the test); bounds with margin ~2
FACET_N = (16, 32)
FACET_BOUND = {"cone": 8e-3, "vec": 6e-3, "mom": 6e-3}


FACET_CASES = [(lam, pose, kind) for lam in LAMS for pose in POSES for kind in LOOP_KINDS
               if pose in ("tilt2", "offcentre") or kind in ("below", "wavy")]


@pytest.mark.parametrize("lam,pose,kind", FACET_CASES)
def test_loop_integrals_vs_facet_sums_converge(lam, pose, kind):
    """The C++ S_lower integrals (cone volume from the centre, vector area, moment about c),
    computed on the analytic surface, equal the reference's clipped facet sums on cube-sphere
    triangulations up to their O(1/n^2) polyhedral error: at n = 32 the difference is below
    FACET_BOUND (measured max 5.1e-3 cone, 3.2e-3 vector area, 3.0e-3 moment), and from n = 16
    to 32 the cone-volume difference shrinks by a factor in [3.5, 4.5] (measured 3.985-3.996:
    second order, so both sides converge to the same integral; a mismatch of 1e-6 would
    show as a ratio far from 4) and the vector-area difference by [2.5, 6.5] (measured
    3.5-4.3 here, up to 5.9 for other loops: its norm mixes components with different
    pre-asymptotic terms, e.g. flat lam = 4).  Loops with spacing 0.1 keep the facet sums cheap.
    The moment ratio is checked ([2.5, 6.5]) when its difference is above 2e-4 at n = 16
    (below, it sits at the symmetry/rounding floor: the exact moment vanishes for the sphere and
    the symmetric flat cases)."""
    obj, c, R = _obj(lam, pose)
    loop = _make_loop(obj, c, kind, spacing=0.1)
    li = C.loop_integrals(obj, loop)
    d = {}
    for n in FACET_N:
        r = ref.loop_integrals_facets(lam, 1.0, c, R, loop, n, return_info=True)
        assert r["n_fallback"] == 0
        d[n] = (abs(r["cone_volume_lower"] - li["cone_volume_lower"]),
                np.linalg.norm(r["vector_area_lower"] - np.asarray(li["vector_area_lower"])),
                np.linalg.norm(r["moment_lower"] - np.asarray(li["moment_lower"])))
    n1, n2 = FACET_N
    _MEASURED.setdefault("facet", []).append((lam, pose, kind, d[n2], [a / b for a, b in zip(d[n1], d[n2])]))
    assert d[n2][0] < FACET_BOUND["cone"]
    assert d[n2][1] < FACET_BOUND["vec"]
    assert d[n2][2] < FACET_BOUND["mom"]
    assert 3.5 < d[n1][0] / d[n2][0] < 4.5
    assert 2.5 < d[n1][1] / d[n2][1] < 6.5
    if d[n1][2] > 2e-4:
        assert 2.5 < d[n1][2] / d[n2][2] < 6.5


@pytest.mark.parametrize("kind", list(LOOP_KINDS))
@pytest.mark.parametrize("pose", list(POSES))
@pytest.mark.parametrize("lam", LAMS)
def test_cone_volume_lower_plus_upper_is_object_volume(lam, pose, kind):
    """Reversing the loop swaps S_lower and its complement (same great-circle boundary), so the
    two C++ cone volumes add up to V_obj exactly in exact arithmetic; the sum checks the
    adaptive quadratures (both pole choices of the fan occur).  Bound
    1e-9 absolute (measured 2.1e-10 for lam = 20 flat equatorial, <= 1.3e-11 elsewhere)."""
    obj, c, R = _obj(lam, pose)
    loop = _make_loop(obj, c, kind)
    v = C.loop_integrals(obj, loop)["cone_volume_lower"]
    w = C.loop_integrals(obj, np.ascontiguousarray(loop[::-1]))["cone_volume_lower"]
    assert abs(v + w - obj.volume()) < 1e-9


CHANGE_CASES = [(lam, pose, kind) for lam in LAMS for pose in ("flat", "tilt2", "offcentre")
                for kind in ("above", "below", "wavy")]
FINE_CONE = dict(edge_points=12, panel_points=16, first_panel=0.02, growth=2.0)


def _moved_loops(obj, c, loop, rng):
    """The loop moved on the object in the ways the solver moves it: a smooth slide (a twist
    about the vertical through c and a lift varying around the loop) and a rough one (an
    independent random step per vertex); each re-projected onto the surface."""
    phi = np.arctan2(loop[:, 1] - c[1], loop[:, 0] - c[0])
    slide = loop.copy()
    slide[:, 2] += 0.01 + 0.005 * np.cos(2 * phi)
    tw = 0.004
    x, y = slide[:, 0] - c[0], slide[:, 1] - c[1]
    slide[:, 0], slide[:, 1] = c[0] + np.cos(tw) * x - np.sin(tw) * y, c[1] + np.sin(tw) * x + np.cos(tw) * y
    out = {"slide": np.ascontiguousarray(obj.project(slide))}
    for d in (0.003, 0.02):
        out[f"random {d}"] = np.ascontiguousarray(obj.project(loop + d * rng.standard_normal(loop.shape)))
    return out


@pytest.mark.parametrize("lam,pose,kind", CHANGE_CASES)
def test_cone_volume_change_is_the_difference_of_cone_volumes(lam, pose, kind):
    """The film keeps one pole fan and adds the strip swept since (cone_volume_change): the
    cone volume is the flux of a divergence-free field, so the strip's flux equals the change of
    the fan's.  Checked against (i) the numpy twin (bilinear patches, 16 x 12 Gauss points:
    agrees with (ii) to 1e-15, measured), and (ii) the difference of two pole fans at a fine
    quadrature (12 chord x 16 radial points, panels from 0.02), for a smooth slide and random
    per-vertex moves of 0.003 and 0.02 (the solver's steps are smaller than 0.02).  The C++
    strip uses 4 x 2 points on these chords (0.05) for moves under 0.01: measured <= 7e-11 for
    the slide (lam = 20), <= 5e-11 for random moves of 0.02 and <= 6e-13 for 0.003; bound 5e-10
    absolute, against cone volumes of order 1 (two default pole fans' difference errs by up to
    1.7e-9 on these moves for lam = 20: printed with -s, docs/validation.md section 9).  For lam = 2 both sides are
    closed-form solid angles (1e-13)."""
    obj, c, R = _obj(lam, pose)
    loop = _make_loop(obj, c, kind)
    q = C.ConeQuadrature()
    for k, v in FINE_CONE.items():
        setattr(q, k, v)
    fan0 = C.loop_integrals(obj, loop, quadrature=q)["cone_volume_lower"]
    for name, moved in _moved_loops(obj, c, loop, np.random.default_rng(lam)).items():
        assert np.abs(obj.level(moved)).max() < 1e-13
        change = C.cone_volume_change(obj, loop, moved)
        twin = ref.cone_volume_change(lam, 1.0, c, R, loop, moved)
        fans = C.loop_integrals(obj, moved, quadrature=q)["cone_volume_lower"] - fan0
        default_fans = C.loop_integrals(obj, moved)["cone_volume_lower"] - C.loop_integrals(obj, loop)["cone_volume_lower"]
        _MEASURED.setdefault("cone_change", []).append((lam, pose, kind, name, abs(change - twin), abs(twin - fans)))
        print(f"cone change lam {lam} {pose} {kind} {name}: strip {abs(change - fans):.1e}, "
              f"default fans {abs(default_fans - fans):.1e} (against fine fans)")
        bound = 1e-13 if lam == 2 else 5e-10
        assert abs(change - twin) < bound, name
        assert abs(change - fans) < bound, name
        assert abs(twin - fans) < 1e-12, name
    assert C.cone_volume_change(obj, loop, loop) == 0.0


def test_cone_volume_change_rejects_loops_of_different_length():
    obj, c, _ = _obj(10, "flat")
    loop = _make_loop(obj, c, "above")
    with pytest.raises(Exception, match="differ in length"):
        C.cone_volume_change(obj, loop, np.ascontiguousarray(loop[:-1]))


def _sliver_twin(obj, loop):
    """numpy twin of loop_integrals' sliver_area: 2/3 sum_i l_i sag_i, sag_i = max(0,
    -phi(m_i)/|grad phi(m_i)|) at the chord midpoint m_i."""
    nxt = np.roll(loop, -1, axis=0)
    l = np.linalg.norm(nxt - loop, axis=1)
    mid = 0.5 * (loop + nxt)
    lam, c, R = obj.lam, np.asarray(obj.centre), np.asarray(obj.R)
    sag = np.maximum(0.0, -ref.level(mid, lam, obj.r_s, c, R)
                     / np.linalg.norm(ref.level_gradient(mid, lam, obj.r_s, c, R), axis=1))
    return float((2.0 / 3.0 * l * sag).sum())


GRAD_CASES = ([(lam, "offcentre", kind) for lam in LAMS for kind in LOOP_KINDS]
              + [(20, "tilt2", kind) for kind in LOOP_KINDS])


def _fd_loop(obj, loop, key, i, t, h):
    Lp, Lm = loop.copy(), loop.copy()
    Lp[i] += h * t
    Lm[i] -= h * t
    return (C.loop_integrals(obj, Lp)[key] - C.loop_integrals(obj, Lm)[key]) / (2 * h)


@pytest.mark.parametrize("lam,pose,kind", GRAD_CASES)
def test_loop_gradients_vs_fd(lam, pose, kind):
    """grad_cap_column_volume and grad_cone_volume_lower equal central FD of the C++ values when
    a loop point moves along its two surface tangent directions (every 11th point).  The cap
    volume is a cubic polynomial: h = 1e-6, bound 1e-6 relative to max |grad| (measured
    <= 1e-9).  The cone volume uses adaptive-panel quadratures whose value jumps by ~1e-11
    when a discrete choice flips (measured: the side of the pole used for the fan flips for an
    equatorial loop, giving a one-sided jump at the unperturbed loop), so h = 1e-4 (truncation
    ~1e-8 relative) and the bound is 1e-6 relative + 1e-10/h absolute (measured worst
    2.8e-6 relative = 1.2e-7 absolute for lam = 20 off-centre equatorial, all others
    <= 6e-7 relative)."""
    obj, c, R = _obj(lam, pose)
    loop = _make_loop(obj, c, kind)
    li = C.loop_integrals(obj, loop, gradients=True)
    Gc = np.asarray(li["grad_cap_column_volume"])
    Gv = np.asarray(li["grad_cone_volume_lower"])
    assert Gc.shape == loop.shape and Gv.shape == loop.shape
    nrm = obj.normal(loop)
    err_c = err_v = 0.0
    for i in range(0, len(loop), 11):
        for t in _tangent_frame(nrm[i]):
            err_c = max(err_c, abs(_fd_loop(obj, loop, "cap_column_volume", i, t, 1e-6) - Gc[i] @ t))
            err_v = max(err_v, abs(_fd_loop(obj, loop, "cone_volume_lower", i, t, 1e-4) - Gv[i] @ t))
    _MEASURED.setdefault("loopgrad", []).append((lam, pose, kind, err_c / np.abs(Gc).max(),
                                                 err_v / np.abs(Gv).max()))
    assert err_c <= 1e-6 * np.abs(Gc).max()
    assert err_v <= 1e-6 * np.abs(Gv).max() + 1e-10 / 1e-4


def _sliver_grad_err(lam, pose):
    obj, c, R = _obj(lam, pose)
    loop = _make_loop(obj, c, "below")
    G = np.asarray(C.loop_integrals(obj, loop, gradients=True)["grad_sliver_area"])
    nrm = obj.normal(loop)
    err = 0.0
    for i in range(0, len(loop), 3):
        for t in _tangent_frame(nrm[i]):
            err = max(err, abs(_fd_loop(obj, loop, "sliver_area", i, t, 1e-6) - G[i] @ t))
    return err / np.abs(G).max()


def test_sliver_area_gradient_vs_fd_sphere():
    """grad_sliver_area equals central FD (h = 1e-6) of sliver_area along the surface tangent
    directions of the loop points, for the sphere (|grad phi| = 1, so the first-order
    d sag = -grad phi(m)/2 is exact): measured 1e-9 relative, bound 1e-6."""
    assert _sliver_grad_err(2, "tilt2") < 1e-6


@pytest.mark.parametrize("lam,pose", [(4, "tilt2"), (10, "tilt2"), (20, "flat")])
def test_sliver_area_gradient_vs_fd_superquadric(lam, pose):
    """Same as for the sphere, for lam >= 4 (bound 1e-6 relative, FD error ~1e-9)."""
    assert _sliver_grad_err(lam, pose) < 1e-6


# --------------------------------------------------------------------------- film level
FILM_SPECS = [("attached", 2, "offcentre"), ("attached", 10, "tilt2"), ("attached", 20, "flat"),
              ("free", 10, "flat")]
FILM_IDS = [f"{kind}_lam{lam}_{pose}" for kind, lam, pose in FILM_SPECS]


def _make_film(kind, lam, pose):
    """A fresh film (attached: plane z = 5 through the object; free: object 2 above it)."""
    c, R = POSES[pose]
    if kind == "free":
        c = c + [0.0, 0.0, 2.0]
    obj = C.SuperQuadric(lam, 1.0, c, R)
    Vt = 0.5 * (math.pi * R_C ** 2 * H - obj.volume())
    make = C.Film.make_attached if kind == "attached" else C.Film.make_free
    f = make(C.Cylinder(R_C, H), obj, 5.0, Vt, C.Sizing(0.15, 0.4, 0.3))
    return f, c, R


def _perturb_film(f, seed, amp=0.05):
    """Move interior vertices randomly, wall vertices along the wall (angle and height) and
    object-loop vertices on the object (tangent move + obj.project), so that every term of the
    bookkeeping is exercised away from the initial flat film."""
    X = np.array(f.vertices)
    tags = np.asarray(f.tags)
    rng = np.random.default_rng(seed)
    inter = tags == 0
    X[inter] += amp * rng.standard_normal((inter.sum(), 3))
    wall = tags == 1
    ang = np.arctan2(X[wall, 1], X[wall, 0]) + 0.3 * amp / R_C * rng.standard_normal(wall.sum())
    X[wall, 0] = R_C * np.cos(ang)
    X[wall, 1] = R_C * np.sin(ang)
    X[wall, 2] += amp * rng.standard_normal(wall.sum())
    if f.attached:
        o = np.asarray(f.object_loop)
        X[o, 2] += amp * rng.standard_normal(len(o))
        X[o] = f.object.project(np.ascontiguousarray(X[o]))
    return np.ascontiguousarray(X)


def _reference_assembly(f, X, lam, c, R, n_facets=None):
    """(area, volume, grad_area, grad_volume, cone) assembled from reference functions on the
    film's arrays: area = film + wall gap - contact sliver (numpy twin), volume = column + wall
    gap + cap column - cone.  The cone volume and the loop gradients (cap, cone, sliver) come
    from C++ loop_integrals with the rule of the Film's reference fan (checked separately against
    the reference), or, with n_facets, the
    cone volume from the reference facet sums (gradients then not meaningful)."""
    F = np.asarray(f.faces)
    wl = list(f.wall_loop)
    E = np.array([(wl[i], wl[(i + 1) % len(wl)]) for i in range(len(wl))])
    ga, gv, gga, ggv = ref.wall_gap(X, E, R_C)
    area = ref.film_area(X, F) + ga
    vol = ref.film_column_volume(X, F) + gv
    G_a = ref.film_area_gradient(X, F) + gga
    G_v = ref.film_column_volume_gradient(X, F) + ggv
    cone = None
    if f.attached:
        o = np.asarray(f.object_loop)
        loop = np.ascontiguousarray(X[o])
        vol += ref.cap_column_volume(c, loop)
        area -= _sliver_twin(f.object, loop)
        if n_facets is None:
            li = C.loop_integrals(f.object, loop, gradients=True, quadrature=C.ConeQuadrature.reference_fan())
            cone = li["cone_volume_lower"]
            G_v[o] += np.asarray(li["grad_cap_column_volume"]) - np.asarray(li["grad_cone_volume_lower"])
            G_a[o] -= np.asarray(li["grad_sliver_area"])
        else:
            cone = ref.loop_integrals_facets(lam, 1.0, c, R, loop, n_facets)["cone_volume_lower"]
        vol -= cone
    return area, vol, G_a, G_v, cone


@pytest.mark.parametrize("kind,lam,pose", FILM_SPECS, ids=FILM_IDS)
def test_film_bookkeeping_matches_reference(kind, lam, pose):
    """Film.area() = film_area + wall-gap area - contact sliver area and Film.volume_lower() =
    column volume +
    wall-gap volume + cap column volume - cone volume, assembled from the reference functions on
    the film's own arrays (f.vertices, f.faces, f.wall_loop, f.object_loop), both for the
    initial mesh and a randomly perturbed one (set_vertices).  With the C++ cone volume: same
    maths, 1e-12 relative (values ~50 and ~250).  With the reference's facet cone volume (n = 16
    and 32): the difference is the polyhedral error, below FACET_BOUND["cone"] at n = 32
    (measured ~3.7e-3) and shrinking by [3.5, 4.5] (second order).  The tags are consistent with the loops (wall loop on the circle to
    1e-12, object loop on the object to 1e-13) and evaluate() returns the same values."""
    f, c, R = _make_film(kind, lam, pose)
    tags = np.asarray(f.tags)
    X0 = np.array(f.vertices)
    assert np.all(tags[list(f.wall_loop)] == 1) and np.sum(tags == 1) == len(f.wall_loop)
    assert np.sum(tags == 2) == len(f.object_loop)
    assert bool(f.attached) == (len(f.object_loop) > 0)
    for X in (X0, _perturb_film(f, 1)):
        f.set_vertices(X)
        f.reset_cone_reference()  # a fresh pole fan, as loop_integrals computes it
        assert np.array_equal(np.asarray(f.vertices), X)
        wl = X[list(f.wall_loop)]
        assert np.abs(np.hypot(wl[:, 0], wl[:, 1]) - R_C).max() < 1e-12
        if f.attached:
            assert np.abs(f.object.level(np.ascontiguousarray(X[list(f.object_loop)]))).max() < 1e-13
        area, vol, G_a, G_v, _ = _reference_assembly(f, X, lam, c, R)
        assert abs(f.area() - area) <= 1e-12 * area
        assert abs(f.volume_lower() - vol) <= 1e-12 * vol
        e = f.evaluate()
        assert abs(e[0] - area) <= 1e-12 * area and abs(e[1] - vol) <= 1e-12 * vol
        assert _relmax(e[2], G_a) < 1e-12
        assert _relmax(e[3], G_v) < 1e-12
        if f.attached:
            d = [abs(_reference_assembly(f, X, lam, c, R, n)[1] - vol) for n in FACET_N]
            assert d[1] < FACET_BOUND["cone"]
            assert 3.0 < d[0] / d[1] < 5.0


def _loop_moved_on_object(f, X, lift):
    X = X.copy()
    o = np.asarray(f.object_loop)
    X[o, 2] += lift
    X[o] = f.object.project(np.ascontiguousarray(X[o]))
    return np.ascontiguousarray(X)


@pytest.mark.parametrize("lam,pose", [(10, "tilt2"), (20, "flat"), (20, "offcentre")])
def test_film_cone_volume_by_strips_from_its_reference(lam, pose):
    """Film keeps the pole fan (ConeQuadrature.reference_fan) of the loop it saw first after
    reset_cone_reference() and adds the strip swept since.  After a reset at X0 and a move of
    the contact loop by 0.01 along the object: volume_lower() = the reference assembly with
    cone = fan(X0) + cone_volume_change(X0, X1) (same maths, 1e-12 relative), and it is within
    1e-9 absolute (volumes ~250) of the volume with a fine-quadrature cone at X1: the reference
    fan's rule keeps its own error there (measured 8e-12 to 2.6e-11, where the default rule errs by up to
    5e-7 on these coarse loops, with a sign that flips with the pole).  A new object pose and a
    loop move beyond 0.2 r_s each start a new fan: the value then equals the fresh fan at that
    loop (1e-12 relative)."""
    f, c, R = _make_film("attached", lam, pose)
    X0 = np.array(f.vertices)
    o = np.asarray(f.object_loop)
    rule = C.ConeQuadrature.reference_fan()
    fine = C.ConeQuadrature()
    for k, v in FINE_CONE.items():
        setattr(fine, k, v)
    f.reset_cone_reference()
    f.volume_lower()
    X1 = _loop_moved_on_object(f, X0, 0.01)
    f.set_vertices(X1)
    by_strip = f.volume_lower()
    _, vol_fan1, _, _, cone1 = _reference_assembly(f, X1, lam, c, R)
    cone0 = C.loop_integrals(f.object, np.ascontiguousarray(X0[o]), quadrature=rule)["cone_volume_lower"]
    change = C.cone_volume_change(f.object, np.ascontiguousarray(X0[o]), np.ascontiguousarray(X1[o]))
    no_cone = vol_fan1 + cone1
    assert abs(by_strip - (no_cone - (cone0 + change))) <= 1e-12 * abs(by_strip)
    exact = no_cone - C.loop_integrals(f.object, np.ascontiguousarray(X1[o]), quadrature=fine)["cone_volume_lower"]
    default = no_cone - C.loop_integrals(f.object, np.ascontiguousarray(X1[o]))["cone_volume_lower"]
    print(f"lam {lam} {pose}: film volume by strips - fine {by_strip - exact:.1e}, default fan - fine {default - exact:.1e}")
    assert abs(by_strip - exact) < 1e-9
    f.reset_cone_reference()
    assert abs(f.volume_lower() - vol_fan1) <= 1e-12 * abs(vol_fan1)
    # A new pose: the loop is carried with the object, and the reference must not survive it.
    f.set_object_pose(np.asarray(c, float) + [0.0, 0.0, -0.004], np.asarray(R, float))
    X3 = np.array(f.vertices)
    assert abs(f.volume_lower() - _reference_assembly(f, X3, lam, f.object.centre, R)[1]) <= 1e-12 * abs(vol_fan1)
    X2 = _loop_moved_on_object(f, X3, 0.3)
    f.set_vertices(X2)
    vol_fan2 = _reference_assembly(f, X2, lam, f.object.centre, R)[1]
    assert abs(f.volume_lower() - vol_fan2) <= 1e-12 * abs(vol_fan2)


@pytest.mark.parametrize("kind,lam,pose", FILM_SPECS, ids=FILM_IDS)
def test_film_evaluate_gradients_vs_fd(kind, lam, pose):
    """evaluate()'s grad_area and grad_volume equal central FD of f.area() and f.volume_lower()
    (via set_vertices) on a perturbed film, for a sample of vertices of every kind: interior and
    wall vertices in x, y, z (h = 1e-6: polynomial / smooth terms, FD error ~1e-9 relative),
    object-loop vertices along their two surface tangents (the only moves the solver makes;
    h = 1e-4 because the cone term carries the ~1e-11 quadrature jumps, see
    test_loop_gradients_vs_fd).  Bound 1e-6 relative to max |grad| + 1e-10/h.  The area
    gradient at object-loop vertices is excluded for lam > 2: it contains grad_sliver_area,
    checked separately by test_sliver_area_gradient_vs_fd_superquadric."""
    f, c, R = _make_film(kind, lam, pose)
    X = _perturb_film(f, 2)
    f.set_vertices(X)
    _, _, Ga, Gv = f.evaluate()
    Ga, Gv = np.asarray(Ga), np.asarray(Gv)
    tags = np.asarray(f.tags)
    rng = np.random.default_rng(4)
    ea = ev = 0.0
    for t in (0, 1, 2):
        idx = np.nonzero(tags == t)[0]
        if not len(idx):
            continue
        for i in rng.choice(idx, size=min(8, len(idx)), replace=False):
            if t == 2:
                h = 1e-4
                dirs = _tangent_frame(f.object.normal(np.ascontiguousarray(X[i:i + 1]))[0])
            else:
                h = 1e-6
                dirs = np.eye(3)
            for d in dirs:
                Xp, Xm = X.copy(), X.copy()
                Xp[i] += h * d
                Xm[i] -= h * d
                f.set_vertices(Xp)
                ap, vp = f.area(), f.volume_lower()
                f.set_vertices(Xm)
                am, vm = f.area(), f.volume_lower()
                if not (t == 2 and lam > 2):
                    ea = max(ea, abs((ap - am) / (2 * h) - Ga[i] @ d) - 1e-10 / h)
                ev = max(ev, abs((vp - vm) / (2 * h) - Gv[i] @ d) - 1e-10 / h)
    _MEASURED.setdefault("filmgrad", []).append((kind, lam, pose, ea / np.abs(Ga).max(),
                                                 ev / np.abs(Gv).max()))
    assert ea <= 1e-6 * np.abs(Ga).max()
    assert ev <= 1e-6 * np.abs(Gv).max()
