"""Physics of objects beyond the paper's family (spheroids, a rounded rod), checked against facts
not from the 3D code: virtual work (the film's force and torque are -2 gamma dA/dpose at fixed
volumes) and, for a spheroid with a vertical axis on the tube's axis, the exact axisymmetric film
(an ODE shooting solution of the meridian, sqfilm.reference.axisymmetric)."""
import math

import numpy as np
import pytest

import sqfilm
from sqfilm.reference.axisymmetric import SpheroidMeridian, solve_axisymmetric


def _spheroid_axes(k):
    """Semi-axes (a, a, c) of the spheroid with c/a = k and the unit sphere's volume (a^2 c = 1)."""
    a = k ** (-1.0 / 3.0)
    return a, a, k * a


VW_CASES = {
    # c/a = 2 at equal volume, tilted 30 degrees about y (its axis leans in the x-z plane)
    "prolate_tilted": dict(axes=_spheroid_axes(2.0), lam=2, theta0=math.pi / 6),
    # c/a = 0.5 at equal volume, half a radius off the tube's axis
    "oblate_offcentre": dict(axes=_spheroid_axes(0.5), lam=2, x0=0.5),
    # lam_h = 2, lam_v = 12: a rounded cylinder of radius 0.5 and half-length 1.2, lying along x
    "rod_horizontal": dict(axes=(0.5, 0.5, 1.2), lam_h=2, lam_v=12, theta0=math.pi / 2),
}


@pytest.mark.parametrize("name", list(VW_CASES))
def test_forces_and_torques_agree_with_virtual_work(name):
    """Fn + Fp = -dA/dc and taun + taup = -dA/d(rotation) at fixed volumes (central differences of
    converged equilibria on one mesh) at z0 = 4.5 (attached): within 1 % of |F| at the default
    edge 0.08 (measured 1.2e-3 prolate, 1.4e-4 oblate, 2.3e-3 rod), and no larger than 1.2 times
    the disagreement at edge 0.16 (measured 4.7e-3, 1.2e-3, 1.1e-2): the contact-line forces
    are the derivative of the discrete energy for these shapes as for the paper's."""
    diff = {}
    for e in (0.16, 0.08):
        cfg = sqfilm.Config(edge=e, **VW_CASES[name])
        vw = sqfilm.virtual_work(cfg, centre=[cfg.x0, cfg.y0, 4.5], attached=True)
        scale = np.linalg.norm(vw.direct_force)
        diff[e] = max(np.linalg.norm(vw.force_difference), np.linalg.norm(vw.torque_difference)) / scale
    print(f"{name}: |direct - virtual work| / |F| = {diff}")
    assert diff[0.08] < 0.01
    assert diff[0.08] <= 1.2 * diff[0.16]


@pytest.mark.parametrize("k, z0", [(2.0, 4.5), (0.5, 4.8)])
def test_vertical_spheroid_converges_at_second_order_to_the_exact_film(k, z0):
    """A spheroid with c/a = k (unit sphere's volume) on the tube's axis, its axis vertical: the 3D
    film's area, dp, Fn_z and Fp_z converge to the exact axisymmetric film of the spheroid's
    meridian r = a sin t, z = z0 + c cos t at order >= 1.9 over edges 0.16 / 0.08 / 0.04 (with
    edge_far = 4 edge: self-similar refinement; measured 2.01-2.13), and at edge 0.04 the network
    force is within 1e-3 relative of the exact one (measured 6e-4 prolate, 2e-4 oblate)."""
    a, _, c = _spheroid_axes(k)
    f = solve_axisymmetric(SpheroidMeridian(a, c, z0))
    truth = dict(area=f.area, dp=f.dp, Fn_z=f.Fn_z, Fp_z=f.Fp_z)
    levels = []
    for e in (0.16, 0.08, 0.04):
        r = sqfilm.equilibrium(sqfilm.Config(axes=(a, a, c), lam=2, edge=e, edge_far=4 * e), centre=[0, 0, z0],
                               attached=True)
        assert r.converged
        levels.append(dict(area=r.area, dp=r.dp, Fn_z=r.Fn[2], Fp_z=r.Fp[2]))
    for key, exact in truth.items():
        err = [lv[key] - exact for lv in levels]
        orders = [math.log2(abs(err[i] / err[i + 1])) for i in range(2)]
        print(f"spheroid c/a = {k} {key}: errors {err}, orders {orders}")
        assert min(orders) >= 1.9, (key, orders)
    assert abs(levels[-1]["Fn_z"] - f.Fn_z) <= 1e-3 * abs(f.Fn_z)
