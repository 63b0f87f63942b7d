"""A damaged run file is refused, never silently repaired: ``load`` does not take rows that were never
written for data, and ``sqfilm run --resume`` on a file with a dataset missing, ``n_rows`` missing
or beyond the rows, a checkpoint that cannot be read or restored, or corrupt bytes exits 2 with one
line and leaves the file exactly as it was (bytes and mtime). The same file undamaged resumes."""

import hashlib
import os
import shutil

import h5py
import numpy as np
import pytest

import sqfilm
from sqfilm import cli
from sqfilm.engine.fall import resume, simulate
from sqfilm.io.h5io import RunFileError, load, load_checkpoint

# A short fall on a coarse mesh: free steps, attachment at step 10, attached steps up to 20 (1 s).
CFG = sqfilm.Config(lam=2, edge=0.3, epsilon=0.005, max_steps=20)


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory):
    """A run of 20 rows whose status says it was interrupted (what --resume continues)."""
    path = tmp_path_factory.mktemp("damaged") / "run.h5"
    simulate(CFG, out=path, progress=False)
    with h5py.File(path, "a") as f:
        f.attrs["status"] = "stopped"
    data = load(path)
    assert len(data["trajectory"]["step"]) == 20 and data["events"] == [("attach", 10)]
    return path


def fingerprint(path):
    st = os.stat(path)
    with open(path, "rb") as stream:
        return hashlib.sha256(stream.read()).hexdigest(), st.st_mtime_ns


def _grow_without_rows(f, extra=10):
    """Datasets longer than the rows (zeros past them), as a killed writer leaves them."""
    for ds in f["trajectory"].values():
        ds.resize(ds.shape[0] + extra, axis=0)


def _last_slot(f):
    return next(g for g in f["checkpoint"].values() if int(g.attrs["step"]) == 19)


DAMAGE = {
    "a dataset missing": (lambda f: f["trajectory"].__delitem__("Fn"), "trajectory/Fn is missing"),
    "n_rows beyond the datasets": (lambda f: f["trajectory"].attrs.modify("n_rows", np.int64(1000)),
                                   "n_rows is 1000 but"),
    "n_rows missing, rows never written": (
        lambda f: (_grow_without_rows(f), f["trajectory"].attrs.__delitem__("n_rows")), "row 20 of 30 was never written"),
    "n_rows beyond the written rows": (
        lambda f: (_grow_without_rows(f), f["trajectory"].attrs.modify("n_rows", np.int64(25))),
        "row 20 of 25 was never written"),
    "checkpoint without its faces": (lambda f: _last_slot(f).__delitem__("faces"), "lacks faces"),
    "checkpoint faces out of range": (lambda f: _last_slot(f)["faces"].__setitem__((0, 0), 10**9),
                                      "faces referring to missing vertices"),
    "checkpoint vertices not finite": (lambda f: _last_slot(f)["vertices"].__setitem__((0, 0), np.nan),
                                       "not finite"),
    "checkpoint of another step": (lambda f: _last_slot(f).attrs.modify("step", np.int64(-1)),
                                   "not of its last row (step 19)"),
}


@pytest.mark.parametrize("damage, words", DAMAGE.values(), ids=DAMAGE.keys())
def test_resume_refuses_a_damaged_file_and_leaves_it_as_it_was(stopped_run, tmp_path, monkeypatch, capsys,
                                                               damage, words):
    path = tmp_path / "run.h5"
    shutil.copy(stopped_run, path)
    with h5py.File(path, "a") as f:
        damage(f)
    before = fingerprint(path)
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", "--resume", "run.h5", "--max-steps", "30", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("sqfilm: error: ") and words in err, err
    assert fingerprint(path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]  # no figure, no temporary
    with pytest.raises(RunFileError):
        resume(path, progress=False, max_steps=30)
    assert fingerprint(path) == before


def test_load_never_returns_rows_that_were_never_written(stopped_run, tmp_path):
    """The writer's room past the rows holds zeros; with n_rows gone (or too large) those zero rows
    are refused, not returned; with n_rows intact they are not rows at all."""
    path = tmp_path / "run.h5"
    shutil.copy(stopped_run, path)
    with h5py.File(path, "a") as f:
        _grow_without_rows(f)
    data = load(path)
    assert len(data["trajectory"]["step"]) == 20  # n_rows says 20: the zeros past it are room, not rows
    assert np.all(np.abs(np.linalg.det(data["trajectory"]["R"]) - 1.0) < 1e-12)
    with h5py.File(path, "a") as f:
        del f["trajectory"].attrs["n_rows"]
    with pytest.raises(RunFileError, match="never written"):
        load(path)


@pytest.mark.parametrize("corrupt", ["middle", "truncated", "not hdf5", "empty"])
def test_a_corrupt_file_under_resume_is_exit_2_not_1(stopped_run, tmp_path, monkeypatch, capsys, corrupt):
    """Bytes overwritten in the middle (HDF5 then fails with RuntimeError, KeyError or OSError
    deep inside), a file cut in half, a text file, an empty file: one line, exit 2, untouched."""
    path = tmp_path / "run.h5"
    shutil.copy(stopped_run, path)
    raw = bytearray(path.read_bytes())
    if corrupt == "middle":
        rng = np.random.default_rng(3)
        start = len(raw) // 3
        raw[start:start + 4096] = rng.integers(0, 256, 4096, dtype=np.uint8).tobytes()
        # the superblock and root group are intact, so HDF5 opens the file and fails inside
        raw[:2048] = path.read_bytes()[:2048]
    elif corrupt == "truncated":
        raw = raw[: len(raw) // 2]
    elif corrupt == "not hdf5":
        raw = bytearray(b"not an HDF5 file\n" * 10)
    else:
        raw = bytearray()
    path.write_bytes(bytes(raw))
    before = fingerprint(path)
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", "--resume", "run.h5", "--max-steps", "30", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("sqfilm: error: ") and "run.h5" in err, err
    assert "Traceback" not in err and "internal error" not in err
    assert fingerprint(path) == before


def test_the_same_file_undamaged_resumes(stopped_run, tmp_path):
    """The control: the undamaged copy resumes to max_steps 24 (4 more rows), and its checkpoint is
    of the last step."""
    path = tmp_path / "run.h5"
    shutil.copy(stopped_run, path)
    traj = resume(path, progress=False, max_steps=24)
    assert traj.status.text == "completed" and len(traj.rows) == 24
    data = load(path)
    assert np.array_equal(data["trajectory"]["step"], np.arange(24))
    assert load_checkpoint(path)["step"] == 23
