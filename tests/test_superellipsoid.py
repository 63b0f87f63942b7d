"""The general super-ellipsoid (semi-axes a, b, c; exponents lam_h, lam_v) in the C++ core against
its numpy twin and against facts from outside the code: an independent volume quadrature, a
maximiser of v.p over the surface's parametrisation, dense surface samples, facet sums on a
triangulation, finite differences; and the paper's family through the general constructor, which
must give the paper constructor's numbers exactly."""
import math

import numpy as np
import pytest

import sqfilm
import sqfilm._core as C
import sqfilm.reference as ref
from sqfilm.reference.superquadric import (Shape, maximise_on_surface, shape_norm, superellipsoid_volume,
                                           superellipsoid_volume_slices, support_function)

# Non-integer exponents, lam_h != lam_v and a != b != c, with the named shapes of the studies.
SHAPES = {
    "ellipsoid": ((1.3, 0.8, 0.6), 2.0, 2.0),
    "prolate": ((2.0 ** (-1 / 3),) * 2 + (2.0 ** (2 / 3),), 2.0, 2.0),
    "rod": ((0.5, 0.5, 1.2), 2.0, 12.0),
    "plate": ((1.1, 0.9, 0.4), 7.3, 3.5),
    "round55": ((1.0, 1.0, 1.0), 5.5, 5.5),
    "general": ((1.2, 0.7, 0.9), 4.5, 9.2),
}
POSES = {
    "flat": (np.array([0.0, 0.0, 5.0]), np.eye(3)),
    "tilted": (np.array([0.3, -0.2, 5.0]), ref.rotation_zyx(0.3, 0.5, 0.1)),
}


def _obj(name, pose):
    axes, lh, lv = SHAPES[name]
    c, R = POSES[pose]
    return C.SuperQuadric(np.array(axes), lh, lv, c, R), Shape(axes, lh, lv), c, R


def _random_shapes(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        axes = tuple(rng.uniform(0.4, 2.0, 3))
        lh, lv = rng.uniform(2.0, 20.0, 2)
        yield Shape(axes, lh, lv), rng.normal(size=3), ref.rotation_zyx(*rng.uniform(-np.pi, np.pi, 3))


def test_level_gradient_radial_match_twin_random():
    """level, gradient, normal and project_radial of random shapes (a, b, c in [0.4, 2], real
    lam_h, lam_v in [2, 20]) equal the twin's nested norm, its chain-rule gradient and the radial
    function s / N(R^T u): the same maths in numpy, so rounding only (1e-13 on O(1) values); the
    radial points lie on the surface to 1e-14."""
    rng = np.random.default_rng(11)
    for shape, c, R in _random_shapes(12, 1):
        obj = C.SuperQuadric(np.array(shape.axes), shape.lam_h, shape.lam_v, c, R)
        assert obj.scale == pytest.approx(np.cbrt(np.prod(shape.axes)), rel=1e-15)
        X = c + rng.normal(size=(100, 3))
        assert np.abs(obj.level(X) - ref.level(X, shape, None, c, R)).max() < 1e-13
        assert np.abs(obj.gradient(X) - ref.level_gradient(X, shape, None, c, R)).max() < 1e-13
        assert np.abs(obj.normal(X) - ref.outward_normal(X, shape, None, c, R)).max() < 1e-13
        P = obj.project_radial(X)
        assert np.abs(P - ref.radial_point(shape, None, c, R, X - c)).max() < 1e-13
        assert np.abs(ref.level(P, shape, None, c, R)).max() < 1e-14


def test_hessian_and_gradient_vs_fd_random():
    """The C++ Hessian (nested chain rule, written to stay finite on the body axis) equals the
    central FD (h = 1e-6) of the twin's gradient, and the gradient the FD of the twin's level, at
    points near the surface of random shapes: FD rounding ~1e-16/1e-6, truncation h^2 times third
    derivatives (up to ~lam^2/a^3 ~ 1e3): bound 1e-6 relative to max(|H|, 1) (measured ~1e-9)."""
    rng = np.random.default_rng(12)
    h = 1e-6
    for shape, c, R in _random_shapes(8, 2):
        obj = C.SuperQuadric(np.array(shape.axes), shape.lam_h, shape.lam_v, c, R)
        pts = obj.project_radial(c + rng.normal(size=(6, 3)))
        pts = c + (pts - c) * rng.uniform(0.9, 1.1, (6, 1))
        for x in pts:
            E = np.eye(3) * h
            Hfd = np.stack([(ref.level_gradient(x + e, shape, None, c, R) - ref.level_gradient(x - e, shape, None, c, R))
                            / (2 * h) for e in E], axis=1)
            gfd = np.array([(ref.level(x + e, shape, None, c, R) - ref.level(x - e, shape, None, c, R)) / (2 * h) for e in E])
            Hc = np.asarray(obj.hessian(x))
            assert np.abs(Hc - Hfd).max() <= 1e-6 * max(np.abs(Hc).max(), 1.0)
            assert np.abs(np.asarray(obj.gradient(x[None, :]))[0] - gfd).max() <= 1e-8
            assert np.abs(Hc - Hc.T).max() <= 1e-13 * max(np.abs(Hc).max(), 1.0)


def test_hessian_on_the_body_axis_is_the_limit():
    """On the body axis (p1 = p2 = 0, where the inner norm H vanishes) the Hessian is the limit of
    the off-axis Hessians (for lam_h = 2 the surface is smooth there): an ellipsoid's pole and a
    rod's end cap (flat there: the Hessian vanishes), approached along p1 from 1e-7: 1e-5
    relative to max(|H|, 1)."""
    for axes, lh, lv in (((1.3, 0.8, 0.6), 2.0, 2.0), ((0.5, 0.5, 1.2), 2.0, 12.0)):
        obj = C.SuperQuadric(np.array(axes), lh, lv, np.zeros(3), np.eye(3))
        pole = np.array([0.0, 0.0, axes[2]])
        H0 = np.asarray(obj.hessian(pole))
        H1 = np.asarray(obj.hessian(pole + np.array([1e-7, 0.0, 0.0])))
        assert np.isfinite(H0).all()
        assert np.abs(H0 - H1).max() <= 1e-5 * max(np.abs(H1).max(), 1.0)


def test_volume_closed_form_vs_independent_quadrature():
    """SuperQuadric.volume() and the module function equal the twin's Beta-function closed form
    (1e-14) and the twin's independent slice quadrature 8 int int z(x, y) (substituted against the
    root singularities at the rim; measured <= 5e-16 relative at its defaults, bound 1e-10), for
    the named shapes and random ones; a = b = c, lam_h = lam_v = lam reduces to the paper's
    8 G(1+1/lam)^3 / G(1+3/lam) r_s^3 (1e-14)."""
    cases = [Shape(*v) for v in SHAPES.values()] + [s for s, _, _ in _random_shapes(10, 3)]
    for shape in cases:
        v = superellipsoid_volume(shape.axes, shape.lam_h, shape.lam_v)
        obj = C.SuperQuadric(np.array(shape.axes), shape.lam_h, shape.lam_v, np.zeros(3), np.eye(3))
        assert abs(obj.volume() - v) <= 1e-14 * v
        assert abs(C.superellipsoid_volume(np.array(shape.axes), shape.lam_h, shape.lam_v) - v) <= 1e-14 * v
        assert abs(superellipsoid_volume_slices(shape.axes, shape.lam_h, shape.lam_v) - v) <= 1e-10 * v
    for lam in (2, 4, 10, 20):
        v = ref.superquadric_volume(lam, 0.7)
        assert abs(superellipsoid_volume((0.7, 0.7, 0.7), lam, lam) - v) <= 1e-14 * v
    # the ellipsoid: 4/3 pi abc
    assert superellipsoid_volume((1.3, 0.8, 0.6), 2, 2) == pytest.approx(4 / 3 * np.pi * 1.3 * 0.8 * 0.6, rel=1e-14)


def test_support_function_vs_surface_maximiser():
    """support(v) equals the twin's nested dual norm (rounding, 1e-14) and the maximum of v.p over
    the surface found by the twin's grid search on the (theta, phi) parametrisation (a lower
    bound within its grid error; measured 1e-12 relative after 6 refinements, bound 1e-8
    relative): the closed form is exact for every shape, lam_h != lam_v included."""
    rng = np.random.default_rng(13)
    for shape, c, R in _random_shapes(10, 4):
        obj = C.SuperQuadric(np.array(shape.axes), shape.lam_h, shape.lam_v, c, R)
        for v in rng.normal(size=(3, 3)):
            hv = obj.support(v)
            assert abs(hv - support_function(shape, None, R, v)) <= 1e-14 * hv
            w = v @ R
            found = maximise_on_surface(shape, lambda p: (p * np.sign(w)) @ w)
            assert found <= hv * (1 + 1e-14)
            assert hv - found <= 1e-8 * hv


@pytest.mark.parametrize("pose", list(POSES))
@pytest.mark.parametrize("name", list(SHAPES))
def test_extent_vs_dense_sampling(name, pose):
    """z_min, z_max and max_radius (the wall and base gaps) bound the vertices of a dense twin
    triangulation (n = 64, on the surface) and come within its sampling error: extremes are
    stationary, so the gap is ~ kappa h^2 / 2 with h <~ 2 max(a, b, c)/64 and kappa <~ 30 on
    the rod's rim: bound 2e-2 (measured <= 4e-3)."""
    obj, shape, c, R = _obj(name, pose)
    X, _ = ref.triangulate_superquadric(shape, None, c, R, 64)
    tol = 2e-2
    assert obj.z_min() - 1e-12 <= X[:, 2].min() <= obj.z_min() + tol
    assert obj.z_max() - tol <= X[:, 2].max() <= obj.z_max() + 1e-12
    assert obj.max_radius() - tol <= np.hypot(X[:, 0], X[:, 1]).max() <= obj.max_radius() + 1e-12


@pytest.mark.parametrize("name", list(SHAPES))
def test_project_lands_on_surface(name):
    """project() puts far and near points on the surface (|phi| < 1e-13 s)."""
    obj, shape, c, R = _obj(name, "tilted")
    rng = np.random.default_rng(14)
    X = c + 1.5 * rng.normal(size=(300, 3))
    assert np.abs(obj.level(obj.project(X))).max() < 1e-13 * obj.scale
    assert np.abs(ref.level(ref.project(shape, None, c, R, X), shape, None, c, R)).max() < 1e-13 * obj.scale


@pytest.mark.parametrize("off", [0.0, -0.25])
@pytest.mark.parametrize("name", list(SHAPES))
def test_loop_integrals_vs_facet_sums_converge(name, off):
    """The C++ S_lower integrals of a plane-section loop (cone volume, vector area, moment) on the
    analytic surface equal the twin's clipped facet sums on its triangulations up to their
    O(1/n^2) polyhedral error: at n = 32 below 8e-3 (measured <= 5.3e-3), and the cone-volume and
    vector-area differences shrink by [3.5, 4.5] from n = 16 to 32 (measured 3.85-4.03: second
    order, so both converge to one integral); the moment's too when above 2e-4 at n = 16 (below,
    it is the symmetry floor).  The loop reversed gives the complement: the two cone volumes sum
    to V (1e-9; measured <= 7e-11)."""
    obj, shape, c, R = _obj(name, "tilted")
    loop = np.ascontiguousarray(C.plane_section(obj, c[2] + off, 0.1))
    li = C.loop_integrals(obj, loop)
    back = C.loop_integrals(obj, np.ascontiguousarray(loop[::-1]))["cone_volume_lower"]
    assert abs(li["cone_volume_lower"] + back - obj.volume()) < 1e-9
    d = {}
    for n in (16, 32):
        r = ref.loop_integrals_facets(shape, None, c, R, loop, n, return_info=True)
        assert r["n_fallback"] == 0
        d[n] = (abs(r["cone_volume_lower"] - li["cone_volume_lower"]),
                np.linalg.norm(r["vector_area_lower"] - np.asarray(li["vector_area_lower"])),
                np.linalg.norm(r["moment_lower"] - np.asarray(li["moment_lower"])))
    assert max(d[32]) < 8e-3
    assert 3.5 < d[16][0] / d[32][0] < 4.5
    assert 3.5 < d[16][1] / d[32][1] < 4.5
    if d[16][2] > 2e-4:
        assert 3.5 < d[16][2] / d[32][2] < 4.5


@pytest.mark.parametrize("name", list(SHAPES))
def test_network_force_and_cone_change_match_twin(name):
    """Length, network force and torque equal the twin's Gauss rules along the chords' projections
    (same maths: 1e-11 relative); cone_volume_change between a loop and the loop moved on the
    surface equals the twin's strip flux (tensor Gauss rule, 16 x 12 points: 1e-8 absolute,
    its quadrature error on strips of width 0.02) and the difference of the two fans (1e-8)."""
    obj, shape, c, R = _obj(name, "tilted")
    loop = np.ascontiguousarray(C.plane_section(obj, c[2] - 0.1, 0.05))
    li = C.loop_integrals(obj, loop)
    length = ref.arc_length(shape, None, c, R, loop)
    assert abs(li["length"] - length) <= 1e-11 * length
    Fn, taun = ref.network_force(shape, None, c, R, loop)
    scale = np.abs(Fn).max() + 1.0
    assert np.abs(np.asarray(li["network_force"]) - Fn).max() <= 1e-11 * scale
    assert np.abs(np.asarray(li["network_torque"]) - taun).max() <= 1e-11 * scale
    rng = np.random.default_rng(15)
    moved = np.ascontiguousarray(obj.project(loop + 0.02 * rng.normal(size=loop.shape)))
    dv = C.cone_volume_change(obj, loop, moved)
    assert abs(dv - ref.cone_volume_change(shape, None, c, R, loop, moved)) < 1e-8
    assert abs(dv - (C.loop_integrals(obj, moved)["cone_volume_lower"] - li["cone_volume_lower"])) < 1e-8


@pytest.mark.parametrize("name", ["rod", "plate", "general"])
def test_loop_gradients_vs_fd(name):
    """grad_cone_volume_lower and grad_sliver_area equal central FDs of the C++ values when a loop
    point moves along its surface tangents (every 7th point): h = 1e-4 for the cone volume (its
    adaptive rule jumps by ~1e-11 when a discrete choice flips), bound 1e-6 relative + 1e-10/h;
    the sliver (first order in the sag) h = 1e-6, bound 1e-3 relative (its gradient drops the
    curvature of |grad phi| along the chord; measured <= 2e-4)."""
    obj, shape, c, R = _obj(name, "tilted")
    loop = np.ascontiguousarray(C.plane_section(obj, c[2] - 0.15, 0.05))
    li = C.loop_integrals(obj, loop, gradients=True)
    Gv = np.asarray(li["grad_cone_volume_lower"])
    Gs = np.asarray(li["grad_sliver_area"])
    nrm = obj.normal(loop)

    def fd(key, i, t, h):
        Lp, Lm = loop.copy(), loop.copy()
        Lp[i] += h * t
        Lm[i] -= h * t
        return (C.loop_integrals(obj, Lp)[key] - C.loop_integrals(obj, Lm)[key]) / (2 * h)

    err_v = err_s = 0.0
    for i in range(0, len(loop), 7):
        n = nrm[i]
        t1 = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
        t1 /= np.linalg.norm(t1)
        for t in (t1, np.cross(n, t1)):
            err_v = max(err_v, abs(fd("cone_volume_lower", i, t, 1e-4) - Gv[i] @ t))
            err_s = max(err_s, abs(fd("sliver_area", i, t, 1e-6) - Gs[i] @ t))
    assert err_v <= 1e-6 * np.abs(Gv).max() + 1e-10 / 1e-4
    assert err_s <= 1e-3 * np.abs(Gs).max()


@pytest.mark.parametrize("lam", [2, 4, 10, 20])
def test_paper_family_through_the_general_constructor_is_the_paper_object(lam):
    """SuperQuadric((r, r, r), lam, lam, c, R) is the paper's SuperQuadric(lam, r, c, R): the same
    formulas, so level, gradient, Hessian, support, volume and every loop integral are equal bit
    for bit; the twin's Shape.paper(lam, r) likewise equals the twin's (lam, r) path."""
    c, R = POSES["tilted"]
    a = C.SuperQuadric(lam, 0.9, c, R)
    b = C.SuperQuadric(np.array([0.9, 0.9, 0.9]), float(lam), float(lam), c, R)
    assert b.paper_family and b.lam == lam and b.scale == 0.9
    X = c + np.random.default_rng(16).normal(size=(50, 3))
    assert np.array_equal(a.level(X), b.level(X))
    assert np.array_equal(a.gradient(X), b.gradient(X))
    assert np.array_equal(np.asarray(a.hessian(X[0])), np.asarray(b.hessian(X[0])))
    assert a.support(np.array([0.3, -0.4, 0.8])) == b.support(np.array([0.3, -0.4, 0.8]))
    assert a.volume() == b.volume() and a.z_min() == b.z_min() and a.max_radius() == b.max_radius()
    loop = np.ascontiguousarray(C.plane_section(a, c[2] - 0.2, 0.05))
    la, lb = C.loop_integrals(a, loop, gradients=True), C.loop_integrals(b, loop, gradients=True)
    for key in la:
        assert np.array_equal(np.asarray(la[key]), np.asarray(lb[key])), key
    sh = Shape.paper(lam, 0.9)
    assert sh.paper_lam == lam and sh.scale == 0.9
    assert np.array_equal(ref.level(X, sh, None, c, R), ref.level(X, lam, 0.9, c, R))
    assert np.array_equal(shape_norm(X, sh), ref.lam_norm(X, lam))


def test_bad_shapes_are_refused():
    """Semi-axes must be positive and exponents at least 2: one-line errors naming them."""
    with pytest.raises(C.CoreError, match="semi-axes"):
        C.SuperQuadric(np.array([1.0, 0.0, 1.0]), 2.0, 2.0, np.zeros(3), np.eye(3))
    with pytest.raises(C.CoreError, match="lam_h"):
        C.SuperQuadric(np.array([1.0, 1.0, 1.0]), 1.5, 2.0, np.zeros(3), np.eye(3))
    with pytest.raises(C.CoreError, match="lam_v"):
        C.SuperQuadric(np.array([1.0, 1.0, 1.0]), 2.0, float("nan"), np.zeros(3), np.eye(3))


# ------------------------------------------------------------------------ the config
def test_config_shape_defaults_are_the_paper_object():
    """Without axes, lam_h, lam_v (and so every config stored before they existed) the object is the
    paper's: the same volume, reach and z extent formulas as before, and make_object builds the
    paper's SuperQuadric(lam, r_s, ...)."""

    old = {k: v for k, v in sqfilm.Config(lam=6, r_s=0.8).to_dict().items() if k not in ("axes", "lam_h", "lam_v")}
    cfg = sqfilm.Config.from_dict(old)
    assert cfg.paper_object and cfg.shape == ((0.8, 0.8, 0.8), 6.0, 6.0)
    assert cfg.object_volume == 8.0 * math.gamma(1 + 1 / 6) ** 3 / math.gamma(1 + 3 / 6) * 0.8**3
    assert cfg.object_reach == 0.8 * 3.0 ** (0.5 - 1 / 6)
    obj = cfg.make_object(cfg.initial_centre(), cfg.initial_rotation())
    assert obj.paper_family and obj.lam == 6 and obj.r_s == 0.8
    assert cfg.object_volume == pytest.approx(obj.volume(), rel=1e-15)
    assert sqfilm.Config(axes=(1.0, 1.0, 1.0), lam_h=10, lam_v=10).paper_object


@pytest.mark.parametrize("name", ["prolate", "rod", "plate", "general"])
def test_config_uses_the_true_volume_extent_and_reach(name):
    """With axes, lam_h, lam_v the config's object volume is the core's (Beta functions, 1e-14),
    its initial z extent the core's z_min/z_max at the initial pose (1e-12), the weight and the
    free film's heights follow the true volume, and object_reach (the largest |p| on the surface,
    for the tube-fit checks) equals the twin's surface maximiser (1e-10 relative) and bounds
    every radial point of a dense sample."""

    axes, lh, lv = SHAPES[name]
    cfg = sqfilm.Config(axes=axes, lam_h=lh, lam_v=lv, theta0=0.4, phi0=0.2, z0=6.5)
    obj = cfg.make_object(cfg.initial_centre(), cfg.initial_rotation())
    assert not cfg.paper_object and not obj.paper_family
    assert cfg.object_volume == pytest.approx(obj.volume(), rel=1e-14)
    z_min, z_max = cfg.initial_z_extent()
    assert abs(z_min - obj.z_min()) < 1e-12 and abs(z_max - obj.z_max()) < 1e-12
    assert cfg.weight == pytest.approx(cfg.bond * cfg.gamma * obj.volume(), rel=1e-14)
    assert cfg.flat_height_above == pytest.approx(cfg.h / 2 - obj.volume() / (2 * np.pi * cfg.r_c**2), rel=1e-14)
    shape = Shape(axes, lh, lv)
    reach = maximise_on_surface(shape, lambda p: np.linalg.norm(p, axis=-1))
    assert cfg.object_reach == pytest.approx(reach, rel=1e-10)
    U = np.random.default_rng(17).normal(size=(20000, 3))
    P = ref.radial_point(shape, None, np.zeros(3), np.eye(3), U)
    assert np.linalg.norm(P, axis=1).max() <= cfg.object_reach * (1 + 1e-12)


def test_config_axes_from_text_toml_and_json(tmp_path):
    """--axes a,b,c text, a TOML array and the JSON of a run file all give the same tuple; a bad
    triple is one error naming axes and its range."""
    import json


    a = sqfilm.Config(axes="0.5,0.5,1.2", lam_h=2, lam_v=12)
    assert a.axes == (0.5, 0.5, 1.2)
    path = tmp_path / "c.toml"
    path.write_text(a.to_toml())
    assert sqfilm.Config.from_toml(path) == a
    assert sqfilm.Config.from_dict(json.loads(a.to_json())) == a
    with pytest.raises(ValueError, match=r"^axes must be three numbers a,b,c, each between 0.05 and 10"):
        sqfilm.Config(axes="1,2")


def test_run_file_records_the_shape(tmp_path):
    """`sqfilm run --axes a,b,c --lam-h --lam-v` writes a run file whose config holds the shape (the
    run's Config back from it) and whose derived quantities name the resolved axes and exponents
    and the true volume (the core's, 1e-14)."""
    import json
    import subprocess
    import sys

    import h5py

    from sqfilm.io.h5io import load

    args = ["--axes", "0.8,0.8,1.3", "--lam-h", "2.5", "--lam-v", "6", "--edge", "0.2", "--max-steps", "3",
            "--z0", "7.0"]
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "run", *args, "--out", "fall.h5", "--quiet"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    cfg = sqfilm.Config(axes=(0.8, 0.8, 1.3), lam_h=2.5, lam_v=6.0, edge=0.2, max_steps=3, z0=7.0)
    assert sqfilm.Config.from_dict(load(tmp_path / "fall.h5")["config"]) == cfg
    with h5py.File(tmp_path / "fall.h5", "r") as f:
        derived = json.loads(f.attrs["derived"])
    assert derived["object_axes"] == [0.8, 0.8, 1.3] and derived["object_lam_h"] == 2.5 and derived["object_lam_v"] == 6.0
    vol = C.superellipsoid_volume(np.array([0.8, 0.8, 1.3]), 2.5, 6.0)
    assert derived["object_volume"] == pytest.approx(vol, rel=1e-14)
