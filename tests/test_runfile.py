"""A run file describes itself: units and a description on every dataset, the conventions and the
units on its root, the parameters as given and as used; the same table (sqfilm.io.schema) is in
docs/model.md; after a kill, rows past the complete ones cannot pass for data."""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import sqfilm
from sqfilm.core.config import Config
from sqfilm.io.h5io import load
from sqfilm.io.schema import CONVENTIONS, FIELDS, UNITS, VALID_ROWS, dataset_table

ROOT = Path(__file__).resolve().parents[1]


def _pattern(name):
    """``snapshots/20/tags`` -> ``snapshots/<step>/tags``; ``checkpoint/slot1/faces`` -> ``checkpoint/slot<k>/faces``."""
    name = re.sub(r"^snapshots/-?\d+/", "snapshots/<step>/", name)
    return re.sub(r"^checkpoint/slot\d+/", "checkpoint/slot<k>/", name)


def _datasets(path):
    found = {}

    def visit(name, obj):  # returns None: visititems stops at the first other value
        if isinstance(obj, h5py.Dataset):
            found[name] = dict(obj.attrs)

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return found


def test_every_dataset_of_a_real_run_carries_its_units_and_description(small_fall):
    """Every dataset of a file written by `sqfilm run` (trajectory, events, snapshots, checkpoint)
    has the attributes units and description of its entry in the layout table, and every entry of
    the table is in the file (the run has snapshots and a checkpoint)."""
    table = dataset_table()
    datasets = _datasets(small_fall)
    seen = set()
    for name, attrs in datasets.items():
        pattern = _pattern(name)
        assert pattern in table, name
        assert attrs["units"] == table[pattern].units, name
        assert attrs["description"] == table[pattern].description, name
        seen.add(pattern)
    assert seen == set(table)


def test_the_root_states_the_conventions_units_and_the_values_used(small_fall):
    """Root attributes: convention_<name> and units_<kind> as in the code's tables; `config` is the
    user's fields (epsilon given, edge_far not: None), so Config.from_dict(stored) is the run's
    Config (what a sweep compares to skip a finished run); `resolved` has the values used:
    edge_far = min(0.5, 5 edge) = 0.5 for edge 0.2, the given epsilon, and sizing_growth 0.3."""
    with h5py.File(small_fall, "r") as f:
        attrs = dict(f.attrs)
    for name, text in CONVENTIONS.items():
        assert attrs[f"convention_{name}"] == text
    for kind, units in UNITS.items():
        assert attrs[f"units_{kind}"] == units
    given = json.loads(attrs["config"])
    assert given["edge_far"] is None and given["epsilon"] == 0.005
    cfg = Config(lam=10, edge=0.2, epsilon=0.005, snapshot_every=20)
    assert Config.from_dict(load(small_fall)["config"]) == cfg
    resolved = json.loads(attrs["resolved"])
    assert resolved["edge_far"] == 0.5 and resolved["epsilon"] == 0.005 and resolved["sizing_growth"] == 0.3
    assert {k: v for k, v in resolved.items() if k not in ("edge_far", "sizing_growth")} == \
        {k: v for k, v in given.items() if k != "edge_far"}
    assert load(small_fall)["resolved"] == resolved
    derived = json.loads(attrs["derived"])
    assert derived["weight"] == pytest.approx(cfg.bond * cfg.gamma * cfg.object_volume, rel=1e-15)
    assert derived["target_volume"] == pytest.approx(0.5 * (math.pi * 16 * 10 - cfg.object_volume), rel=1e-15)


def test_the_default_epsilon_is_stored_as_its_value(tmp_path):
    """A run without --epsilon stores epsilon None in `config` and 1/(400 Bo) in `resolved`."""
    from sqfilm.io.h5io import TrajectoryWriter

    cfg = Config(bond=2.5)
    TrajectoryWriter(tmp_path / "t.h5", cfg).close("stopped")
    data = load(tmp_path / "t.h5")
    assert data["config"]["epsilon"] is None
    assert data["resolved"]["epsilon"] == 1.0 / (400 * 2.5)
    assert data["resolved"]["edge_far"] == min(0.5, 5 * cfg.edge)


def _docs_table():
    """The dataset table of docs/model.md ("Run files"): pattern -> (dtype, shape, units, description)."""
    text = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    rows = {}
    for line in text.splitlines():
        m = re.match(r"^\| `([^`]+)` \| (\S+) \| (\([^)]*\)) \| `([^`]*)` \| (.+) \|$", line)
        if m:
            rows[m.group(1)] = (m.group(2), m.group(3), m.group(4), m.group(5).strip())
    return rows


def _docs_shape(pattern, field):
    lead = "n" if pattern.startswith(("trajectory/", "events/")) else ("N" if not pattern.endswith("faces") else "M")
    return "(" + ", ".join([lead, *map(str, field.shape)]) + ")" if field.shape else f"({lead},)"


def test_docs_model_md_has_the_same_table(small_fall):
    """docs/model.md lists every dataset of the layout table with the same dtype, shape, units and
    description, and its conventions list is the code's, word for word."""
    docs = _docs_table()
    table = dataset_table()
    assert list(docs) == list(table)
    for pattern, field in table.items():
        dtype = "str" if field.dtype is str else np.dtype(field.dtype).name
        assert docs[pattern] == (dtype, _docs_shape(pattern, field), field.units, field.description), pattern
    text = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    for name, line in CONVENTIONS.items():
        assert f"- `convention_{name}`: {line}\n" in text, name
    for kind, units in UNITS.items():
        assert f"`units_{kind}` = `{units}`" in text, kind


def test_a_killed_run_leaves_rows_that_cannot_pass_for_data(tmp_path):
    """A real fall killed (os._exit, no clean-up) after its 12th step: read with plain h5py, every
    trajectory dataset says valid_rows = 12 = the group's n_rows, and the rows the writer had
    room for past them (the datasets grow a chunk at a time, so there are such rows) hold the fill
    values, NaN for reals, -1 for integers, False for flags, not zeros that look like a step."""
    path = tmp_path / "killed.h5"
    code = f"""
import os, sqfilm
from sqfilm.io import recorder
from sqfilm.engine.fall import simulate
record = recorder.Recorder.record
def killing(self, step, *args, **kwargs):
    row = record(self, step, *args, **kwargs)
    if step == 11:
        os._exit(9)
    return row
recorder.Recorder.record = killing
simulate(sqfilm.Config(lam=2, edge=0.25, epsilon=0.01), out={str(path)!r}, progress=False)
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 9, proc.stderr
    with h5py.File(path, "r") as f:
        traj = f["trajectory"]
        assert f.attrs["status"] == "running" and int(traj.attrs["n_rows"]) == 12
        for name, field in FIELDS.items():
            ds = traj[name]
            assert int(ds.attrs[VALID_ROWS]) == 12, name
            assert ds.shape[0] > 12, name
            past = ds[12:]
            if field.dtype is np.float64:
                assert np.isnan(past).all(), name
                assert np.isfinite(ds[:12]).all(), name
            elif field.dtype is np.bool_:
                assert not past.any(), name
            else:
                assert (past == -1).all(), name
                assert (ds[:12] >= 0).all(), name
        assert list(traj["step"][:12]) == list(range(12))
    assert len(load(path)["trajectory"]["step"]) == 12


def test_a_closed_file_is_trimmed_to_its_rows(small_fall):
    """After a normal end every trajectory dataset has exactly n_rows rows and valid_rows = n_rows."""
    with h5py.File(small_fall, "r") as f:
        n = int(f["trajectory"].attrs["n_rows"])
        assert n == 161
        for name in FIELDS:
            assert f["trajectory"][name].shape[0] == n
            assert int(f["trajectory"][name].attrs[VALID_ROWS]) == n


def test_snapshots_keep_the_film_tags(small_fall):
    """Each snapshot stores the film's vertex tags: a wall ring (tag 1) at radius r_c = 4 exactly
    (1e-12), interior vertices (0) inside it, and object vertices (2) exactly when the film is attached."""
    data = load(small_fall)
    attached = dict(zip(data["trajectory"]["step"].tolist(), data["trajectory"]["attached"].tolist()))
    with h5py.File(small_fall, "r") as f:
        for step, group in f["snapshots"].items():
            tags = group["tags"][...]
            v = group["vertices"][...]
            assert tags.dtype == np.int8 and tags.shape == (len(v),)
            r = np.hypot(v[:, 0], v[:, 1])
            assert np.abs(r[tags == 1] - 4.0).max() < 1e-12
            assert r[tags == 0].max() < 4.0
            assert (tags == 2).any() == attached[int(step)], step
