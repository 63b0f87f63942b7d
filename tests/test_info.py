"""``sqfilm info RUN.h5``: a real run's config, status, events and summary, for a person and (--json)
for programs; the datasets it lists are the layout table's, read from the file."""

import json
import subprocess
import sys

import numpy as np
import pytest

from sqfilm.io.h5io import load
from sqfilm.io.schema import CONVENTIONS, dataset_table


def run_sqfilm(args, cwd):
    return subprocess.run([sys.executable, "-m", "sqfilm", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


@pytest.fixture(scope="module")
def info(small_fall):
    proc = run_sqfilm(["info", str(small_fall), "--json"], small_fall.parent)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    return json.loads(proc.stdout)


def test_json_summary_is_the_run_files_data(info, small_fall):
    """The --json summary is computed from the file's rows exactly: steps, z0 at start and end,
    attach/detach steps and their z0, the extremes of F^n_z and F^p_z over the attached steps,
    the final angles and R, the mesh sizes and the wall time (sum of the steps' seconds)."""
    data = load(small_fall)
    t = data["trajectory"]
    s = info["summary"]
    assert info["status"] == "detached" and info["kind"] == "run"
    assert s["steps"] == len(t["step"]) == 161
    assert [e["kind"] for e in info["events"]] == ["attach", "detach"]
    assert [(e["kind"], e["step"]) for e in info["events"]] == data["events"]
    attach, detach = data["events"][0][1], data["events"][1][1]
    assert (s["attach_step"], s["detach_step"]) == (attach, detach)
    assert s["attach_z"] == t["centre"][attach, 2] == info["events"][0]["z0"]
    assert s["detach_z"] == t["centre"][detach, 2]
    assert (s["z0_start"], s["z0_end"]) == (6.2, t["centre"][-1, 2])
    on = t["attached"]
    assert s["Fn_z"] == [t["Fn"][on, 2].min(), t["Fn"][on, 2].max()]
    assert s["Fp_z"] == [t["Fp"][on, 2].min(), t["Fp"][on, 2].max()]
    assert s["Fn_z"][0] < 0 < s["Fn_z"][1]  # pulled down on attaching, held up later (the drag history)
    assert s["alpha_end"] == t["alpha"][-1].tolist() and s["R_end"] == t["R"][-1].tolist()
    assert s["orientation_end"] == "flat"
    assert s["n_vertices"] == [t["n_vertices"].min(), t["n_vertices"].max()]
    assert s["wall_seconds"] == pytest.approx(t["seconds"].sum(), rel=1e-12)
    assert info["snapshots"] == list(range(0, 161, 20))
    assert info["config"] == data["config"] and info["resolved"]["edge_far"] == 0.5


def test_json_datasets_and_conventions_are_the_layout_tables(info):
    """Every dataset pattern info lists has the layout table's units and description as stored in the
    file (stored: true), every table entry is listed, and the conventions are the code's."""
    table = dataset_table()
    assert set(info["datasets"]) == set(table)
    for pattern, entry in info["datasets"].items():
        assert entry["stored"] is True
        assert (entry["units"], entry["description"]) == (table[pattern].units, table[pattern].description)
    assert info["datasets"]["snapshots/<step>/tags"]["count"] == 9
    assert info["datasets"]["trajectory/R"]["shape"] == [161, 3, 3]
    assert info["conventions"] == CONVENTIONS


def test_text_is_for_a_person(small_fall, info):
    """The text form names the status and events with their heights, gives the force extremes with
    their units, the final orientation class, and one line per dataset with units in brackets."""
    proc = run_sqfilm(["info", "fall.h5"], small_fall.parent)
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    assert text.startswith("fall.h5: run file, status detached")
    s = info["summary"]
    assert f"attach at step {s['attach_step']} (z0 = {s['attach_z']:.6g})" in text
    assert f"detach at step {s['detach_step']} (z0 = {s['detach_z']:.6g})" in text
    assert f"{s['Fn_z'][0]:.5g} .. {s['Fn_z'][1]:.5g} [gamma r_s]" in text
    assert "[rad]: flat" in text
    assert "edge_far = 0.5*" in text  # a default filled in, marked
    for pattern, entry in info["datasets"].items():
        assert any(line.strip().startswith(pattern) and f"[{entry['units']}] {entry['description']}" in line
                   for line in text.splitlines()), pattern


def test_a_file_that_is_not_a_run_is_one_line_exit_2(tmp_path, assert_one_line_error):
    (tmp_path / "notes.h5").write_text("not HDF5\n")
    assert_one_line_error(run_sqfilm(["info", "notes.h5"], tmp_path), "notes.h5")
    assert_one_line_error(run_sqfilm(["info", "missing.h5"], tmp_path), "missing.h5")
