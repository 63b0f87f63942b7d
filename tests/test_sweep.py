"""Sweeps: the studies' run lists, the uniform orientation sample and its classes, and
the sweep machinery — the same summary on a real Dask LocalCluster and on the process pool,
skipping finished runs, completing a killed sweep, surviving a failed run."""

import csv
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import sqfilm
from sqfilm.io.h5io import load
from sqfilm.core.rotations import euler_angles, uniform_rotations
from sqfilm.core.status import RunStatus, Status
from sqfilm.studies.catalogue import runs_of, select
from sqfilm.studies.outcomes import CLASS_TOL, ORIENTATIONS, class_fractions, classify, wilson_interval
from sqfilm.studies.sweep import plan, read_summary, run_sweep

# Reduced sweeps: the coarse mesh and four times the paper's step keep a run to a few seconds.
BASE = sqfilm.Config(edge=0.2, epsilon=0.005)
REDUCED = {
    "shape": ["lam02", "lam10"],
    "orientation": ["flat", "tilt_x_0.20pi"],
    "position": ["sphere_r0.250", "flat10_r0.125"],
    "random": ["random_000[01]"],
}


def _runs(kind):
    return select(runs_of(kind, BASE, n=2, seed=1), REDUCED[kind])


def _table(directory):
    """The summary without its timing column (wall time is the one thing allowed to differ)."""
    rows = read_summary(directory)
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


def _same_tables(a, b, rel=0.0):
    """Equal tables: value for value (rel = 0), or numbers to a relative ``rel``."""
    assert [r["name"] for r in a] == [r["name"] for r in b]
    for ra, rb in zip(a, b):
        for key in ra:
            va, vb = ra[key], rb[key]
            if isinstance(va, float) and math.isnan(va):
                assert math.isnan(vb), (ra["name"], key)
            elif rel and isinstance(va, float):
                assert va == pytest.approx(vb, rel=rel, abs=rel), (ra["name"], key, va, vb)
            else:
                assert va == vb, (ra["name"], key, va, vb)


# ---------------------------------------------------------------------- the studies
def test_the_studies_have_the_papers_runs():
    """10 shapes; 3 named + 4 single-axis + the 36 grid points minus the 5 that repeat flat and the
    single-axis runs = 38 orientations; 6 objects x 4 radii = 24 positions; N random."""
    base = sqfilm.Config()
    shape = runs_of("shape", base)
    assert [r.cfg.lam for r in shape] == list(range(2, 21, 2))
    orient = runs_of("orientation", base)
    assert len(orient) == 38 and len({(r.cfg.phi0, r.cfg.theta0) for r in orient}) == 38
    assert all(r.cfg.lam == 10 and r.cfg.x0 == 0 for r in orient)
    pos = runs_of("position", base)
    assert len(pos) == 24
    fractions = sorted({round(math.hypot(r.cfg.x0, r.cfg.y0) / base.r_c, 6) for r in pos})
    assert fractions == [0.125, 0.25, 0.375, 0.5]
    assert len(runs_of("random", base, n=7)) == 7
    for r in shape + orient + pos:  # each start is clear of the film (tilted cubes start higher)
        r.cfg.check_fall_start()
        assert r.cfg.z0 >= base.z0


def test_the_wetting_study_spans_30_to_150_degrees():
    """The sphere and the flat lam = 10 cube, centred, at 30, 45, ..., 150 degrees: 18 runs, the
    90-degree ones exactly at pi/2 (the paper's model, bit for bit) and the consistency correction
    kept only there (a base asking for it does not make the other angles invalid)."""
    runs = runs_of("wetting", sqfilm.Config(correction=True))
    assert len(runs) == 18
    assert sorted({r.cfg.lam for r in runs}) == [2, 10]
    degrees = sorted({round(math.degrees(r.cfg.contact_angle), 9) for r in runs})
    assert degrees == [30, 45, 60, 75, 90, 105, 120, 135, 150]
    for r in runs:
        assert r.cfg.correction == (r.cfg.contact_angle == math.pi / 2)
        assert r.cfg.phi0 == r.cfg.theta0 == r.cfg.x0 == 0.0
        r.cfg.check_fall_start()


@pytest.mark.parametrize("kind", ["tube", "foam"])
def test_falls_through_taller_tubes_get_proportionally_more_steps(kind):
    """A tube of several bubbles is a longer fall: every run of the tube and foam studies has at
    least max_steps * h / h_base steps (the base's budget is for its own height), and a base's own
    max_steps is never lowered; the six-film foam's 35 r_s tube gets 3.5 times the paper's 5000."""
    base = sqfilm.Config(max_steps=4000)
    runs = runs_of(kind, base, n=3)
    for r in runs:
        assert r.cfg.max_steps >= base.max_steps * r.cfg.h / base.h - 1, r.name
        assert r.cfg.max_steps >= base.max_steps, r.name
    if kind == "foam":
        six = [r for r in runs_of(kind, sqfilm.Config(), n=1) if r.cfg.films == 6]
        assert six and all(r.cfg.max_steps == 17500 for r in six)


def test_named_orientations_have_the_spec_alphas():
    """flat (pi/2, pi/2, 0), diagonal (pi/2, pi/4, pi/4), rotated all arccos(1/sqrt 3), to 1e-12."""
    by_name = {r.name: r.cfg for r in runs_of("orientation", sqfilm.Config())}
    expect = {"flat": (math.pi / 2, math.pi / 2, 0.0), "diagonal": (math.pi / 2, math.pi / 4, math.pi / 4),
              "rotated": (math.acos(1 / math.sqrt(3)),) * 3}
    for name, alpha in expect.items():
        got = np.arccos(np.clip(by_name[name].initial_rotation()[2], -1, 1))
        assert np.allclose(got, alpha, atol=1e-12), name
        assert classify(got) == name


def test_uniform_rotations_are_haar_distributed():
    """For Haar-uniform rotations the rotation angle w has density (1 - cos w)/pi, so E[cos w] = -1/2
    ... i.e. E[trace R] = 1 + 2 E[cos w] = 0, and every entry of R has mean 0 and variance 1/3.
    With 20000 samples the standard error of a mean is <= 0.006: we allow 0.03 (5 sigma)."""
    R = uniform_rotations(20000, seed=3)
    assert np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3)).max() < 1e-12
    assert np.allclose(np.linalg.det(R), 1.0, atol=1e-12)
    assert abs(np.trace(R, axis1=1, axis2=2).mean()) < 0.03
    assert np.abs(R.mean(axis=0)).max() < 0.03
    assert np.abs(R.var(axis=0) - 1 / 3).max() < 0.03
    # seeded: the same sample every time, a different one for another seed
    assert np.array_equal(uniform_rotations(5, 3), R[:5]) and not np.allclose(uniform_rotations(5, 4), R[:5])


def test_euler_angles_round_trip():
    """euler_angles inverts R = Rz(psi) Ry(theta) Rx(phi) to 1e-12 over random rotations."""
    for R in uniform_rotations(200, seed=5):
        phi, theta, psi = euler_angles(R)
        back = sqfilm.Config(phi0=phi, theta0=theta, psi0=psi).initial_rotation()
        assert np.abs(back - R).max() < 1e-12


def test_classify_uses_the_cubes_symmetry():
    """alpha and pi - alpha, and any order of the axes, are the same orientation; CLASS_TOL
    decides how near counts as there."""
    assert classify([0.0, math.pi / 2, math.pi / 2]) == "flat"
    assert classify([math.pi / 2, math.pi, math.pi / 2]) == "flat"
    assert classify([math.pi / 2 - 0.9 * CLASS_TOL, math.pi / 2, 0.9 * CLASS_TOL]) == "flat"
    assert classify([math.pi / 2, 3 * math.pi / 4, math.pi / 4]) == "diagonal"
    a = math.acos(1 / math.sqrt(3))
    assert classify([a, math.pi - a, a]) == "rotated"
    assert classify([0.3, 1.3, 1.4]) == "other"
    assert set(ORIENTATIONS) == {"flat", "diagonal", "rotated"}


def test_wilson_interval_matches_the_textbook_values():
    """Wilson 95 % intervals: 0/10 -> (0, 0.2775), 5/10 -> (0.2366, 0.7634) (Agresti & Coull 1998)."""
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-4)
    rows = [{"status": "detached", "class_end": c} for c in ["flat"] * 7 + ["diagonal", "other", "other"]]
    rows.append({"status": "failed: x", "class_end": "flat"})  # failed runs are not counted
    frac = class_fractions(rows)
    assert frac["flat"][0] == 7 and frac["flat"][1] == pytest.approx(0.7)
    assert sum(v[0] for v in frac.classes.values()) == 10 and frac.n == 10


def test_runs_stopped_at_max_steps_are_left_out_of_the_class_statistics():
    """A run that reached max_steps before detaching (status completed) has no final orientation:
    it is not in the sample of the fractions and intervals, and the result says how many were
    left out and why."""
    rows = [{"status": "detached", "class_end": c} for c in ["flat"] * 6 + ["other"] * 2]
    rows += [{"status": "completed", "class_end": "flat"}] * 3 + [{"status": "failed: x", "class_end": ""}]
    frac = class_fractions(rows)
    assert frac.n == 8 and frac["flat"][:2] == (6, 0.75)
    assert frac["flat"][2] == pytest.approx(wilson_interval(6, 8))
    assert frac.left_out == {"completed": 3, "failed": 1}
    assert frac.left_out_text() == "3 completed, 1 failed left out"


def test_select_names_a_pattern_that_matches_nothing():
    runs = runs_of("shape", sqfilm.Config())
    assert [r.name for r in select(runs, ["lam1*"])] == ["lam10", "lam12", "lam14", "lam16", "lam18"]
    with pytest.raises(ValueError, match="lam3"):
        select(runs, ["lam3"])


# ---------------------------------------------------------------------- the machinery
@pytest.fixture(scope="module")
def pool_sweeps(tmp_path_factory):
    root = tmp_path_factory.mktemp("pool")
    results = {}
    for kind in REDUCED:
        results[kind] = run_sweep(kind, _runs(kind), root / kind, base=BASE, workers=2)
    return root, results


def test_every_reduced_sweep_finishes(pool_sweeps):
    """Each run of each reduced sweep detaches and writes its file; the summary has one row each."""
    root, results = pool_sweeps
    for kind, result in results.items():
        assert [r["status"] for r in result.rows] == ["detached"] * len(REDUCED_NAMES[kind]), kind
        assert [r["name"] for r in read_summary(root / kind)] == REDUCED_NAMES[kind]
        for name in REDUCED_NAMES[kind]:
            assert load(root / kind / "runs" / f"{name}.h5")["status"] == "detached"


REDUCED_NAMES = {kind: [r.name for r in _runs(kind)] for kind in REDUCED}


def test_dask_local_cluster_gives_the_same_summary(pool_sweeps, tmp_path):
    """The same sweeps on a real dask.distributed LocalCluster (2 worker processes) give summary
    tables identical to the process pool's, value for value (the runs are deterministic)."""
    from dask.distributed import Client, LocalCluster

    root, _ = pool_sweeps
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        for kind in REDUCED:
            result = run_sweep(kind, _runs(kind), tmp_path / kind, base=BASE, scheduler=client)
            assert set(result.actions.values()) == {"start"}
            _same_tables(_table(tmp_path / kind), _table(root / kind))
        # the address form (what --scheduler takes) reaches the same cluster
        result = run_sweep("shape", _runs("shape"), tmp_path / "shape", base=BASE, scheduler=cluster.scheduler_address)
        assert set(result.actions.values()) == {"skip"}


def test_summary_h5_holds_the_csv_table(pool_sweeps):
    """summary.h5 has one dataset per column with the CSV's values (plain h5py)."""
    import h5py

    root, _ = pool_sweeps
    rows = read_summary(root / "shape")
    with h5py.File(root / "shape" / "summary.h5", "r") as f:
        assert list(f["name"].asstr()[...]) == [r["name"] for r in rows]
        assert np.array_equal(f["detach_z"][...], [r["detach_z"] for r in rows])
        assert np.array_equal(f["attach_step"][...], [r["attach_step"] for r in rows])


def test_sweep_to_pandas_is_the_summary_table(pool_sweeps):
    """Sweep.to_pandas() of a real sweep: one row per run indexed by name in the manifest's order,
    every summary column's value from summary.csv, the labels (group, orientation) as extra columns."""
    pd = pytest.importorskip("pandas")
    from sqfilm.analysis.rundata import Sweep
    from sqfilm.studies.outcomes import SUMMARY_COLUMNS

    root, _ = pool_sweeps
    df = Sweep(root / "orientation").to_pandas()
    rows = read_summary(root / "orientation")
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "name" and list(df.index) == [r["name"] for r in rows] == REDUCED_NAMES["orientation"]
    for row in rows:
        for column in SUMMARY_COLUMNS[1:]:
            value = df.loc[row["name"], column]
            if isinstance(row[column], float) and math.isnan(row[column]):
                assert math.isnan(value), column
            else:
                assert value == row[column], column
    assert list(df["group"]) == ["named", "single_axis"]
    assert list(df["orientation"]) == ["flat", "tilt 0.20pi"]
    assert df["lam"].dtype == np.int64 and df["detach_z"].dtype == np.float64


def test_rerunning_a_sweep_skips_finished_runs(pool_sweeps):
    """A second run of a finished sweep does no work: every run is skipped, files untouched."""
    root, _ = pool_sweeps
    kind = "position"
    mtimes = {p.name: p.stat().st_mtime_ns for p in (root / kind / "runs").iterdir()}
    result = run_sweep(kind, _runs(kind), root / kind, base=BASE, workers=2)
    assert set(result.actions.values()) == {"skip"}
    assert {p.name: p.stat().st_mtime_ns for p in (root / kind / "runs").iterdir()} == mtimes


def test_killed_sweep_completes_only_the_missing_runs(pool_sweeps, tmp_path):
    """Kill `sqfilm sweep` (SIGKILL to its process group) once its first run has finished: running
    it again skips the finished run, resumes the other from its checkpoint, and the table equals
    the uninterrupted sweep's to round-off (1e-9; measured 2e-16: the resumed run continues the
    same mesh)."""
    root, _ = pool_sweeps
    kind = "shape"
    args = [sys.executable, "-m", "sqfilm", "sweep", kind, "--edge", "0.2", "--epsilon", "0.005",
            "--select", *REDUCED[kind], "--workers", "1", "--out", "sw", "--quiet"]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    first = tmp_path / "sw" / "runs" / f"{REDUCED_NAMES[kind][0]}.h5"
    second = tmp_path / "sw" / "runs" / f"{REDUCED_NAMES[kind][1]}.h5"
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            try:
                if load(first)["status"] == "detached" and len(load(second)["trajectory"]["step"]) > 20:
                    break
            except (OSError, ValueError, KeyError):
                continue
        assert proc.poll() is None, "the sweep ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    runs = _runs(kind)
    assert plan(runs[0], first) == "skip" and plan(runs[1], second) == "resume"
    mtime = first.stat().st_mtime_ns
    result = run_sweep(kind, runs, tmp_path / "sw", base=BASE, workers=1)
    assert result.actions == {runs[0].name: "skip", runs[1].name: "resume"}
    assert first.stat().st_mtime_ns == mtime
    _same_tables(_table(tmp_path / "sw"), _table(root / kind), rel=1e-9)


def test_a_failed_run_does_not_stop_the_sweep(tmp_path):
    """A run whose solver fails (one iteration allowed) ends `failed: ...` in the table while the
    others finish; the command exits 1 naming it; a re-run retries it (and only it)."""
    runs = _runs("shape")
    bad = type(runs[0])(runs[0].name, runs[0].cfg.replace(max_solver_iterations=1), runs[0].labels)
    result = run_sweep("shape", [bad, runs[1]], tmp_path, base=BASE, workers=2)
    status = {r["name"]: r["status"] for r in result.rows}
    assert status[bad.name].startswith("failed: ") and status[runs[1].name] == "detached"
    assert result.failed == [bad.name]
    assert load(tmp_path / "runs" / f"{bad.name}.h5")["status"].startswith("failed: ")
    again = run_sweep("shape", [bad, runs[1]], tmp_path, base=BASE, workers=1)
    assert again.actions == {bad.name: "start", runs[1].name: "skip"}


@pytest.mark.parametrize("args, expected", [
    (["sweep", "shapes", "--out", "d"], "study"),
    (["sweep", "random", "--n", "0", "--out", "d"], "--n"),
    (["sweep", "shape", "--workers", "0", "--out", "d"], "--workers"),
    (["sweep", "shape", "--select", "lam3", "--out", "d"], "lam3"),
    (["sweep", "shape", "--lam", "3", "--out", "d"], "lam"),
    (["sweep", "shape", "--workers", "2", "--scheduler", "tcp://x:1", "--out", "d"], "--scheduler"),
])
def test_sweep_bad_input_is_one_line_exit_2(tmp_path, args, expected, assert_one_line_error):
    proc = subprocess.run([sys.executable, "-m", "sqfilm", *args], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert_one_line_error(proc, expected)
    assert not (tmp_path / "d").exists()


def test_sweep_command_prints_the_random_classes(tmp_path):
    """`sqfilm sweep random` ends with the class fractions and their 95 % intervals."""
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "sweep", "random", "--n", "1", "--edge", "0.2",
                           "--epsilon", "0.005", "--workers", "1", "--out", "r", "--quiet"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "95% CI" in proc.stdout and "flat" in proc.stdout
    with open(tmp_path / "r" / "summary.csv") as f:
        assert len(list(csv.DictReader(f))) == 1


def test_a_fall_must_start_clear_of_the_wall():
    """An object started within d_c of the wall (or the base) is refused before any work, with one
    line naming the position (a fall holds it at d_c from the tube, so it cannot start closer)."""
    from sqfilm.engine.fall import simulate

    cfg = sqfilm.Config(lam=2, edge=0.2, x0=4.0 - 1.0 - 0.02)  # 0.02 from the wall, d_c = 0.05
    with pytest.raises(ValueError, match=r"^x0, y0 must keep the object at least d_c = 0.05 from the tube wall"):
        simulate(cfg, progress=False)
    sqfilm.Config(lam=2, x0=4.0 - 1.0 - 0.06).check_fall_start()


def test_a_run_file_that_ended_at_the_wall_is_an_outcome_not_a_failure(tmp_path):
    """A run file from before the wall contact that ended within d_c of the wall (status 'failed:
    the object reached the tube wall ...') is an end of that model, not a solver failure: a sweep
    counts it as done and does not retry it."""
    from sqfilm.io.h5io import TrajectoryWriter

    cfg = sqfilm.Config(lam=2, edge=0.2, x0=2.5)
    run = type(_runs("shape")[0])("near_wall", cfg, {})
    (tmp_path / "runs").mkdir()
    (tmp_path / "sweep.json").write_text('{"kind": "shape"}')  # a shape sweep's directory, to complete
    path = tmp_path / "runs" / "near_wall.h5"
    with TrajectoryWriter(path, cfg, kind="run") as writer:
        writer.close("failed: the object reached the tube wall at step 0 (z0 = 6.2000, r_xy = 2.9800; "
                     "gap 0.0200 < d_c = 0.05)")
    assert plan(run, path) == "skip"
    result = run_sweep("shape", [run], tmp_path, base=cfg, workers=1)
    assert result.failed == [] and RunStatus.parse(result.rows[0]["status"]).kind is Status.REACHED_BOUNDARY


def test_a_failed_row_without_a_config_goes_into_the_summary(tmp_path):
    """The row of a run that died before anything could be read (no config) still writes into the
    summary table and reads back: integer columns get -1, not NaN."""
    from sqfilm.studies.sweep import failed_row, write_summary

    write_summary(tmp_path, [failed_row("lost", "worker died: killed")])
    (row,) = read_summary(tmp_path)
    assert row["name"] == "lost" and row["lam"] == -1 and row["status"] == "failed: worker died: killed"


def test_a_dead_worker_becomes_a_failed_row():
    """A worker that dies (a crash in the core, the OOM killer) gives its run a `failed: worker
    died` row instead of stopping the sweep; the next sweep retries it."""
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool

    from sqfilm.studies.sweep import result_or_failure

    future = Future()
    future.set_exception(BrokenProcessPool("a child process terminated abruptly"))
    row = result_or_failure(future, ("lam10", '{"lam": 10, "x0": 0.5}', "/nowhere/lam10.h5"))
    assert row["name"] == "lam10" and row["status"].startswith("failed: worker died: ")
    assert "\n" not in row["status"] and row["_action"] == "start"
    assert row["lam"] == 10 and row["x0"] == 0.5  # from the run's config, so the table can hold it
