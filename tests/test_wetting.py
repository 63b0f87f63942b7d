"""The contact angle on the object: the wetted area |S_lower| from the contact loop (against closed
forms, symmetry, a fine object mesh and the numpy twin), the energy A - cos(theta) |S_lower| the
solver minimises (its gradient, Young's law at the converged film), the forces as -dE/dpose
(virtual work), and the 3D sphere against the exact axisymmetric film under refinement."""
import math

import numpy as np
import pytest

import sqfilm
from sqfilm import _core as C
from sqfilm.core import equilibria
from sqfilm.reference import loop as L
from sqfilm.reference import wetted_area as W
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric
from sqfilm.reference.film import film_area
from sqfilm.reference.superquadric import Shape, triangulate_superquadric

FAN = C.ConeQuadrature.reference_fan()
CENTRE = np.array([0.1, -0.2, 5.0])
TILT = C.rotation_zyx(0.3, 0.2, 0.1)


def _random_loop(lam, z, m, seed, amp=0.03, R=TILT):
    s = C.SuperQuadric(lam, 1.0, CENTRE, R)
    lp = L.horizontal_loop(lam, 1.0, CENTRE, R, z, m)
    rng = np.random.default_rng(seed)
    return s, s.project(lp + amp * rng.normal(size=lp.shape))


# ---------------------------------------------------------------- the kernel

@pytest.mark.parametrize("z", [4.15, 4.6, 5.0, 5.7])
def test_sphere_caps_are_closed_form(z):
    """Sphere, horizontal loops: S_lower is bounded by the great-circle arcs between the loop
    points, so |S_lower| = r^2 Omega_lower exactly (solid angle of the polygon, closed form) to
    1e-12 (quadrature of an analytic integrand); and with m = 400 points the polygon's cap is the
    circle's 2 pi r^2 (1 - cos alpha) to its O(m^-2) defect (<= 2e-4 relative)."""
    I = np.eye(3)
    s = C.SuperQuadric(2, 1.0, CENTRE, I)
    for m in (12, 400):
        lp = L.horizontal_loop(2, 1.0, CENTRE, I, z, m)
        exact = L.sphere_loop_integrals_exact(1.0, CENTRE, lp)["area_lower"]
        assert C.wetted_area(s, lp, FAN) == pytest.approx(exact, rel=1e-12, abs=1e-12)
    alpha = math.acos(CENTRE[2] - z)  # polar angle of the loop from the bottom pole
    assert C.wetted_area(s, lp, FAN) == pytest.approx(2 * math.pi * (1 - math.cos(alpha)), rel=2e-4)


@pytest.mark.parametrize("lam", [2, 4, 10])
def test_cube_face_cones_are_a_sixth_and_the_equator_a_half(lam):
    """By the object's symmetry under signed permutations of its body axes: the loop through the
    four corner directions (+-1, +-1, -1) of the body cube (its arcs lie in the diagonal planes,
    subdivided into 40 points per side so that the chords are short) bounds one sixth of the
    surface, the reversed loop five sixths, and the body equator p3 = 0 one half, to 1e-7 of
    the whole (the fan's quadrature; measured ~1e-9)."""
    s = C.SuperQuadric(lam, 1.0, CENTRE, TILT)
    whole = C.object_surface_area(s, FAN)
    corners = np.array([[1, 1, -1], [-1, 1, -1], [-1, -1, -1], [1, -1, -1]], float)
    dirs = []
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        for t in np.linspace(0, 1, 40, endpoint=False):
            dirs.append((1 - t) * a + t * b)  # in the plane through c, a and b
    lp = s.project_radial(CENTRE + np.array(dirs) @ TILT.T)
    assert C.wetted_area(s, lp, FAN) / whole == pytest.approx(1 / 6, abs=1e-7)
    assert C.wetted_area(s, lp[::-1].copy(), FAN) / whole == pytest.approx(5 / 6, abs=1e-7)
    phi = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    eq = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    lp = s.project_radial(CENTRE + eq @ TILT.T)
    assert C.wetted_area(s, lp, FAN) / whole == pytest.approx(0.5, abs=1e-7)


@pytest.mark.parametrize("lam", [2, 4, 10])
def test_whole_surface_against_a_fine_object_mesh(lam):
    """The whole area against the triangulated object (cube-sphere meshes n = 100, 200, second
    order, Richardson-extrapolated): within 2e-6 relative (the extrapolation's remainder); the
    sphere is 4 pi to 1e-13."""
    s = C.SuperQuadric(lam, 1.0, CENTRE, TILT)
    A = C.object_surface_area(s, FAN)
    if lam == 2:
        assert A == pytest.approx(4 * math.pi, rel=1e-13)
    a1, a2 = (film_area(*triangulate_superquadric(lam, 1.0, CENTRE, TILT, n)) for n in (100, 200))
    assert A == pytest.approx(a2 + (a2 - a1) / 3, rel=2e-6)


@pytest.mark.parametrize("lam", [2, 4, 10])
@pytest.mark.parametrize("z", [4.4, 5.5])
def test_wetted_area_against_clipped_object_mesh(lam, z):
    """|S_lower| of a random loop against the facet sums of the object's mesh clipped by the
    loop's arc planes (reference.loop, an independent construction), Richardson over n = 60,
    120: within 3e-5 of the whole surface (the facet clipping's remainder at the loop)."""
    s, lp = _random_loop(lam, z, 40, seed=int(10 * z) + lam)
    a1, a2 = (L.loop_integrals_facets(lam, 1.0, CENTRE, TILT, lp, n)["area_lower"] for n in (60, 120))
    whole = C.object_surface_area(s, FAN)
    assert abs(C.wetted_area(s, lp, FAN) - (a2 + (a2 - a1) / 3)) < 3e-5 * whole


@pytest.mark.parametrize("lam", [2, 4, 10])
@pytest.mark.parametrize("z", [4.4, 5.5])
def test_kernel_matches_the_numpy_twin(lam, z):
    """C++ against reference.wetted_area on random loops (40 points, jittered off a horizontal
    cut of a tilted object): area to 1e-8 relative (two different quadratures of the same fan:
    graded panels and uniform ones), whole area to 1e-9, gradient and conormal integrals to 1e-12
    (the same formulas at the same points)."""
    s, lp = _random_loop(lam, z, 40, seed=int(10 * z) + lam)
    whole = W.object_surface_area(lam, 1.0, TILT)
    assert C.object_surface_area(s, FAN) == pytest.approx(whole, rel=1e-9)
    assert C.wetted_area(s, lp, FAN) == pytest.approx(W.wetted_area(lam, 1.0, CENTRE, TILT, lp, surface_area=whole),
                                                      rel=1e-8)
    assert np.abs(C.wetted_area_gradient(s, lp) - W.wetted_area_gradient(lam, 1.0, CENTRE, TILT, lp)).max() < 1e-12
    f, t = C.surface_conormal(s, lp)
    fr, tr = W.surface_conormal(lam, 1.0, CENTRE, TILT, lp)
    assert np.abs(f - fr).max() < 1e-12 and np.abs(t - tr).max() < 1e-12


SPHEROID = Shape((0.6, 0.6, 1.2), 2.0, 2.0)
ROD = Shape((0.5, 0.5, 1.3), 2.0, 12.0)
ODD = Shape((0.7, 0.5, 0.9), 3.0, 7.5)


@pytest.mark.parametrize("shape, z", [(SPHEROID, 5.3), (ROD, 5.6), (ROD, 4.2), (ODD, 5.2)])
def test_super_ellipsoid_kernel_matches_the_numpy_twin(shape, z):
    """C++ against reference.wetted_area on super-ellipsoids (a prolate spheroid, a lam_h = 2,
    lam_v = 12 rod cut through its flat top and its rounded side, and lam_h = 3, lam_v = 7.5 with
    three unequal axes, whose coordinate planes are breaks too) on random loops: the whole area to
    1e-9 relative and |S_lower| to 1e-9 of it.  The twin's uniform panels are not split where the
    rod's density changes fast (its rim), so they agree with the graded, split C++ rule only if
    both are converged: the twin moves by < 1e-15 from 24 to 48 panels, and the two differ by
    < 1e-10 where they were measured."""
    s = C.SuperQuadric(np.array(shape.axes), shape.lam_h, shape.lam_v, CENTRE, TILT)
    lp = L.horizontal_loop(shape, None, CENTRE, TILT, z, 40)
    lp = s.project(lp + 0.03 * np.random.default_rng(int(10 * z)).normal(size=lp.shape))
    whole = C.object_surface_area(s, FAN)
    assert whole == pytest.approx(W.object_surface_area(shape, None, TILT), rel=1e-9)
    ref = W.wetted_area(shape, None, CENTRE, TILT, lp, panels=12, surface_area=whole)
    assert abs(C.wetted_area(s, lp, FAN) - ref) < 1e-9 * whole
    assert np.abs(C.wetted_area_gradient(s, lp) - W.wetted_area_gradient(shape, None, CENTRE, TILT, lp)).max() < 1e-12


@pytest.mark.parametrize("a, c", [(0.6, 1.2), (0.5, 2.0), (1.0, 1.3)])
def test_prolate_spheroid_area_is_closed_form(a, c):
    """The whole surface of a tilted prolate spheroid is 2 pi a^2 (1 + c/(a e) asin e),
    e^2 = 1 - a^2/c^2, to 1e-12 relative: the density of an ellipsoid is smooth (analytic away
    from the centre), so the graded Gauss rule is exact to round-off (measured 4e-15 at c/a = 2);
    1e-12 leaves room for the sums of 48 triangles' fluxes."""
    s = C.SuperQuadric(np.array([a, a, c]), 2.0, 2.0, CENTRE, TILT)
    e = math.sqrt(1.0 - a * a / (c * c))
    exact = 2.0 * math.pi * a * a * (1.0 + c / (a * e) * math.asin(e))
    assert C.object_surface_area(s, FAN) == pytest.approx(exact, rel=1e-12)


def test_density_is_the_area_element_over_the_solid_angle():
    """g(y) = |grad F| F^-3 is homogeneous of degree -3 and, for the sphere of radius r, r^2 /
    |y|^3 (dA = r^2 dOmega); C++ and twin agree to 1e-14 relative."""
    rng = np.random.default_rng(5)
    Y = rng.normal(size=(50, 3))
    s = C.SuperQuadric(2, 1.7, CENTRE, TILT)
    assert np.allclose(C.wetted_area_density(s, Y), 1.7 ** 2 / np.linalg.norm(Y, axis=1) ** 3, rtol=1e-14)
    s = C.SuperQuadric(10, 1.3, CENTRE, TILT)
    g = C.wetted_area_density(s, Y)
    assert np.allclose(C.wetted_area_density(s, 2.5 * Y), g / 2.5 ** 3, rtol=1e-13)
    assert np.allclose(g, W.wetted_area_density(10, 1.3, TILT, Y), rtol=1e-13)


@pytest.mark.parametrize("lam", [2, 10])
def test_gradient_is_the_derivative_of_the_area(lam):
    """The chord-integral gradient against central differences of the fan (h = 1e-6): 1e-8
    absolute for the sphere, 1e-6 for lam = 10 (the fan's quadrature error varies with the loop
    at that level); the loop on both sides of the equator (pole down and up)."""
    for z in (4.6, 5.4):
        s, lp = _random_loop(lam, z, 30, seed=7)
        G = C.wetted_area_gradient(s, lp)
        h = 1e-6
        Gf = np.zeros_like(G)
        for i in range(len(lp)):
            for k in range(3):
                P, M = lp.copy(), lp.copy()
                P[i, k] += h
                M[i, k] -= h
                Gf[i, k] = (C.wetted_area(s, P, FAN) - C.wetted_area(s, M, FAN)) / (2 * h)
        assert np.abs(G - Gf).max() < (1e-8 if lam == 2 else 1e-6)


@pytest.mark.parametrize("lam", [2, 10, 20])
def test_strip_change_is_the_difference_of_two_fans(lam):
    """wetted_area_change (the strip between two loops of one length) against two fresh fans:
    1e-12 for the sphere, 5e-9 for lam = 10, 20 (the fans' own quadrature error)."""
    s, lp = _random_loop(lam, 4.6, 150, seed=2, amp=0.0)
    rng = np.random.default_rng(2)
    lp2 = s.project(lp + 0.01 * rng.normal(size=lp.shape))
    d = C.wetted_area_change(s, lp, lp2, FAN)
    assert d == pytest.approx(C.wetted_area(s, lp2, FAN) - C.wetted_area(s, lp, FAN), abs=1e-12 if lam == 2 else 5e-9)


# ---------------------------------------------------------------- the energy in the film

def _attached(lam, theta, z0=4.5, edge=0.16, **kw):
    cfg = sqfilm.Config(lam=lam, edge=edge, contact_angle=theta, **kw)
    obj = equilibria.make_object(cfg, [0, 0, z0], cfg.initial_rotation())
    film, rep = equilibria.build_film(cfg, obj, attached=True)
    assert rep.converged
    return cfg, film


def test_right_angle_adds_nothing():
    """At pi/2 the wetting term is not evaluated: a film set to 60 degrees and back has the
    energy and gradient it had, bit for bit (the default model is untouched)."""
    _, film = _attached(10, math.pi / 2)
    a0, _, g0, _ = film.evaluate()
    film.contact_angle = math.radians(60)
    a1, _, _, _ = film.evaluate()
    film.contact_angle = math.pi / 2
    a2, _, g2, _ = film.evaluate()
    assert a1 != a0 and a2 == a0 and np.array_equal(g2, g0)


def test_energy_gradient_includes_the_wetted_area():
    """Film at 60 degrees, lam = 10: the contact vertices' energy gradient against central
    differences of the energy along random moves on the object (h = 1e-6, projected back):
    to 1e-5 relative to the gradient's size (the sliver and fan quadratures vary at ~1e-9)."""
    _, film = _attached(10, math.radians(60))
    X0 = film.vertices
    loop = np.array(film.object_loop)
    a0, _, G, _ = film.evaluate()
    rng = np.random.default_rng(3)
    obj = film.object
    for v in rng.choice(loop, 5, replace=False):
        n = obj.normal(X0[v:v + 1])[0]
        d = rng.normal(size=3)
        d -= d.dot(n) * n
        d /= np.linalg.norm(d)
        vals = []
        for sgn in (1, -1):
            X = X0.copy()
            X[v] = obj.project((X0[v] + sgn * 1e-6 * d)[None, :])[0]
            film.set_vertices(X)
            vals.append(film.evaluate()[0])
        film.set_vertices(X0)
        fd = (vals[0] - vals[1]) / 2e-6
        assert fd == pytest.approx(G[v] @ d, abs=1e-5 * np.linalg.norm(G[v]) + 1e-9)


def _contact_angle_of_mesh(film):
    """The mean angle between the film's conormal at the contact line (from its boundary
    triangles, into the film) and the object's surface going down (-mu): a one-sided secant
    estimate, O(edge) off the tangent where the film curves."""
    X, F = film.vertices, film.faces
    on = np.zeros(len(X), bool)
    on[film.object_loop] = True
    angles = []
    for f in F:
        if on[f].sum() != 2:
            continue
        i = int(np.where(~on[f])[0][0])
        a, b = f[(i + 1) % 3], f[(i + 2) % 3]
        e = X[b] - X[a]
        e /= np.linalg.norm(e)
        mid = 0.5 * (X[a] + X[b])
        nu = X[f[i]] - mid
        nu -= nu.dot(e) * e
        nu /= np.linalg.norm(nu)
        n = film.object.normal(mid[None, :])[0]
        # The face runs its boundary edge against the loop's order (counter-clockwise seen from
        # above): e = -t, and -mu = -n x t = n x e.
        down = np.cross(n, e)
        down /= np.linalg.norm(down)
        angles.append(math.degrees(math.acos(np.clip(nu @ down, -1, 1))))
    return float(np.mean(angles))


@pytest.mark.parametrize("theta_deg", [60, 90, 120])
def test_converged_film_meets_the_object_at_young_angle(theta_deg):
    """Sphere at z0 = 4.5: the angle the converged mesh makes with the object at the contact
    line (_contact_angle_of_mesh, first order in the edge) at edges 0.08 and 0.04, extrapolated
    linearly to edge 0, is theta to 0.3 degrees (measured at 0.08: 59.9 / 89.1 / 118.4)."""
    m = [_contact_angle_of_mesh(_attached(2, math.radians(theta_deg), edge=e)[1]) for e in (0.08, 0.04)]
    extrapolated = 2 * m[1] - m[0]
    print(f"theta {theta_deg}: measured {m}, extrapolated {extrapolated:.3f}")
    assert extrapolated == pytest.approx(theta_deg, abs=0.3)


# ---------------------------------------------------------------- forces

VIRTUAL_WORK = [(2, 60, 4.5, 0.0), (2, 120, 4.5, 0.0), (2, 120, 5.6, 0.0), (10, 70, 4.5, 0.0), (10, 70, 5.6, 0.0),
                (10, 70, 4.5, 0.2 * math.pi)]


@pytest.mark.parametrize("lam, theta_deg, z0, phi0", VIRTUAL_WORK)
def test_forces_and_torques_agree_with_virtual_work(lam, theta_deg, z0, phi0):
    """Fn + Fp (Young's line force sin(theta) n - cos(theta) mu and the pressure) against
    -dE/dpose, E = A - cos(theta) |S_lower| of converged films (central differences, fixed
    volumes, one mesh), at the default edge: within 1 % of |F| (measured 4e-5 to 7e-3; the
    sphere at 60 degrees is the hardest, its force nearly cancels to 0.1)."""
    cfg = sqfilm.Config(lam=lam, phi0=phi0, contact_angle=f"{theta_deg}deg")
    vw = sqfilm.virtual_work(cfg, centre=[0, 0, z0], attached=True)
    scale = np.linalg.norm(vw.direct_force)
    diff = max(np.linalg.norm(vw.force_difference), np.linalg.norm(vw.torque_difference)) / scale
    print(f"lam={lam} theta={theta_deg} z0={z0} phi0={phi0:.3f}: F={vw.direct_force}, |direct - vw|/|F| = {diff:.2e}")
    assert diff < 0.01


@pytest.mark.parametrize("shape", [dict(axes=(0.6, 0.6, 1.2), theta0=0.5, contact_angle="120deg"),
                                   dict(axes=(0.5, 0.5, 1.0), lam_h=2.0, lam_v=12.0, phi0=0.4, contact_angle="60deg")])
def test_super_ellipsoid_forces_agree_with_virtual_work(shape):
    """As above for a tilted prolate spheroid at 120 degrees and a tilted lam_h = 2, lam_v = 12 rod
    at 60 degrees (the wetted area's fan on the general object enters E and its derivatives):
    within 1 % of |F| (measured 2.6e-3 for both)."""
    cfg = sqfilm.Config(lam=2, **shape)
    vw = sqfilm.virtual_work(cfg, centre=[0, 0, 4.6], attached=True)
    scale = np.linalg.norm(vw.direct_force)
    assert max(np.linalg.norm(vw.force_difference), np.linalg.norm(vw.torque_difference)) / scale < 0.01


@pytest.mark.parametrize("theta_deg", [60, 120])
def test_sphere_converges_to_the_axisymmetric_film(theta_deg):
    """Centred sphere at z0 = 4.5 against the exact axisymmetric film at the same contact angle
    (the meridian ODE with Young's condition), edges 0.08 / 0.04 / 0.02: the errors of dp, Fn_z
    and Fp_z fall at order >= 1.8 at both halvings (measured 2.0) and are below 2e-3 of the
    exact network force at 0.02."""
    f = solve_axisymmetric(SphereMeridian(1.0, 4.5), contact_angle=math.radians(theta_deg))
    exact = dict(dp=f.dp, Fn_z=f.Fn_z, Fp_z=f.Fp_z)
    err = {k: [] for k in exact}
    for e in (0.08, 0.04, 0.02):
        r = sqfilm.equilibrium(sqfilm.Config(lam=2, edge=e, edge_far=4 * e, contact_angle=f"{theta_deg}deg"),
                               centre=[0, 0, 4.5], attached=True)
        assert r.converged
        got = dict(dp=r.dp, Fn_z=r.Fn[2], Fp_z=r.Fp[2])
        for k in exact:
            err[k].append(got[k] - exact[k])
    for k, v in err.items():
        orders = [math.log2(abs(v[i] / v[i + 1])) for i in range(2)]
        print(f"theta {theta_deg} {k}: errors {v}, orders {orders}")
        assert min(orders) >= 1.8, (k, orders)
    assert abs(err["Fn_z"][-1]) < 2e-3 * abs(f.Fn_z)


def test_correction_is_refused_away_from_a_right_angle():
    """The consistency correction assumes the film meets the object at 90 degrees: a config
    asking for both is an error naming the two fields, and the core refuses such a film."""
    with pytest.raises(ValueError, match="correction is only for contact_angle = pi/2"):
        sqfilm.Config(correction=True, contact_angle="60deg")
    _, film = _attached(2, math.radians(60))
    with pytest.raises(RuntimeError, match="contact_angle = pi/2"):
        C.consistency_correction(film)


def test_contact_angle_range_is_checked():
    """Outside (0, pi) the core refuses the angle with a message naming it."""
    _, film = _attached(2, math.pi / 2)
    for bad in (0.0, math.pi, -1.0, float("nan")):
        with pytest.raises(RuntimeError, match="contact_angle must be in"):
            film.contact_angle = bad


def test_cli_takes_the_contact_angle_in_degrees_or_radians(tmp_path):
    """`sqfilm equilibrium --contact-angle 60deg` and `--contact-angle 0.3333333333333333pi` give the
    same forces as the Python API at 60 degrees (sphere, z0 = 4.5, edge 0.16), to 1e-12; the run's
    config records the angle in radians; an old config without it is at pi/2."""
    import json
    import subprocess
    import sys

    want = sqfilm.equilibrium(sqfilm.Config(lam=2, edge=0.16, contact_angle=math.pi / 3), centre=[0, 0, 4.5],
                              attached=True)
    for text in ("60deg", "0.3333333333333333pi"):
        proc = subprocess.run([sys.executable, "-m", "sqfilm", "equilibrium", "--lam", "2", "--z0", "4.5", "--edge",
                               "0.16", "--contact-angle", text, "--json"],
                              capture_output=True, text=True, cwd=tmp_path, timeout=300)
        assert proc.returncode == 0, proc.stderr
        out = json.loads(proc.stdout)
        assert np.allclose(out["Fn"], want.Fn, rtol=0, atol=1e-12), text
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "equilibrium", "--contact-angle", "200deg"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 2 and "contact_angle must be an angle between 1deg and 179deg" in proc.stderr
    assert sqfilm.Config.from_dict({"lam": 2}).contact_angle == math.pi / 2


def test_a_resumed_fall_at_another_angle_repeats_the_run(tmp_path):
    """Sphere at 60 degrees, edge 0.16, twice the paper's step: a fall stopped at step 70 (attached
    since step ~20) and resumed to step 120 repeats the uninterrupted 120 steps to 1e-12 (the
    wetted area's reference is a fresh fan at each pose's start loop, a function of the film
    alone, so the checkpoint needs nothing more; measured bit for bit)."""
    from sqfilm.engine.fall import resume, simulate
    from sqfilm.io.h5io import load

    cfg = sqfilm.Config(lam=2, edge=0.16, epsilon=0.0025641, contact_angle="60deg")
    simulate(cfg.replace(max_steps=120), out=tmp_path / "whole.h5", progress=False)
    simulate(cfg.replace(max_steps=70), out=tmp_path / "part.h5", progress=False)
    resume(tmp_path / "part.h5", progress=False, max_steps=120)
    a, b = load(tmp_path / "part.h5"), load(tmp_path / "whole.h5")
    assert a["events"] == b["events"] and b["events"] and b["events"][0][1] < 60, b["events"]
    for name in ("centre", "R", "Fn", "Fp", "area", "dp", "volume_lower"):
        assert np.abs(a["trajectory"][name] - b["trajectory"][name]).max() <= 1e-12, name
