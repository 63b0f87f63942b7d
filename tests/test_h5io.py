"""The HDF5 trajectory files and the ``sqfilm probe`` command line."""

import json
import os
import subprocess
import sys
import types
from pathlib import Path

import h5py
import numpy as np
import pytest

import sqfilm
from sqfilm import cli
from sqfilm.core.config import Config
from sqfilm.core.status import RunStatus
from sqfilm.io.h5io import FIELDS, TrajectoryWriter, fields_for, load, load_checkpoint

#: The fields of a run of the paper's one-film tube.
ONE = fields_for(1)

#: the directory holding the sqfilm this interpreter imports (the installed package, or the source
#: tree on PYTHONPATH): subprocesses must run the same one, with its compiled core
PYTHON_DIR = Path(sqfilm.__file__).resolve().parent.parent


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(PYTHON_DIR)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def run_sqfilm(args, cwd):
    return subprocess.run([sys.executable, "-m", "sqfilm", *args], capture_output=True, text=True,
                          env=_env(), cwd=cwd, timeout=60)


def make_row(i, attached=None):
    rng = np.random.default_rng(i)
    return {
        "step": i,
        "centre": np.array([0.0, 0.0, 6.2 - 0.01 * i]),
        "R": np.eye(3) + 0.001 * i,
        "alpha": rng.normal(size=3),
        "Fn": rng.normal(size=3),
        "Fp": rng.normal(size=3),
        "taun": rng.normal(size=3),
        "taup": rng.normal(size=3),
        "area": 50.0 + i,
        "dp": -0.1 * i,
        "volume_lower": 250.0 + 0.5 * i,
        "contact_length": 0.0 if i == 0 else float(i),
        "seconds": 0.25 * i,
        "attached": bool(i % 2) if attached is None else attached,
        "n_vertices": 1000 + i,
        "solver_iterations": 7 + i,
        "Fc": rng.normal(size=3),
        "tauc": rng.normal(size=3),
        "wall_reaction": abs(rng.normal()),
        "base_reaction": 0.0,
        "film_state": np.array([i % 3], dtype=np.int8),
        "film_height": rng.normal(size=1),
        "film_area": rng.normal(size=1),
        "film_dp": rng.normal(size=1),
        "film_volume": rng.normal(size=1),
        "film_contact_length": rng.normal(size=1),
        "film_Fn": rng.normal(size=(1, 3)),
        "film_Fp": rng.normal(size=(1, 3)),
    }


def assert_rows_equal(trajectory, rows, fields=ONE):
    for name, field in fields.items():
        dtype, shape = field.dtype, field.shape
        got = trajectory[name]
        assert got.dtype == dtype, name
        assert got.shape == (len(rows),) + shape, name
        want = np.array([np.asarray(row[name]) for row in rows], dtype=dtype).reshape((len(rows),) + shape)
        np.testing.assert_array_equal(got, want, err_msg=name)


# ---------------------------------------------------------------------- round trips
def test_rows_round_trip(tmp_path):
    cfg = Config(lam=4, z0=5.5, edge=0.1)
    path = tmp_path / "t.h5"
    rows = [make_row(i) for i in range(5)]
    with TrajectoryWriter(path, cfg, kind="probe") as writer:
        for row in rows:
            writer.append(row)
        assert writer.n_rows == 5
        writer.close("detached")
    assert writer.closed and writer.status == "detached"

    data = load(path)
    assert data["status"] == "detached"
    assert data["kind"] == "probe"
    assert data["sqfilm_version"] == sqfilm.__version__
    assert data["config"] == cfg.to_dict()
    assert Config.from_dict(data["config"]) == cfg
    assert set(data["trajectory"]) == set(ONE)
    assert_rows_equal(data["trajectory"], rows)
    assert data["events"] == []
    assert data["snapshots"] == {}


def test_a_running_file_is_readable_by_another_process(tmp_path):
    cfg = Config()
    path = tmp_path / "t.h5"
    writer = TrajectoryWriter(path, cfg, kind="run")
    try:
        writer.append(make_row(0))
        writer.append(make_row(1))
        code = ("import json, sys; from sqfilm.io.h5io import load; d = load(sys.argv[1]); "
                "print(json.dumps([d['status'], d['kind'], d['sqfilm_version'], d['config'], "
                "d['trajectory']['step'].tolist()]))")
        proc = subprocess.run([sys.executable, "-c", code, str(path)], env=_env(), capture_output=True,
                              text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        status, kind, version, config, steps = json.loads(proc.stdout)
        assert (status, kind, version) == ("running", "run", sqfilm.__version__)
        assert config == cfg.to_dict() and steps == [0, 1]
    finally:
        writer.close("completed")
    assert load(path)["status"] == "completed"


def test_datasets_are_chunked_and_extendable(tmp_path):
    path = tmp_path / "t.h5"
    with TrajectoryWriter(path, Config()) as writer:
        writer.append(make_row(0))
        writer.append(make_row(1))
        writer.event("attach", 1)
    with h5py.File(path, "r") as f:
        for name, field in ONE.items():
            dtype, shape = field.dtype, field.shape
            ds = f["trajectory"][name]
            assert ds.chunks is not None, name
            assert ds.maxshape[0] is None, name
            assert ds.maxshape[1:] == shape, name
            assert ds.shape == (2,) + shape, name
            assert ds.dtype == dtype, name
        for name in ("kind", "step"):
            ds = f["events"][name]
            assert ds.chunks is not None and ds.maxshape[0] is None
        assert h5py.check_string_dtype(f["events"]["kind"].dtype) is not None
        assert f["events"]["step"].dtype == np.int64
        assert f.attrs["status"] == "completed"  # a normal exit from ``with``


def test_empty_file_loads_as_zero_rows(tmp_path):
    path = tmp_path / "t.h5"
    TrajectoryWriter(path, Config()).close("stopped")
    data = load(path)
    assert data["status"] == "stopped"
    for name, field in ONE.items():
        dtype, shape = field.dtype, field.shape
        assert data["trajectory"][name].shape == (0,) + shape
        assert data["trajectory"][name].dtype == dtype


def test_events_round_trip(tmp_path):
    path = tmp_path / "t.h5"
    with TrajectoryWriter(path, Config()) as writer:
        for i in range(4):
            writer.append(make_row(i))
        writer.event("attach", 1)
        writer.event("detach", 3)
        writer.close("detached")
    assert load(path)["events"] == [("attach", 1), ("detach", 3)]
    assert load(path)["event_films"] == [0, 0]


def test_a_foam_run_file_has_a_column_per_film_and_events_with_their_film(tmp_path):
    """Three films: every per-film field has one column per film (top first); the events carry
    the index of their film (-1 for the wall)."""
    cfg = Config(films=3, bubble_length=4.0, h=16.0, z0=13.2)
    fields = fields_for(3)
    rng = np.random.default_rng(5)

    def row(i):
        r = {k: v for k, v in make_row(i).items() if not k.startswith("film_")}
        r.update({name: rng.normal(size=f.shape).astype(f.dtype) if f.dtype is np.float64 else
                  np.full(f.shape, i % 3, f.dtype) for name, f in fields.items() if name.startswith("film_")})
        return r

    rows = [row(i) for i in range(3)]
    path = tmp_path / "foam.h5"
    with TrajectoryWriter(path, cfg, kind="run") as writer:
        for r in rows:
            writer.append(r)
        with pytest.raises(ValueError, match="film_state"):
            writer.append({**row(3), "film_state": np.zeros(2, np.int8)})  # one column short
        writer.event("attach", 0, 0)
        writer.event("wall_contact", 1, -1)
        writer.event("attach", 2, 2)
    data = load(path)
    assert data["trajectory"]["film_Fn"].shape == (3, 3, 3)
    assert_rows_equal(data["trajectory"], rows, fields)
    assert data["events"] == [("attach", 0), ("wall_contact", 1), ("attach", 2)]
    assert data["event_films"] == [0, -1, 2]


def test_a_file_from_before_foams_reads_as_one_film(tmp_path):
    """A file without the contact and per-film datasets (written before they existed) loads with
    no reaction and its one film's columns those of the run (state from the events: above, then
    attached, then below after the detach), and events of film 0; it can be appended to."""
    path = tmp_path / "old.h5"
    rows = [make_row(i, attached=i in (1, 2)) for i in range(4)]
    with TrajectoryWriter(path, Config()) as writer:
        for r in rows:
            writer.append(r)
        writer.event("attach", 1)
        writer.event("detach", 3)
        writer.close("detached")
    with h5py.File(path, "a") as f:
        for name in set(ONE) - set(FIELDS) | {"Fc", "tauc", "wall_reaction", "base_reaction"}:
            del f["trajectory"][name]
        del f["events"]["film"]
    data = load(path)
    t = data["trajectory"]
    assert set(t) == set(ONE) and len(t["step"]) == 4
    assert not t["Fc"].any() and not t["wall_reaction"].any()
    assert t["film_state"][:, 0].tolist() == [0, 1, 1, 2]
    np.testing.assert_array_equal(t["film_Fn"][:, 0], t["Fn"])
    assert np.isnan(t["film_height"]).all()
    assert data["event_films"] == [0, 0]
    writer = TrajectoryWriter.reopen(path)
    writer.append(make_row(4))
    writer.close("detached")
    assert len(load(path)["trajectory"]["Fc"]) == 5


def test_checkpoints_keep_every_film_and_skip_unchanged_ones(tmp_path):
    """A checkpoint holds every film in its slot; a film given with the version it had when the
    slot last took it is not written again (and reads back as it was)."""
    path = tmp_path / "t.h5"
    rng = np.random.default_rng(2)

    def film(n, version):
        return dict(state="above", vertices=rng.normal(size=(n, 3)), faces=rng.integers(0, n, size=(n, 3)),
                    tags=np.zeros(n, np.int8), dp=0.5, object_below=False, version=version)

    with TrajectoryWriter(path, Config(films=2, bubble_length=5.0, h=15.0, z0=11.2), kind="run") as writer:
        first = [film(5, "a:1"), film(6, "b:1")]
        writer.checkpoint(0, first)
        writer.checkpoint(1, [film(5, "a:2"), film(6, "b:1")])
        again = [film(7, "a:3"), film(9, "b:1")]  # film 1 the same as when slot 0 took it
        writer.checkpoint(2, again)
    ck = load_checkpoint(path, step=2)
    assert ck["step"] == 2 and len(ck["films"]) == 2
    np.testing.assert_array_equal(ck["films"][0]["vertices"], again[0]["vertices"])
    np.testing.assert_array_equal(ck["films"][1]["vertices"], first[1]["vertices"])


def test_snapshots_round_trip(tmp_path):
    path = tmp_path / "t.h5"
    rng = np.random.default_rng(3)
    meshes = {0: (rng.normal(size=(10, 3)), rng.integers(0, 10, size=(12, 3))),
              5: (rng.normal(size=(7, 3)), rng.integers(0, 7, size=(4, 3)).astype(np.int32))}
    with TrajectoryWriter(path, Config()) as writer:
        for step, (v, f) in meshes.items():
            writer.snapshot(step, v, f)
        with pytest.raises(ValueError, match="already"):
            writer.snapshot(5, *meshes[5])
    data = load(path)
    assert sorted(data["snapshots"]) == [0, 5]
    for step, (v, f) in meshes.items():
        got_v, got_f = data["snapshots"][step]
        assert got_v.dtype == np.float64 and got_f.dtype == np.int64
        np.testing.assert_array_equal(got_v, v)
        np.testing.assert_array_equal(got_f, f)
    with h5py.File(path, "r") as f:
        assert f["snapshots/5/vertices"].dtype == np.float64
        assert f["snapshots/5/faces"].dtype == np.int64


# ---------------------------------------------------------------------- robustness
def test_killed_writer_leaves_every_finished_row(tmp_path):
    path = tmp_path / "killed.h5"
    code = f"""
import os, sys
sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})
from test_h5io import make_row
from sqfilm.core.config import Config
from sqfilm.io.h5io import TrajectoryWriter
w = TrajectoryWriter({str(path)!r}, Config(lam=6), kind="probe")
for i in range(3):
    w.append(make_row(i))
w.event("attach", 1)
w.snapshot(2, [[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [0.0, 1.0, 5.0]], [[0, 1, 2]])
os._exit(1)
"""
    proc = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1, proc.stderr
    data = load(path)
    assert data["status"] == "running"
    assert data["config"]["lam"] == 6
    assert_rows_equal(data["trajectory"], [make_row(i) for i in range(3)])
    assert data["events"] == [("attach", 1)]
    assert list(data["snapshots"]) == [2]


def test_exception_inside_with_marks_the_file_failed(tmp_path):
    path = tmp_path / "t.h5"
    with pytest.raises(RuntimeError, match="solver blew up"):
        with TrajectoryWriter(path, Config()) as writer:
            writer.append(make_row(0))
            raise RuntimeError("solver blew up\non two lines")
    assert writer.closed
    data = load(path)
    assert data["status"] == "failed: solver blew up on two lines"
    assert len(data["trajectory"]["step"]) == 1


def test_keyboard_interrupt_inside_with_marks_the_file_stopped(tmp_path):
    path = tmp_path / "t.h5"
    with pytest.raises(KeyboardInterrupt):
        with TrajectoryWriter(path, Config()) as writer:
            writer.append(make_row(0))
            writer.append(make_row(1))
            raise KeyboardInterrupt
    data = load(path)
    assert data["status"] == "stopped"
    assert len(data["trajectory"]["step"]) == 2


def test_close_inside_with_is_kept(tmp_path):
    path = tmp_path / "t.h5"
    with TrajectoryWriter(path, Config()) as writer:
        writer.append(make_row(0))
        writer.close("detached")
    assert load(path)["status"] == "detached"


@pytest.mark.parametrize("change, match", [
    ({"area": None}, "area"),
    ({"centre": np.zeros(2)}, "centre"),
    ({"R": np.eye(2)}, "R"),
    ({"step": 1.5}, "step"),
    ({"attached": 1}, "attached"),
    ({"extra": 1.0}, "extra"),
])
def test_bad_rows_are_rejected_and_write_nothing(tmp_path, change, match):
    path = tmp_path / "t.h5"
    with TrajectoryWriter(path, Config()) as writer:
        writer.append(make_row(0))
        bad = make_row(1)
        bad.update(change)
        with pytest.raises(ValueError, match=match):
            writer.append(bad)
        missing = make_row(1)
        del missing["dp"]
        with pytest.raises(ValueError, match="dp"):
            writer.append(missing)
        assert writer.n_rows == 1
    data = load(path)
    assert_rows_equal(data["trajectory"], [make_row(0)])
    with h5py.File(path, "r") as f:
        assert all(f["trajectory"][name].shape[0] == 1 for name in ONE)


def test_bad_status_and_use_after_close(tmp_path):
    writer = TrajectoryWriter(tmp_path / "t.h5", Config())
    with pytest.raises(ValueError, match="status"):
        writer.close("finished")
    assert not writer.closed
    writer.close("failed: no attached state")
    writer.close("completed")  # a second close does nothing
    assert load(tmp_path / "t.h5")["status"] == "failed: no attached state"
    with pytest.raises(ValueError, match="closed"):
        writer.append(make_row(0))
    with pytest.raises(ValueError, match="closed"):
        writer.event("attach", 0)


# ---------------------------------------------------------------------- sqfilm probe: bad input
GOOD = ["--z-from", "6.2", "--z-to", "2.5", "--dz", "0.01", "--out", "probe.h5"]


def _replace(args, flag, value):
    args = list(args)
    i = args.index(flag)
    if value is None:
        del args[i:i + 2]
    else:
        args[i + 1] = value
    return args


BAD_PROBE = {
    "dz 0": (_replace(GOOD, "--dz", "0"), "--dz"),
    "dz negative": (_replace(GOOD, "--dz", "-1"), "--dz"),
    "dz NaN": (_replace(GOOD, "--dz", "nan"), "--dz"),
    "missing --out": (_replace(GOOD, "--out", None), "--out"),
    "z-from NaN": (_replace(GOOD, "--z-from", "nan"), "--z-from"),
    "z-from outside the tube": (_replace(GOOD, "--z-from", "20"), "--z-from"),
    "z-to below the base": (_replace(GOOD, "--z-to", "0.1"), "--z-to"),
    "z-from equals z-to": (_replace(GOOD, "--z-to", "6.2"), "differ"),
    "too many poses": (_replace(GOOD, "--dz", "1e-5"), "poses"),
    "odd lam": (GOOD + ["--lam", "3"], "lam"),
    "z0 given": (GOOD + ["--z0", "4"], "--z0"),
    "negative snapshot-every": (GOOD + ["--snapshot-every", "-1"], "snapshot_every"),
    "missing directory": (_replace(GOOD, "--out", "no-such-dir/probe.h5"), "no-such-dir"),
}


@pytest.mark.parametrize("args, expected", BAD_PROBE.values(), ids=BAD_PROBE.keys())
def test_probe_bad_input_is_one_line_exit_2(tmp_path, args, expected, assert_one_line_error):
    proc = run_sqfilm(["probe", *args], tmp_path)
    assert_one_line_error(proc, expected)
    assert proc.stdout == ""
    assert not (tmp_path / "probe.h5").exists()


# ---------------------------------------------------------------------- sqfilm probe: good input
@pytest.fixture
def fake_probe(monkeypatch):
    """A stand-in for ``sqfilm.engine.probe`` that records its arguments."""
    calls = {}

    def descent_poses(cfg, z_from, z_to, dz):
        calls["descent_poses"] = (cfg, z_from, z_to, dz)
        n = int(round(abs(z_to - z_from) / dz)) + 1
        return [(np.array([cfg.x0, cfg.y0, z]), cfg.initial_rotation()) for z in np.linspace(z_from, z_to, n)]

    def probe(cfg, poses, out=None, progress=True, snapshot_every=0, overwrite=False):
        calls["probe"] = dict(cfg=cfg, poses=poses, out=out, progress=progress, snapshot_every=snapshot_every,
                              overwrite=overwrite)
        return types.SimpleNamespace(status=RunStatus.parse(calls.get("status", "detached")),
                                     events=[("attach", 2), ("detach", 7)],
                                     rows=[make_row(i) for i in range(len(poses))])

    module = types.ModuleType("sqfilm.engine.probe")
    module.descent_poses = descent_poses
    module.probe = probe
    monkeypatch.setitem(sys.modules, "sqfilm.engine.probe", module)
    return calls


def test_probe_passes_the_path_and_options(fake_probe, capsys, tmp_path):
    out = str(tmp_path / "p.h5")
    code = cli.main(["probe", "--lam", "4", "--x0", "0.5", "--psi0", "pi/4", "--z-from", "6", "--z-to", "3",
                     "--dz", "0.5", "--out", out, "--quiet", "--snapshot-every", "3"])
    assert code == 0
    cfg, z_from, z_to, dz = fake_probe["descent_poses"]
    assert (z_from, z_to, dz) == (6.0, 3.0, 0.5)
    assert cfg.lam == 4 and cfg.x0 == 0.5 and cfg.z0 == 6.0 and cfg.psi0 == pytest.approx(np.pi / 4)
    call = fake_probe["probe"]
    assert call["cfg"] is cfg and len(call["poses"]) == 7
    assert call["out"] == out and call["progress"] is False and call["snapshot_every"] == 3
    assert call["overwrite"] is False  # no --force: an existing --out is refused, not replaced
    text = capsys.readouterr().out
    assert "7 poses" in text and "attached at step 2" in text and "detached at step 7" in text
    assert "detached" in text


def test_probe_exit_1_unless_completed_or_detached(fake_probe, capsys, tmp_path):
    fake_probe["status"] = "failed: no attached state"
    code = cli.main(["probe", "--z-from", "6", "--z-to", "5", "--dz", "0.5", "--out", str(tmp_path / "p.h5")])
    assert code == 1
    assert fake_probe["probe"]["progress"] is True and fake_probe["probe"]["snapshot_every"] == 0
    assert "failed: no attached state" in capsys.readouterr().out
