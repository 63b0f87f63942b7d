"""Nothing lost, nothing overwritten: every command that writes files refuses an existing output
(exit 2, one line naming the option and the path) unless --force, never lets two of its outputs (or
an output and an input) be one file, refuses bad output paths before any work, and never lets two
writers share a run file; a file left by a killed writer blocks nothing.

The refusals run in-process through ``sqfilm.cli.main`` with the engine replaced by stand-ins that
fail the test if any work starts (the refusals come before it); the two-writer and kill cases use
real processes, since a lock is between processes."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sqfilm import cli
from sqfilm.core.config import Config
from sqfilm.io.h5io import TrajectoryWriter, load
from sqfilm.io.outputs import (FileLock, OutputError, OutputPlan, atomic_output, publish, remove_stale_temporaries,
                               temporary_name)

import sqfilm  # noqa: E402

#: the directory holding the sqfilm this interpreter imports (the installed package, or the source
#: tree on PYTHONPATH): subprocesses must run the same one, with its compiled core
PYTHON_DIR = Path(sqfilm.__file__).resolve().parent.parent


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(PYTHON_DIR)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def fingerprint(path: Path):
    """Bytes and modification time: a file 'left as it was' keeps both."""
    st = path.stat()
    return hashlib.sha256(path.read_bytes()).hexdigest(), st.st_mtime_ns, st.st_size


def snapshot_dir(directory: Path) -> dict:
    """Every file under ``directory`` (relative name -> fingerprint)."""
    return {str(p.relative_to(directory)): fingerprint(p) for p in sorted(directory.rglob("*")) if p.is_file()}


def row(i):
    R = np.eye(3)
    return {"step": i, "centre": np.array([0.0, 0.0, 6.2 - 0.01 * i]), "R": R, "alpha": np.array([1.5708, 1.5708, 0.0]),
            "Fn": np.zeros(3), "Fp": np.zeros(3), "taun": np.zeros(3), "taup": np.zeros(3), "area": 50.0 - i,
            "dp": 0.0, "volume_lower": 250.0, "contact_length": 0.0, "seconds": 0.01, "attached": False,
            "n_vertices": 3, "solver_iterations": 1,
            # a one-film tube without contact: no reaction, the film's columns those of the run
            "Fc": np.zeros(3), "tauc": np.zeros(3), "wall_reaction": 0.0, "base_reaction": 0.0,
            "film_state": np.zeros(1, np.int8), "film_height": np.full(1, 5.0), "film_area": np.full(1, 50.0 - i),
            "film_dp": np.zeros(1), "film_volume": np.full(1, 250.0), "film_contact_length": np.zeros(1),
            "film_Fn": np.zeros((1, 3)), "film_Fp": np.zeros((1, 3))}


def synthetic_run(path: Path, rows: int = 3, snapshot: bool = True) -> Path:
    """A small run file written by the real writer (no core needed)."""
    with TrajectoryWriter(path, Config(), kind="run") as w:
        for i in range(rows):
            w.append(row(i))
        if snapshot:
            w.snapshot(rows - 1, [[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [0.0, 1.0, 5.0]], [[0, 1, 2]])
    return path


@pytest.fixture
def no_work(monkeypatch):
    """Any equilibrium, probe, fall or resume fails the test: the checks must come before them."""
    from sqfilm.core import equilibria
    from sqfilm.engine import fall, probe

    def work(*args, **kwargs):
        raise AssertionError("work started although the outputs should have been refused first")

    for module, name in ((equilibria, "equilibrium"), (probe, "probe"), (probe, "descent_poses"), (fall, "simulate"),
                         (fall, "resume")):
        monkeypatch.setattr(module, name, work)


def one_line_exit_2(capsys, code, *words):
    out, err = capsys.readouterr()
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("sqfilm: error: "), err
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


# ---------------------------------------------------------------------- an existing output is refused
def _sweep_dir(path: Path, kind: str = "shape") -> Path:
    path.mkdir()
    (path / "sweep.json").write_text(json.dumps({"kind": kind, "base": {}, "runs": []}))
    return path


CASES = {
    # name: (files to create, command line, the option and path the line names)
    "run --out": (["victim.h5"], ["run", "--out", "victim.h5", "--quiet"], ("--out", "victim.h5")),
    "run's figure": (["victim.png"], ["run", "--out", "victim.h5", "--quiet"], ("victim.png", "--out")),
    "run --out a text file": (["notes.txt"], ["run", "--out", "notes.txt", "--quiet"], ("--out", "notes.txt")),
    "probe --out": (["victim.h5"], ["probe", "--z-from", "6.2", "--z-to", "5", "--dz", "0.1", "--out", "victim.h5"],
                    ("--out", "victim.h5")),
    "equilibrium --png": (["victim.h5"], ["equilibrium", "--png", "victim.h5"], ("--png", "victim.h5")),
    "export --out": (["victim.vtu"], ["export", "run.h5", "--out", "victim.vtu"], ("--out", "victim.vtu")),
    "export default --out": (["run_step2.vtu"], ["export", "run.h5"], ("run_step2.vtu",)),
    "plot --out DIR/figure": (["figs/run_fall.pdf"], ["plot", "run.h5", "--out", "figs"], ("run_fall.pdf", "--out")),
    "report --out": (["victim.md"], ["report", "sweeps", "--out", "victim.md"], ("--out", "victim.md")),
    "report's figure": (["figures/reproduction_shape_forces.png"], ["report", "sweeps", "--out", "r.md"],
                        ("reproduction_shape_forces.png",)),
    "sweep into another study's sweep": ([], ["sweep", "position", "--out", "sweeps/shape"], ("--out", "'shape'")),
    "sweep into a directory of other files": (["plain/summary.csv"], ["sweep", "shape", "--out", "plain"],
                                              ("--out", "summary.csv")),
}


@pytest.mark.parametrize("make, argv, words", CASES.values(), ids=CASES.keys())
def test_an_existing_output_is_refused_and_left_as_it_was(tmp_path, monkeypatch, capsys, no_work, make, argv, words):
    """Exit 2 with one line naming the option and the file; no file in the directory changes (bytes
    and mtime), none appears; nothing is computed (the engine stand-ins would fail the test)."""
    monkeypatch.chdir(tmp_path)
    synthetic_run(tmp_path / "run.h5")
    _sweep_dir(_sweep_dir(tmp_path / "sweeps") / "shape")
    for name in make:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes(b"precious data \x00\x01")
    before = snapshot_dir(tmp_path)
    code = cli.main(argv)
    one_line_exit_2(capsys, code, *words)
    assert snapshot_dir(tmp_path) == before


def test_force_replaces_an_existing_output(tmp_path, monkeypatch, capsys):
    """With --force the same command replaces the file (here export, which needs no core): the
    new file is the mesh, written whole."""
    monkeypatch.chdir(tmp_path)
    synthetic_run(tmp_path / "run.h5")
    (tmp_path / "victim.vtu").write_text("old")
    assert cli.main(["export", "run.h5", "--out", "victim.vtu", "--force"]) == 0
    assert (tmp_path / "victim.vtu").read_bytes().startswith(b"<?xml")
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


@pytest.mark.parametrize("argv, words", [
    (["run", "--out", "fig.png", "--quiet"], ("fig.png", "its figure", "same file")),
    (["run", "--config", "c.toml", "--out", "c.toml", "--force", "--quiet"], ("--config", "c.toml", "same file")),
    (["run", "--config", "c.toml", "--out", "./sub/../c.toml", "--force", "--quiet"], ("--config", "same file")),
    (["export", "run.h5", "--out", "run.h5", "--force"], ("run.h5",)),
], ids=["run's figure is its trajectory", "--out is the --config", "the same file by another name",
        "export over its run"])
def test_outputs_of_one_command_never_collide(tmp_path, monkeypatch, capsys, no_work, argv, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "c.toml").write_text("lam = 2\n")
    synthetic_run(tmp_path / "run.h5")
    before = snapshot_dir(tmp_path)
    one_line_exit_2(capsys, cli.main(argv), *words)
    assert snapshot_dir(tmp_path) == before


@pytest.mark.parametrize("out, words", [
    ("notes.txt/x.h5", ("--out", "notes.txt is not a directory")),
    ("missing/x.h5", ("--out", "missing does not exist")),
    ("a" * 300 + ".h5", ("--out", "303 bytes long", "255")),
    ("adir", ("--out", "is a directory")),
    ("/dev/null", ("--out", "/dev/null", "character device")),
], ids=["inside a file", "missing directory", "name too long", "a directory", "/dev/null"])
def test_bad_output_paths_are_refused_before_any_work(tmp_path, monkeypatch, capsys, no_work, out, words):
    """run and probe (even with --force): one line, exit 2, nothing written, nothing computed."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "adir").mkdir()
    before = snapshot_dir(tmp_path)
    for argv in (["run", "--out", out, "--force", "--quiet"],
                 ["probe", "--z-from", "6.2", "--z-to", "5", "--dz", "0.1", "--out", out, "--force"]):
        one_line_exit_2(capsys, cli.main(argv), *words)
    assert snapshot_dir(tmp_path) == before


def test_an_output_directory_is_made_with_its_parents_but_never_inside_a_file(tmp_path):
    """A directory output (a sweep's or the figures' --out) may name missing parents, as mkdir -p
    (making directories destroys nothing: the README's `sweep shape --out study/shape` works in an
    empty directory), while a file among its ancestors or a read-only ancestor is refused; the
    check itself creates nothing."""
    (tmp_path / "notes.txt").write_text("x")
    plan = OutputPlan()
    assert plan.directory(tmp_path / "study" / "shape", "--out") == tmp_path / "study" / "shape"
    assert not (tmp_path / "study").exists()
    with pytest.raises(OutputError, match="notes.txt is not a directory"):
        OutputPlan().directory(tmp_path / "notes.txt" / "a" / "b", "--out")
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        with pytest.raises(OutputError, match="is not writable"):
            OutputPlan().directory(ro / "a" / "b", "--out")


def test_a_directory_where_the_png_goes_is_refused(tmp_path, monkeypatch, capsys, no_work):
    """`equilibrium --png x.png` with a directory x.png, and `run --out x.h5` whose figure x.png is
    a directory: refused before the equilibrium or the fall."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.png").mkdir()
    one_line_exit_2(capsys, cli.main(["equilibrium", "--png", "x.png", "--force"]), "--png", "is a directory")
    one_line_exit_2(capsys, cli.main(["run", "--out", "x.h5", "--force", "--quiet"]), "x.png", "is a directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


def _read_only_directory_run(tmp_path, argv):
    """``argv`` run with a read-only directory ``ro``: chmod when not root, else a read-only tmpfs in
    a private mount namespace (root ignores permissions). None if neither can be set up."""
    ro = tmp_path / "ro"
    ro.mkdir()
    command = [sys.executable, "-m", "sqfilm", *argv]
    if os.geteuid() != 0:
        ro.chmod(0o555)
        try:
            return subprocess.run(command, cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120)
        finally:
            ro.chmod(0o755)
    unshare = "/usr/bin/unshare"
    if not os.path.exists(unshare):
        return None
    script = f"mount -t tmpfs -o ro,size=64k tmpfs {ro} && exec \"$@\""
    proc = subprocess.run([unshare, "--mount", "--propagation", "private", "sh", "-c", script, "sh", *command],
                          cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120)
    if proc.returncode != 2 and "mount" in proc.stderr and "sqfilm" not in proc.stderr:
        return None  # no permission to mount here
    return proc


@pytest.mark.parametrize("argv, words", [
    (["run", "--out", "ro/x.h5", "--quiet"], ("--out", "not writable")),
    (["probe", "--z-from", "6.2", "--z-to", "5", "--dz", "0.1", "--out", "ro/x.h5"], ("--out", "not writable")),
    (["equilibrium", "--png", "ro/x.png"], ("--png", "not writable")),
    (["plot", "run.h5", "--out", "ro"], ("--out", "not writable")),
    (["report", "sweeps", "--out", "ro/r.md"], ("--out", "not writable")),
], ids=["run", "probe", "equilibrium --png", "plot", "report"])
def test_a_read_only_directory_is_one_line_exit_2(tmp_path, argv, words, assert_one_line_error):
    synthetic_run(tmp_path / "run.h5")
    _sweep_dir(_sweep_dir(tmp_path / "sweeps") / "shape")
    proc = _read_only_directory_run(tmp_path, argv)
    if proc is None:
        pytest.skip("cannot make a read-only directory here (root without mount permission)")
    for word in words:
        assert_one_line_error(proc, word)


# ---------------------------------------------------------------------- two writers, dead writers
_SLOW_WRITER = """
import sys, time, numpy as np
sys.path.insert(0, {tests!r})
from test_outputs import row
from sqfilm.core.config import Config
from sqfilm.io.h5io import TrajectoryWriter
w = TrajectoryWriter({path!r}, Config(), kind="run")
for i in range({rows}):
    w.append(row(i))
    if i == 2:
        print("writing", flush=True)
    time.sleep({pause})
w.close("completed")
"""


def _start_writer(path: Path, rows: int, pause: float):
    code = _SLOW_WRITER.format(tests=str(Path(__file__).parent), path=str(path), rows=rows, pause=pause)
    proc = subprocess.Popen([sys.executable, "-c", code], env=_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "writing"
    finally:
        proc.stdout.close()  # it prints nothing more
    return proc


def test_a_second_writer_never_touches_the_first_ones_file(tmp_path, capsys, no_work, monkeypatch):
    """While one process writes run.h5, `run --out run.h5 --force`, `probe --out run.h5 --force`,
    `run --resume run.h5` and a TrajectoryWriter opened on it each fail at once with one line (the
    writer's pid named) and the file's bytes do not change; the first writer then finishes its 40
    rows, every one of them readable (the old failure: the second process truncated the file and the
    first died with 'bad local heap signature')."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "run.h5"
    writer = _start_writer(path, rows=40, pause=0.05)
    try:
        for argv, words in (
            (["run", "--out", "run.h5", "--force", "--quiet"], ("--out", "being written by another process")),
            (["probe", "--z-from", "6.2", "--z-to", "5", "--dz", "0.1", "--out", "run.h5", "--force"],
             ("--out", "being written")),
            (["run", "--resume", "run.h5", "--quiet"], ("run.h5", "being written")),
        ):
            line = one_line_exit_2(capsys, cli.main(argv), *words)
            assert f"pid {writer.pid}" in line
        with pytest.raises(OutputError, match="being written by another process"):
            TrajectoryWriter(path, Config(), kind="run", overwrite=True)
    finally:
        assert writer.wait(timeout=60) == 0
    data = load(path)
    assert data["status"] == "completed" and np.array_equal(data["trajectory"]["step"], np.arange(40))


def test_a_killed_writers_file_blocks_nothing(tmp_path, capsys, monkeypatch):
    """SIGKILL a writer half-way: its lock dies with it, so a new writer may replace the file at
    once (--force) and stale temporaries of the dead process are removed; the killed file reads
    with its finished rows and status running."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "run.h5"
    writer = _start_writer(path, rows=1000, pause=0.01)
    time.sleep(0.3)
    os.kill(writer.pid, signal.SIGKILL)
    writer.wait(timeout=60)
    data = load(path)
    assert data["status"] == "running" and len(data["trajectory"]["step"]) >= 3
    stale = tmp_path / f".run.h5.{writer.pid}-0badc0de.part"
    stale.write_text("left by a killed writer")
    w = TrajectoryWriter(path, Config(lam=4), kind="run", overwrite=True)
    w.append(row(0))
    w.close("stopped")
    assert not stale.exists()
    assert load(path)["config"]["lam"] == 4 and len(load(path)["trajectory"]["step"]) == 1


# ---------------------------------------------------------------------- the tools themselves
def test_atomic_output_never_replaces_unless_asked_and_cleans_up(tmp_path):
    """A file created by someone else between the checks and the rename survives (the rename is a
    no-replace link); an exception inside the block leaves no temporary and no half file."""
    target = tmp_path / "f.txt"
    with pytest.raises(OutputError, match="already exists"):
        with atomic_output(target) as tmp:
            tmp.write_text("mine")
            target.write_text("theirs")  # appears meanwhile
    assert target.read_text() == "theirs"
    with pytest.raises(RuntimeError):
        with atomic_output(tmp_path / "g.txt") as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]
    with atomic_output(target, overwrite=True) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"


def test_publish_never_replaces_a_device_or_a_directory(tmp_path):
    tmp = tmp_path / "t"
    tmp.write_text("x")
    (tmp_path / "d").mkdir()
    for target, words in (("/dev/null", "character device"), (tmp_path / "d", "directory")):
        with pytest.raises(OutputError, match=words):
            publish(tmp, target, overwrite=True)
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")


def test_plan_names_every_problem_with_its_option(tmp_path):
    (tmp_path / "a.h5").write_text("x")
    plan = OutputPlan(force=False)
    with pytest.raises(OutputError, match=r"^--out .*a\.h5 already exists"):
        plan.file(tmp_path / "a.h5", "--out")
    plan = OutputPlan(force=True)
    plan.input(tmp_path / "in.toml", "--config")
    plan.file(tmp_path / "a.h5", "--out")
    with pytest.raises(OutputError, match="same file"):
        plan.file(tmp_path / "a.h5", "--png")
    with pytest.raises(OutputError, match="--config"):
        plan.file(tmp_path / "in.toml", "--out")
    with pytest.raises(OutputError, match="NUL"):
        plan.file("a\0b", "--out")


def test_temporary_names_stay_short_and_stale_ones_go(tmp_path):
    long = tmp_path / ("n" * 250 + ".h5")
    assert len(temporary_name(long).name) < 150
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    stale = tmp_path / f".x.h5.{dead}-00aa.part"
    live = tmp_path / f".x.h5.{os.getpid()}-00bb.part"
    stale.write_text("")
    live.write_text("")
    assert remove_stale_temporaries(tmp_path / "x.h5") == [stale]
    assert live.exists()


def test_a_lock_is_exclusive_and_released(tmp_path):
    path = tmp_path / "f"
    path.write_text("x")
    lock = FileLock.acquire(path)
    with pytest.raises(OutputError, match="being written"):
        FileLock.acquire(path)
    lock.release()
    FileLock.acquire(path).release()


def test_force_never_replaces_a_file_another_process_writes(tmp_path, capsys, monkeypatch, no_work):
    """`equilibrium --png run.h5 --force`, or any file written whole over run.h5 with overwrite,
    while a run writes run.h5: refused (a rename over it would leave the run writing a file nobody
    can see)."""
    monkeypatch.chdir(tmp_path)
    writer = _start_writer(tmp_path / "run.h5", rows=40, pause=0.05)
    try:
        one_line_exit_2(capsys, cli.main(["equilibrium", "--png", "run.h5", "--force"]), "--png", "being written")
        with pytest.raises(OutputError, match="being written"):
            with atomic_output(tmp_path / "run.h5", overwrite=True) as tmp:
                tmp.write_text("not a run")
    finally:
        assert writer.wait(timeout=60) == 0
    assert len(load(tmp_path / "run.h5")["trajectory"]["step"]) == 40


def test_the_same_file_under_two_names_collides(tmp_path):
    (tmp_path / "a.toml").write_text("lam = 2\n")
    os.link(tmp_path / "a.toml", tmp_path / "b.h5")
    plan = OutputPlan(force=True)
    plan.input(tmp_path / "a.toml", "--config")
    with pytest.raises(OutputError, match="same file"):
        plan.file(tmp_path / "b.h5", "--out")


def test_a_reader_does_not_block_a_replacement_but_a_writer_does(tmp_path):
    """h5py readers (locking on) hold a shared lock: a file replaced whole under them is fine
    (they keep reading the old version), so only an exclusive lock (a writer's) stops --force; a
    writer that must lock the file itself is told that a reader has it open."""
    import h5py

    path = synthetic_run(tmp_path / "run.h5")
    with h5py.File(path, "r", locking=True):
        assert FileLock.holder_text(path) is None
        with atomic_output(path, overwrite=True) as tmp:
            tmp.write_text("replaced")
    assert path.read_text() == "replaced"
    synthetic_run(tmp_path / "other.h5")
    with h5py.File(tmp_path / "other.h5", "r", locking=True):
        with pytest.raises(OutputError, match="locks it for reading"):
            FileLock.acquire(tmp_path / "other.h5")
