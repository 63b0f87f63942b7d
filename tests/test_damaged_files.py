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
    with h5py.File(path, "r") as f:  # the last film carries a path term and a linearisation: their damages can be tried
        assert int(_last_slot(f).attrs["n_path"]) == int(_last_slot(f).attrs["n_vertices"])
        assert int(_last_slot(f).attrs["n_linearisation"]) == int(_last_slot(f).attrs["n_vertices"])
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
    "checkpoint path term not finite": (lambda f: _last_slot(f)["path_correction"].__setitem__((0, 0), np.inf),
                                        "path term that is not finite"),
    "checkpoint path term of another mesh": (
        lambda f: _last_slot(f).attrs.modify("n_path", np.int64(int(_last_slot(f).attrs["n_vertices"]) - 1)),
        "claims a path term of"),
    "checkpoint linearisation not finite": (
        lambda f: _last_slot(f)["linearisation_points"].__setitem__((0, 1), np.nan), "linearisation that is not finite"),
    "checkpoint linearisation of another mesh": (
        lambda f: _last_slot(f).attrs.modify("n_linearisation", np.int64(int(_last_slot(f).attrs["n_vertices"]) + 1)),
        "claims a linearisation of"),
    "checkpoint linearisation shift negative": (
        lambda f: _last_slot(f).attrs.modify("linearisation_shift", np.float64(-1.0)),
        "linearisation that is not finite"),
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


def _as_an_older_file(src, dst):
    """The run file as the writer before the room-based one left it: datasets created with h5py's
    defaults (chunks allocated as they are written), the checkpoint's state a variable-length
    string, no n_vertices/n_faces."""
    with h5py.File(src, "r") as f, h5py.File(dst, "w") as g:
        for key, value in f.attrs.items():
            g.attrs[key] = value

        def copy(name, obj):
            if isinstance(obj, h5py.Group):
                group = g.require_group(name)
            else:
                string = h5py.check_string_dtype(obj.dtype) is not None
                data = obj.asstr()[...] if string else obj[...]
                group = g.create_dataset(name, data=data, maxshape=(None,) + obj.shape[1:],
                                         chunks=(64,) + obj.shape[1:],
                                         dtype=h5py.string_dtype() if string else obj.dtype)
            for key, value in obj.attrs.items():
                group.attrs[key] = value

        f.visititems(copy)
        for slot in g["checkpoint"].values():
            slot.attrs["state"] = slot.attrs["state"].decode()
            del slot.attrs["n_vertices"], slot.attrs["n_faces"]


def test_a_file_of_the_earlier_writer_resumes_the_same(stopped_run, tmp_path):
    """Files written before the writer allocated room (on disk from earlier sqfilm runs) read and
    resume; their datasets are rebuilt with room on the way, and the resumed rows equal those of
    the same run resumed from a new file (to 1e-12: the same checkpointed mesh)."""
    new, old = tmp_path / "new.h5", tmp_path / "old.h5"
    shutil.copy(stopped_run, new)
    _as_an_older_file(stopped_run, old)
    with h5py.File(old, "r") as f:
        assert f["trajectory"]["centre"].id.get_create_plist().get_alloc_time() != h5py.h5d.ALLOC_TIME_EARLY
    assert load(old)["events"] == load(new)["events"]
    resume(new, progress=False, max_steps=24)
    resume(old, progress=False, max_steps=24)
    a, b = load(old)["trajectory"], load(new)["trajectory"]
    assert np.array_equal(a["step"], np.arange(24))
    for name in ("centre", "R", "Fn", "Fp", "area", "dp"):
        assert np.abs(a[name] - b[name]).max() <= 1e-12, name


def test_a_file_from_before_foams_resumes_the_same(stopped_run, tmp_path):
    """A run file of the writer before foams and wall contact (no Fc, tauc, reactions, film_*
    columns, events' film or checkpoint version: what that writer left, room and all) is not
    damaged: it resumes, gets the columns it implies on the way (no reaction, the film's columns
    those of the run), and its resumed rows equal those of the same run resumed from a new file
    (to 1e-12: the same checkpointed mesh). A file with only some of those columns is damaged."""
    from sqfilm.io.h5io import FILM_FIELDS

    new, old, partial = tmp_path / "new.h5", tmp_path / "old.h5", tmp_path / "partial.h5"
    for path in (new, old, partial):
        shutil.copy(stopped_run, path)
    with h5py.File(old, "a") as f:
        for name in ("Fc", "tauc", "wall_reaction", "base_reaction", *FILM_FIELDS):
            del f["trajectory"][name]
        del f["events"]["film"]
        for slot in f["checkpoint"].values():
            del slot.attrs["version"]
    with h5py.File(partial, "a") as f:
        del f["trajectory"]["film_area"]
    with pytest.raises(RunFileError, match="film_area is missing"):
        load(partial)
    before = load(old)["trajectory"]
    assert not before["Fc"].any() and np.array_equal(before["film_Fn"][:, 0], before["Fn"])
    assert before["film_state"][:, 0].tolist() == [0] * 10 + [1] * 10  # attached from step 10
    resume(new, progress=False, max_steps=24)
    resume(old, progress=False, max_steps=24)
    a, b = load(old)["trajectory"], load(new)["trajectory"]
    assert np.array_equal(a["step"], np.arange(24))
    for name in ("centre", "R", "Fn", "Fp", "area", "dp", "film_area", "wall_reaction"):
        assert np.abs(a[name] - b[name]).max() <= 1e-12, name
