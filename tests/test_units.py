"""Units: every force, torque and pressure of the film scales with the tension 2γ.

The core minimises the film area (tension 2γ = 1); the Python layer reports forces in units of
γ r_s, torques in γ r_s² and the pressure jump in γ / r_s (docs/model.md, "Units"), so doubling γ
must double them exactly at every pose, while the area, the volume and the mesh do not change.
"""

import numpy as np
import pytest

import sqfilm

POSES = [
    (2, (0.0, 0.0, 4.5), (0.0, 0.0, 0.0)),
    (10, (0.4, -0.2, 5.2), (0.3, 0.2, 0.1)),
]


@pytest.mark.parametrize("lam, centre, angles", POSES)
def test_forces_torques_and_pressure_scale_with_the_tension(lam, centre, angles):
    """gamma = 1 against gamma = 0.5: the same solve, so the ratio is 2 to round-off (1e-14
    relative: the scaling is one multiplication), and area and mesh identical."""
    results = {}
    for gamma in (0.5, 1.0):
        cfg = sqfilm.Config(lam=lam, edge=0.2, gamma=gamma, phi0=angles[0], theta0=angles[1], psi0=angles[2])
        results[gamma] = sqfilm.equilibrium(cfg, centre=np.array(centre), attached=True)
    a, b = results[0.5], results[1.0]
    assert a.converged and b.converged
    assert b.area == a.area and np.array_equal(b.vertices, a.vertices)
    for name in ("Fn", "Fp", "taun", "taup"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(y - 2 * x).max() <= 1e-14 * max(1.0, np.abs(x).max()), name
    assert abs(b.dp - 2 * a.dp) <= 1e-14 * max(1.0, abs(a.dp))
    assert np.linalg.norm(a.Fn) > 0.01  # an attached film that pulls: the check is not vacuous


def test_virtual_work_carries_the_tension_too():
    """-2γ dA/dz0 and the contact-line force both double with γ, and still agree (to the
    virtual-work accuracy of a coarse mesh, 3 % of |F| at edge 0.2)."""
    out = {}
    for gamma in (0.5, 1.0):
        cfg = sqfilm.Config(lam=2, edge=0.2, gamma=gamma)
        out[gamma] = sqfilm.virtual_work(cfg, centre=np.array([0.0, 0.0, 4.5]))
    a, b = out[0.5], out[1.0]
    assert np.abs(b.force - 2 * a.force).max() <= 1e-9 * np.linalg.norm(a.force)
    assert np.abs(b.direct_force - 2 * a.direct_force).max() <= 1e-14 * np.linalg.norm(a.direct_force)
    assert np.linalg.norm(b.force_difference) <= 0.03 * np.linalg.norm(b.direct_force)


def test_a_fall_depends_on_gamma_only_through_the_mobility():
    """Weight (Bo γ V / r_s²) and film forces both scale with γ, so a fall at γ = 1 with ε/2
    moves through the same poses as at γ = 0.5 with ε: the same steps, events and centres (to
    1e-12: only round-off of the products differs)."""
    base = dict(lam=2, edge=0.2, z0=6.05, max_steps=40)
    a = sqfilm.simulate(sqfilm.Config(gamma=0.5, epsilon=0.01, **base), progress=False)
    b = sqfilm.simulate(sqfilm.Config(gamma=1.0, epsilon=0.005, **base), progress=False)
    assert a.events == b.events and len(a.rows) == len(b.rows) == 40
    assert any(kind == "attach" for kind, _ in a.events)
    ca = np.array([r["centre"] for r in a.rows])
    cb = np.array([r["centre"] for r in b.rows])
    assert np.abs(ca - cb).max() <= 1e-12
