"""Robustness of a fall: Ctrl-C and kill leave a valid file with every finished step,
`sqfilm run --resume` continues it into the trajectory of an uninterrupted run, and a solver failure
ends the run with status `failed: <reason>`, its data kept and a non-zero exit code."""

import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

import sqfilm
from sqfilm.io.h5io import load, load_checkpoint
from sqfilm.engine.fall import resume, simulate

# A short fall: the sphere on a coarse mesh with twice the paper's step (about 520 steps). The
# resume machinery does not depend on the resolution.
ARGS = ["--lam", "2", "--edge", "0.16", "--epsilon", "0.0025641"]
CFG = sqfilm.Config(lam=2, edge=0.16, epsilon=0.0025641)


def _cli(*args):
    return [sys.executable, "-m", "sqfilm", *args]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    path = tmp_path_factory.mktemp("whole") / "whole.h5"
    traj = simulate(CFG, out=path, progress=False)
    assert traj.status.text == "detached"
    return load(path)


def _attached_rows(out) -> int:
    """The attached rows the file holds, read from that one dataset (a whole-file read takes long
    enough to catch the writer mid-step on most tries: the run could end before one succeeds)."""
    with h5py.File(out, "r", locking=False) as f:
        return int(np.sum(f["trajectory"]["attached"][:]))


def _interrupt(tmp_path, sig, after_rows):
    """Start `sqfilm run`, send `sig` once the file holds `after_rows` attached rows, wait for it."""
    out = tmp_path / "run.h5"
    proc = subprocess.Popen(_cli("run", *ARGS, "--out", "run.h5", "--quiet"), cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline:
            time.sleep(0.02)
            if proc.poll() is not None:
                break
            try:
                rows = _attached_rows(out)
            except (OSError, ValueError, KeyError):  # not created yet, or caught mid-write
                continue
            if rows >= after_rows:
                proc.send_signal(sig)
                break
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode is not None
    return out, proc.returncode, stderr


def _assert_same_trajectory(data, whole):
    """The resumed file repeats the uninterrupted run: same steps and events, and every recorded
    quantity equal to 1e-9. The film is restored from the file's checkpoint (the mesh after the last
    step), so only round-off differs (measured 6e-14)."""
    a, b = data["trajectory"], whole["trajectory"]
    assert data["status"] == "detached"
    assert data["events"] == whole["events"]
    assert np.array_equal(a["step"], b["step"])
    for name in ("centre", "R", "Fn", "Fp", "taun", "taup", "area", "dp", "volume_lower"):
        assert np.abs(a[name] - b[name]).max() <= 1e-9, name
    assert np.array_equal(a["attached"], b["attached"])


def test_ctrl_c_stops_cleanly_and_resume_repeats_the_run(tmp_path, uninterrupted, assert_one_line_error):
    """SIGINT half-way through the attached phase: exit 130, one line naming --resume, status
    `stopped`, every finished row readable by plain h5py; then --resume finishes the same fall."""
    out, code, stderr = _interrupt(tmp_path, signal.SIGINT, after_rows=100)
    assert code == 130, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "--resume" in lines[0], stderr
    with h5py.File(out, "r") as f:  # plain h5py, no sqfilm
        assert f.attrs["status"] == "stopped"
        n = f["trajectory"]["step"].shape[0]
        assert np.array_equal(f["trajectory"]["step"][:], np.arange(n))
        steps = sorted(int(g.attrs["step"]) for g in f["checkpoint"].values())
        assert steps[-1] == n - 1  # the film of the last finished step is on disk
    assert 100 <= load(out)["trajectory"]["attached"].sum() < uninterrupted["trajectory"]["attached"].sum()

    proc = subprocess.run(_cli("run", "--resume", "run.h5", "--quiet"), cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    _assert_same_trajectory(load(out), uninterrupted)
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_a_killed_run_keeps_its_rows_and_resumes(tmp_path, uninterrupted):
    """SIGKILL gives the process no chance to clean up: the file still reads, with status
    `running` and every flushed row; resume() continues it into the uninterrupted trajectory."""
    out, code, _ = _interrupt(tmp_path, signal.SIGKILL, after_rows=60)
    assert code == -signal.SIGKILL
    data = load(out)
    assert data["status"] == "running"
    assert data["trajectory"]["attached"].sum() >= 60
    # whenever the kill came, the checkpoint of the last complete row survived (two slots, each
    # written before its row and marked invalid while it is written)
    assert load_checkpoint(out, step=int(data["trajectory"]["step"][-1])) is not None
    traj = resume(out, progress=False)
    assert traj.status.text == "detached"
    _assert_same_trajectory(load(out), uninterrupted)
    assert len(traj.rows) == len(uninterrupted["trajectory"]["step"])


def test_resume_without_the_checkpoint_rebuilds_the_film(tmp_path, uninterrupted):
    """A file without a checkpoint (an older file, or a damaged one) resumes from a film rebuilt
    from scratch at the next pose. Equilibria do not depend on the path to them
    beyond the discretisation, so the trajectory agrees to that level: centres to 3e-3, 0.1 % of
    the fall (measured 1.2e-3 here after 320 further steps on this edge-0.16 mesh of 593 faces;
    the rebuilt film is a different mesh of the same sizing), the detachment within one step."""
    path = tmp_path / "part.h5"
    simulate(CFG.replace(max_steps=200), out=path, progress=False)
    with h5py.File(path, "a") as f:
        del f["checkpoint"]
    assert load_checkpoint(path) is None
    resume(path, progress=False, max_steps=5000)
    _assert_close_trajectory(load(path), uninterrupted)
    assert np.array_equal(load(path)["trajectory"]["centre"][:200], uninterrupted["trajectory"]["centre"][:200])


def _assert_close_trajectory(a, b):
    """Same fall to the discretisation: same attach step, detach within one step, centres to 3e-3 (see the test that uses it)."""
    assert a["status"] == "detached"
    (k_att, s_att), (k_det, s_det) = a["events"]
    assert (k_att, s_att) == b["events"][0]
    assert abs(s_det - b["events"][1][1]) <= 1
    n = min(s_det, b["events"][1][1])
    assert np.abs(a["trajectory"]["centre"][:n] - b["trajectory"]["centre"][:n]).max() < 3e-3


def test_solver_failure_ends_the_run_keeping_its_data(tmp_path):
    """One solver iteration per step cannot follow the film once it is attached: the run ends with
    status `failed: <reason>` naming the step (measured: the first warm step after attachment,
    step 20), keeps every step before it, exits 1; a resume with a sensible iteration limit
    continues from there through the rest of the fall, attaching once."""
    proc = subprocess.run(_cli("run", *ARGS, "--max-solver-iterations", "1", "--out", "run.h5", "--quiet"),
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    data = load(tmp_path / "run.h5")
    assert data["status"].startswith("failed: step ")
    assert "iteration" in data["status"]
    n = len(data["trajectory"]["step"])
    assert n > 10
    assert data["status"].startswith(f"failed: step {n} ")
    assert np.all(np.isfinite(data["trajectory"]["area"]))

    traj = resume(tmp_path / "run.h5", progress=False, max_solver_iterations=200, max_steps=n + 20)
    assert traj.status.text == "completed" and len(traj.rows) == n + 20
    assert [k for k, _ in load(tmp_path / "run.h5")["events"]] == ["attach"]


@pytest.mark.parametrize("extra, expected", [
    (["--lam", "4"], "--lam"),
    (["--out", "other.h5"], "--out"),
    (["--preset", "accurate"], "--preset"),
])
def test_resume_refuses_a_new_config(tmp_path, extra, expected, assert_one_line_error):
    """--resume continues with the stored config: other options are rejected before any work."""
    simulate(CFG.replace(max_steps=3), out=tmp_path / "run.h5", progress=False)
    before = (tmp_path / "run.h5").read_bytes()
    proc = subprocess.run(_cli("run", "--resume", "run.h5", *extra), cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert_one_line_error(proc, expected)
    assert (tmp_path / "run.h5").read_bytes() == before


def test_resume_refuses_a_finished_or_missing_run(tmp_path, uninterrupted, assert_one_line_error):
    """A detached run has nothing to resume; a missing file is named; neither is touched."""
    path = tmp_path / "done.h5"
    simulate(CFG.replace(max_steps=3), out=path, progress=False)
    with h5py.File(path, "a") as f:
        f.attrs["status"] = "detached"
    proc = subprocess.run(_cli("run", "--resume", "done.h5"), cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert_one_line_error(proc, "nothing to resume")
    proc = subprocess.run(_cli("run", "--resume", "nope.h5"), cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert_one_line_error(proc, "nope.h5")
    completed = tmp_path / "short.h5"
    simulate(CFG.replace(max_steps=3), out=completed, progress=False)
    proc = subprocess.run(_cli("run", "--resume", "short.h5"), cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert_one_line_error(proc, "--max-steps")


def test_reopen_drops_what_a_killed_writer_left_half_done(tmp_path):
    """Rows beyond the last complete one, and events and snapshots of later steps, are cut when a
    file is reopened for appending, so a resumed run never records a step twice."""
    from sqfilm.io.h5io import TrajectoryWriter

    path = tmp_path / "t.h5"
    simulate(CFG.replace(max_steps=40, snapshot_every=10), out=path, progress=False)
    with h5py.File(path, "a") as f:  # fake a writer killed while writing row 40
        f["trajectory"]["centre"].resize(41, axis=0)
        f["events"]["step"].resize(1, axis=0)
        f["events"]["kind"].resize(1, axis=0)
        f["events"]["step"][0] = 40
        f["events"]["kind"][0] = "attach"
        g = f["snapshots"].create_group("40")
        g["vertices"] = np.zeros((3, 3))
        g["faces"] = np.zeros((1, 3), dtype=np.int64)
    w = TrajectoryWriter.reopen(path)
    w.close("stopped")
    data = load(path)
    assert len(data["trajectory"]["step"]) == 40
    assert data["events"] == []
    assert sorted(data["snapshots"]) == [0, 10, 20, 30]
    with h5py.File(path, "r") as f:
        assert f["trajectory"]["centre"].shape[0] == 40


def test_resume_needs_more_steps_than_the_file_holds(tmp_path, assert_one_line_error):
    """--max-steps at or below the steps already on disk would resume nothing and rewrite the
    stored config: refused with one line, the file untouched."""
    path = tmp_path / "run.h5"
    simulate(CFG.replace(max_steps=5), out=path, progress=False)
    with h5py.File(path, "a") as f:
        f.attrs["status"] = "stopped"
    before = path.read_bytes()
    proc = subprocess.run(_cli("run", "--resume", "run.h5", "--max-steps", "5"), cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert_one_line_error(proc, "max_steps")
    assert path.read_bytes() == before
