"""The quasi-static fall: the sphere's drag history, the orientation
product, and the run command's HDF5 file and figure."""

import math
import subprocess
import sys

import numpy as np
import pytest

import sqfilm
from sqfilm.io.h5io import load
from sqfilm.core.rotations import orthonormalize, rotation_step
from sqfilm.engine.fall import simulate


@pytest.fixture(scope="module")
def sphere_fall():
    cfg = sqfilm.Config(lam=2, edge=0.16)
    return cfg, simulate(cfg, progress=False)


def test_sphere_fall_has_the_papers_drag_history(sphere_fall):
    """Sphere from z0 = 6.2: attaches within 0.01 of z_film + r_s + d_c (one step is
    eps W = 0.005), the network drag is negative just after attachment, crosses zero, reaches a
    positive maximum, the film detaches, and the last film is flat (area pi r_c^2)."""
    cfg, traj = sphere_fall
    assert traj.status.text == "detached"
    assert [e for e, _ in traj.events] == ["attach", "detach"]
    z = np.array([r["centre"][2] for r in traj.rows])
    fn = np.array([r["Fn"][2] for r in traj.rows])
    k_att, k_det = traj.events[0][1], traj.events[1][1]
    assert abs(z[k_att] - (cfg.flat_height_above + cfg.r_s + cfg.d_c)) < 0.01
    assert fn[k_att] < 0
    attached = fn[k_att:k_det]
    assert attached.min() < 0 < attached.max()
    assert np.argmax(attached) > np.argmin(attached)  # pulled down first, held up later
    assert traj.rows[-1]["area"] == pytest.approx(math.pi * cfg.r_c**2, rel=1e-9)


def test_orientation_stays_orthonormal(sphere_fall):
    """R = prod R_j stays a rotation to 1e-12 over the whole run (re-orthonormalised each step)."""
    _, traj = sphere_fall
    for r in traj.rows[::50]:
        R = r["R"]
        assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_rotation_step_is_the_papers_product():
    """R_j = R_z(eps tau_z) R_y(eps tau_y) R_x(eps tau_x), the same convention as R_0."""
    tau, eps = np.array([0.3, -0.2, 0.5]), 0.1
    expected = sqfilm.Config(phi0=0.03, theta0=-0.02, psi0=0.05).initial_rotation()
    assert np.allclose(rotation_step(tau, eps), expected, atol=1e-15)
    Q = orthonormalize(expected + 1e-9)
    assert np.abs(Q.T @ Q - np.eye(3)).max() < 1e-14


def test_run_command_writes_trajectory_and_figure(tmp_path):
    """`sqfilm run` writes the HDF5 trajectory (status detached, attach/detach events) and a PNG
    next to it that is a real, non-blank picture."""
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "run", "--lam", "2", "--edge", "0.16",
                           "--out", "fall.h5", "--quiet"], capture_output=True, text=True, cwd=tmp_path,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    data = load(tmp_path / "fall.h5")
    assert data["status"] == "detached"
    assert [e for e, _ in data["events"]] == ["attach", "detach"]
    import matplotlib.image as mpimg

    img = mpimg.imread(tmp_path / "fall.png")
    assert img.shape[0] >= 500 and img.shape[1] >= 700
    assert img[..., :3].std() > 0.05


def test_flat_cube_keeps_its_orientation():
    """A flat lam = 10 cube dropped centrally stays flat (the symmetric orientation is stable):
    max |delta alpha| <= 1e-3 rad over the fall (measured 2.1e-4 at edge 0.16)."""
    cfg = sqfilm.Config(lam=10, edge=0.16)
    traj = simulate(cfg, progress=False)
    assert traj.status.text == "detached"
    alpha = np.array([r["alpha"] for r in traj.rows])
    assert np.abs(alpha - alpha[0]).max() <= 1e-3


@pytest.mark.parametrize("args, expected", [(["--lam", "3"], "lam"), (["--z0", "0.5"], "z0"),
                                            (["--edge", "nan"], "edge"), (["--max-steps", "0"], "max")])
def test_run_bad_input_is_one_line_exit_2(tmp_path, args, expected, assert_one_line_error):
    """Bad input is refused before any work: exit 2, one line naming the parameter, no file."""
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "run", *args, "--out", "r.h5"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert_one_line_error(proc, expected)
    assert not (tmp_path / "r.h5").exists()
