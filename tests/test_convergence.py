"""Second-order convergence of the piecewise-linear film under self-similar refinement.

The sizing field is edge (1 + d / grading) up to edge_far: with the grading a fixed length and
edge_far = 4 edge, halving the edge halves every target length, so the discretisation error of
area, dp and the forces should fall by 4 per halving.  The sphere is measured against the exact
axisymmetric film (sqfilm.reference.axisymmetric), the other cases by successive differences.
The consistency correction is off here: this is the discretisation's own order.
"""
import math

import numpy as np
import pytest

import sqfilm
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric


def _levels(lam, centre, edges):
    out = []
    for e in edges:
        r = sqfilm.equilibrium(sqfilm.Config(lam=lam, edge=e, edge_far=4 * e), centre=centre, attached=True)
        assert r.converged
        out.append(dict(area=r.area, dp=r.dp, Fn_x=r.Fn[0], Fn_z=r.Fn[2], Fp_z=r.Fp[2], faces=r.n_faces))
    return out


def _observed_orders(v):
    d = np.diff(v)
    return [math.log2(abs(d[i] / d[i + 1])) for i in range(len(d) - 1)]


def test_sphere_converges_at_second_order_to_the_exact_film():
    """Centred sphere at z0 = 4.5, edges 0.08 / 0.04 / 0.02 (2.3k / 9.6k / 40k faces): the errors
    against the exact film of area, dp, Fn_z and Fp_z fall at order >= 1.9 at both halvings
    (measured 2.09-2.10 and 2.06; with the edge growing by a fixed slope instead of a fixed
    length the same study measured 1.6, docs/validation.md section 3)."""
    f = solve_axisymmetric(SphereMeridian(1.0, 4.5))
    truth = dict(area=f.area, dp=f.dp, Fn_z=f.Fn_z, Fp_z=f.Fp_z)
    levels = _levels(2, [0, 0, 4.5], (0.08, 0.04, 0.02))
    for k, exact in truth.items():
        err = [lv[k] - exact for lv in levels]
        orders = [math.log2(abs(err[i] / err[i + 1])) for i in range(2)]
        print(f"sphere {k}: errors {err}, orders {orders}")
        assert min(orders) >= 1.9, (k, orders)


def test_cube_on_its_rounded_edges_converges_at_second_order():
    """Flat lam = 10 cube at z0 = 4.0, the contact line on the rounded top edges (the normal
    turning by ~3 per unit length across it), edges 0.16 / 0.08 / 0.04: the observed order of
    area, dp, Fn_z and Fp_z from successive differences is >= 1.9."""
    levels = _levels(10, [0, 0, 4.0], (0.16, 0.08, 0.04))
    for k in ("area", "dp", "Fn_z", "Fp_z"):
        p = _observed_orders([lv[k] for lv in levels])[0]
        print(f"cube z0 = 4.0 {k}: observed order {p:.2f}")
        assert p >= 1.9, (k, p)


def test_cube_on_its_faces_converges():
    """Flat lam = 10 cube at z0 = 4.5, the contact line on the flat vertical faces: Fn_z and area
    converge at order >= 1.9 (measured 2.07 and 4.75 at 0.16 / 0.08 / 0.04); dp is 6.6e-4 there
    and already within 2e-7 of its finest value at edge 0.16, so its differences (1e-7, sign
    changing) are at the mesh's noise floor and bounded instead of ordered."""
    levels = _levels(10, [0, 0, 4.5], (0.16, 0.08, 0.04))
    for k in ("area", "Fn_z"):
        p = _observed_orders([lv[k] for lv in levels])[0]
        print(f"cube z0 = 4.5 {k}: observed order {p:.2f}")
        assert p >= 1.9, (k, p)
    assert max(abs(lv["dp"] - levels[-1]["dp"]) for lv in levels) < 1e-6


def test_off_centre_sphere_converges_at_second_order():
    """Sphere at (1, 0, 4.5), the fine triple of edges 0.08 / 0.04 / 0.02 (2.4k / 9.7k / 39k
    faces) as for the centred sphere: observed order >= 1.9 for area, dp, the lateral and vertical
    network force and the pressure force (measured 2.03-2.10). The small lateral force Fn_x is
    still pre-asymptotic from edge 0.16 (order 1.83 on 0.16 / 0.08 / 0.04, the others 2.06-2.08)."""
    levels = _levels(2, [1.0, 0, 4.5], (0.08, 0.04, 0.02))
    for k in ("area", "dp", "Fn_x", "Fn_z", "Fp_z"):
        p = _observed_orders([lv[k] for lv in levels])[0]
        print(f"off-centre sphere {k}: observed order {p:.2f}")
        assert p >= 1.9, (k, p)
