"""Forces and torques of the film on the object, checked by symmetry, by virtual work
(-dA/dpose at fixed volumes, an estimate that never looks at the contact line), by the paper's
observation on the pressure force, and by convergence under refinement."""

import math

import numpy as np
import pytest

import sqfilm

ROTATED_THETA = -math.atan(1 / math.sqrt(2))  # with phi0 = pi/4: all alpha = arccos(1/sqrt(3))
SYMMETRIC = {
    "sphere": dict(lam=2),
    "flat": dict(lam=10),
    "diagonal": dict(lam=10, phi0=math.pi / 4),
    "rotated": dict(lam=10, phi0=math.pi / 4, theta0=ROTATED_THETA),
}


def _asymmetry(res):
    """Largest horizontal force and torque component, relative to |Fn_z| (torque per r_s = 1)."""
    F, T = res.Fn + res.Fp, res.taun + res.taup
    return max(np.abs(F[:2]).max(), np.abs(T).max()) / abs(res.Fn[2])


def test_rotated_orientation_has_equal_angles():
    cfg = sqfilm.Config(**SYMMETRIC["rotated"])
    alpha = np.arccos(cfg.initial_rotation()[2])
    assert np.allclose(alpha, math.acos(1 / math.sqrt(3)), atol=1e-12)


def test_symmetric_poses_feel_no_horizontal_force_or_torque():
    """Centred sphere and flat, diagonal, rotated lam = 10 cubes at z0 = 5.6 and 4.5: the film is
    symmetric about the axis, so horizontal forces and all torques vanish but for the mesh's lack
    of symmetry: <= 1e-3 |Fn_z| at the default edge (measured <= 1e-3, docs/validation.md), and the
    worst case over the set shrinks from edge 0.16 to 0.08. The flat cube at 4.5 is the exception
    for the relative bound: its contact line sits on the vertical faces, where Fn_z nearly cancels
    (0.03); there the bound is set against the line-force scale 2 gamma * contact length."""
    worst = {}
    for e in (0.16, 0.08):
        worst[e] = 0.0
        for name, kw in SYMMETRIC.items():
            for z0 in (5.6, 4.5):
                res = sqfilm.equilibrium(sqfilm.Config(edge=e, **kw), centre=[0, 0, z0])
                assert res.attached and res.converged
                if name == "flat" and z0 == 4.5:
                    F, T = res.Fn + res.Fp, res.taun + res.taup
                    scale = res.contact_length
                    assert max(np.abs(F[:2]).max(), np.abs(T).max()) / scale < 1e-4
                    continue
                a = _asymmetry(res)
                worst[e] = max(worst[e], a)
                if e == 0.08:
                    assert a <= 1e-3, (name, z0, a)
    print("worst asymmetry", worst)
    assert worst[0.08] < worst[0.16]


CASES = [(2, 5.6, 0.0), (2, 4.5, 0.0), (2, 3.8, 0.0), (10, 5.6, 0.0), (10, 4.5, 0.0), (10, 3.8, 0.0),
         (10, 4.5, 0.2 * math.pi)]


@pytest.mark.parametrize("lam, z0, phi0", CASES)
def test_forces_and_torques_agree_with_virtual_work(lam, z0, phi0):
    """Fn + Fp = -dA/dc and taun + taup = -dA/d(rotation) at fixed volumes (central differences of
    converged equilibria on one mesh): within 1% of |F| at the default edge (measured 6e-5 to
    1.6e-3), and the disagreement is no larger at edge 0.08 than at 0.16 (both printed)."""
    diff = {}
    for e in (0.16, 0.08):
        cfg = sqfilm.Config(lam=lam, phi0=phi0, edge=e)
        vw = sqfilm.virtual_work(cfg, centre=[0, 0, z0], attached=True)
        scale = np.linalg.norm(vw.direct_force)
        diff[e] = max(np.linalg.norm(vw.force_difference), np.linalg.norm(vw.torque_difference)) / scale
    print(f"lam={lam} z0={z0} phi0={phi0:.3f}: |direct - virtual work| / |F| = {diff}")
    assert diff[0.08] < 0.01
    assert diff[0.08] <= 1.2 * diff[0.16]


@pytest.mark.parametrize("lam", [2, 10])
@pytest.mark.parametrize("z0", [5.6, 4.5])
def test_pressure_force_is_an_order_smaller_with_the_same_sign(lam, z0):
    """The paper: the pressure drag is about an order of magnitude below the network drag and acts
    the same way (measured ratios 12 to 20)."""
    res = sqfilm.equilibrium(sqfilm.Config(lam=lam), centre=[0, 0, z0])
    assert np.sign(res.Fp[2]) == np.sign(res.Fn[2])
    assert 4 < res.Fn[2] / res.Fp[2] < 40


def test_cli_reports_virtual_work(tmp_path):
    """`sqfilm equilibrium --check-virtual-work --json` adds the virtual-work estimate and its
    difference from Fn + Fp, consistent with the Python API (sphere at z0 = 4.5, edge 0.16). The
    difference is that of the film the virtual work differentiates, polished to a curvature
    residual of 1e-10; the equilibrium's own film stops at 1e-7, ~1e-9 r_s away, so the two films'
    Fn + Fp agree to ~1e-11 (measured 4e-12): bound 1e-9."""
    import json
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "sqfilm", "equilibrium", "--lam", "2", "--z0", "4.5",
                           "--edge", "0.16", "--check-virtual-work", "--json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    vw = out["virtual_work"]
    assert np.allclose(np.subtract(vw["direct_force"], vw["force"]), vw["force_difference"], rtol=0, atol=1e-12)
    assert np.allclose(np.subtract(vw["direct_torque"], vw["torque"]), vw["torque_difference"], rtol=0, atol=1e-12)
    assert np.allclose(vw["direct_force"], np.add(out["Fn"], out["Fp"]), rtol=0, atol=1e-9)
    assert vw["relative_difference"] < 0.01
