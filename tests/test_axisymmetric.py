"""The exact axisymmetric film (sqfilm.reference.axisymmetric) against facts it is not built from.

The solver integrates the constant-mean-curvature meridian with a fixed-step RK4 and matches the
wall and volume conditions by Newton; these tests check closed forms, identities of the
variational problem (dA/dV = dp, virtual work) and its own convergence in the step count.
"""
import math

import numpy as np
import pytest

from sqfilm.reference.axisymmetric import (Meridian, SphereMeridian, SpheroidMeridian, solve_axisymmetric,
                                           track_axisymmetric, volume_target)

R_C, H = 4.0, 10.0


def test_sphere_at_mid_height_is_the_flat_annulus():
    """By symmetry the film is the plane z = 5 with dp = 0 and no force: area pi (r_c^2 - r_s^2)."""
    f = solve_axisymmetric(SphereMeridian(1.0, 5.0))
    assert abs(f.dp) < 1e-12
    assert np.abs(f.z - 5.0).max() < 1e-12
    assert f.area == pytest.approx(math.pi * (R_C ** 2 - 1.0), abs=1e-11)
    assert abs(f.Fn_z) < 1e-12 and abs(f.Fp_z) < 1e-12


def test_convergence_in_the_step_count_is_fourth_order():
    """RK4: halving the step divides the error by ~16 (measured 15.6-16.4); the default 4096 steps
    are within 1e-12 of a 16384-step solution in area, dp and forces."""
    obj = SphereMeridian(1.0, 4.5)
    fine = solve_axisymmetric(obj, steps=16384)
    errs = [abs(solve_axisymmetric(obj, steps=n).Fn_z - fine.Fn_z) for n in (64, 128, 256)]
    for a, b in zip(errs, errs[1:]):
        assert 12 < a / b < 20
    d = solve_axisymmetric(obj)
    for k in ("area", "dp", "Fn_z", "Fp_z"):
        assert abs(getattr(d, k) - getattr(fine, k)) < 1e-12, k


def test_volume_by_the_divergence_theorem():
    """V_lower from int z n_z dA over the film and the object below the contact parallel (not the
    Green's-theorem formula the solver uses) equals V_t: Simpson's rule on the meridian nodes,
    error ~ ds^4 ~ 1e-12."""
    for zc in (4.5, 5.6):
        obj = SphereMeridian(1.0, zc)
        f = solve_axisymmetric(obj)
        ds = f.length / f.steps
        integrand = 2 * math.pi * f.r * f.z * np.cos(f.psi)  # z n_z dA / ds, n upward
        w = np.ones(f.steps + 1)
        w[1:-1:2], w[2:-1:2] = 4, 2
        film = ds / 3 * (w * integrand).sum()
        # object below the contact parallel, outward normal (sin t, cos t): int z n_z dA
        t = np.linspace(f.t_contact, math.pi, 20001)
        g = 2 * math.pi * np.sin(t) * (zc + np.cos(t)) * np.cos(t)
        wt = np.ones_like(t)
        wt[1:-1:2], wt[2:-1:2] = 4, 2
        obj_part = (t[1] - t[0]) / 3 * (wt * g).sum()
        assert film - obj_part == pytest.approx(volume_target(R_C, H, 4 * math.pi / 3), abs=1e-9)


@pytest.mark.parametrize("zc", [4.5, 5.6])
def test_pressure_jump_is_the_derivative_of_the_area_with_volume(zc):
    """dA/dV_t = dp: the multiplier identity of the constrained minimum (the ODE uses dp only as a
    curvature), by central differences with dV = 1e-3 (error ~ dV^2 A''' ~ 1e-9)."""
    obj = SphereMeridian(1.0, zc)
    Vt = volume_target(R_C, H, obj.volume())
    f = solve_axisymmetric(obj)
    fp = solve_axisymmetric(obj, V_t=Vt + 1e-3)
    fm = solve_axisymmetric(obj, V_t=Vt - 1e-3)
    assert (fp.area - fm.area) / 2e-3 == pytest.approx(f.dp, abs=1e-8)


def _dA_dz0(zc, guess=None):
    """-dA/dz0 by central differences at dz = 1e-3 and 5e-4, Richardson-combined: the O(dz^2)
    error (measured 4.6e-7 at 1e-3) drops to O(dz^4), below 1e-9."""
    def d(h):
        fp = solve_axisymmetric(SphereMeridian(1.0, zc + h), guess=guess)
        fm = solve_axisymmetric(SphereMeridian(1.0, zc - h), guess=guess)
        return -(fp.area - fm.area) / (2 * h)
    return (4 * d(5e-4) - d(1e-3)) / 3


@pytest.mark.parametrize("zc", [4.5, 5.6])
def test_virtual_work(zc):
    """F_z = Fn_z + Fp_z = -dA/dz0 at fixed volumes (forces from the contact parallel and dp,
    derivative from areas alone)."""
    f = solve_axisymmetric(SphereMeridian(1.0, zc))
    assert _dA_dz0(zc) == pytest.approx(f.F_z, abs=1e-8)


def test_contact_angle_is_the_young_condition_of_the_wetting_energy():
    """With the contact angle theta (measured in the lower bubble), the solution is stationary for
    E = A_film - cos(theta) A_object_lower, so dE/dV_t = dp (central differences, dV = 1e-3)."""
    theta = 1.2
    obj = SphereMeridian(1.0, 4.7)
    Vt = volume_target(R_C, H, obj.volume())

    def energy(V):
        f = solve_axisymmetric(obj, V_t=V, contact_angle=theta)
        return f.area - math.cos(theta) * obj.area_below(f.t_contact), f

    _, f = energy(Vt)
    Ep, _ = energy(Vt + 1e-3)
    Em, _ = energy(Vt - 1e-3)
    assert (Ep - Em) / 2e-3 == pytest.approx(f.dp, abs=1e-8)
    # and the film really leaves at theta to the object's downward meridian tangent
    tr, tz = obj.down_tangent(f.t_contact)
    assert math.acos(tr * math.cos(f.psi[0]) + tz * math.sin(f.psi[0])) == pytest.approx(theta, abs=1e-12)


def test_spheroid_and_generic_meridian():
    """A spheroid with a = b is the sphere; the base class's quadrature of the volume below a
    parallel matches the spheroid's closed form (96 Gauss points: 1e-14)."""
    s = solve_axisymmetric(SphereMeridian(1.0, 4.5))
    p = solve_axisymmetric(SpheroidMeridian(1.0, 1.0, 4.5))
    assert p.Fn_z == pytest.approx(s.Fn_z, abs=1e-14)

    class Generic(Meridian):
        def point(self, t):
            return 0.8 * np.sin(t), 5.2 + 1.3 * np.cos(t)

        def derivative(self, t):
            return 0.8 * np.cos(t), -1.3 * np.sin(t)

    g, c = Generic(), SpheroidMeridian(0.8, 1.3, 5.2)
    for t in (0.0, 0.4, 1.5, 2.9):
        assert g.volume_below(t) == pytest.approx(c.volume_below(t), abs=1e-13)
    a = solve_axisymmetric(g)
    b = solve_axisymmetric(c)
    assert a.area == pytest.approx(b.area, abs=1e-11)


def test_metastable_state_by_tracking():
    """Below the rest plane (z0 = 3.8, the sphere's top at 4.8) the attached state a descent
    follows is reached by continuation (contact radius 0.73; a cold start from the rest plane
    finds the small-neck saddle state, contact radius 0.06); it still satisfies virtual work."""
    zs = np.arange(4.5, 3.79, -0.1)
    f = track_axisymmetric([SphereMeridian(1.0, z) for z in zs])[-1]
    assert f.r_contact > 0.5 and solve_axisymmetric(SphereMeridian(1.0, zs[-1])).r_contact < 0.1
    assert _dA_dz0(zs[-1], guess=(f.t_contact, f.dp, f.length)) == pytest.approx(f.F_z, abs=1e-8)


def test_bad_input():
    with pytest.raises(ValueError, match="contact_angle"):
        solve_axisymmetric(SphereMeridian(), contact_angle=0.0)
    with pytest.raises(ValueError, match="steps"):
        solve_axisymmetric(SphereMeridian(), steps=3)
    with pytest.raises(ValueError, match="semi-axes"):
        SpheroidMeridian(a=-1.0)
