"""A sweep writes nothing before its inputs and its scheduler are checked, keeps a second sweep out
of its directory, and takes its workers with it when its process is killed (SIGKILL, which it cannot
catch): an immediate re-run finds no orphan holding a run file and completes the sweep."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import sqfilm  # noqa: E402

#: the directory holding the sqfilm this interpreter imports (the installed package, or the source
#: tree on PYTHONPATH): subprocesses must run the same one, with its compiled core
PYTHON_DIR = Path(sqfilm.__file__).resolve().parent.parent
SWEEP = ["sweep", "shape", "--select", "lam02", "lam04", "--edge", "0.3", "--epsilon", "0.005", "--quiet"]
# The same sweep with five times the steps: its falls must outlast the checks made while they run
# (at ε = 0.005 the warm solver finishes the sphere's fall before the sweep is killed).
LONG_SWEEP = [*SWEEP[:-3], "--epsilon", "0.001", "--quiet"]


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(PYTHON_DIR)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env.update(extra)
    return env


def sqfilm(args, cwd, **kwargs):
    return subprocess.run([sys.executable, "-m", "sqfilm", *args], cwd=cwd, env=_env(), capture_output=True,
                          text=True, timeout=300, **kwargs)


@pytest.mark.parametrize("address", ["not a url", "http://host:8786", "tcp://", "tcp://host:port"])
def test_a_bad_scheduler_address_writes_nothing(tmp_path, address, assert_one_line_error):
    proc = sqfilm([*SWEEP, "--scheduler", address, "--out", "d"], tmp_path)
    assert_one_line_error(proc, "--scheduler")
    assert list(tmp_path.iterdir()) == []


def test_an_unreachable_scheduler_writes_nothing(tmp_path):
    """A well-formed address nobody answers at: the sweep connects before it writes, so it fails
    (exit 1, one line naming the address) with no sweep directory left behind."""
    pytest.importorskip("dask.distributed")
    proc = subprocess.run([sys.executable, "-m", "sqfilm", *SWEEP, "--scheduler", "tcp://127.0.0.1:9", "--out", "d"],
                          cwd=tmp_path, env=_env(DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="2s"),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith("sqfilm: error: cannot run the sweep on tcp://127.0.0.1:9"), proc.stderr
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def _children(pid):
    """The pids whose parent is ``pid`` (from /proc)."""
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.append(int(entry.name))
    return kids


def _alive(pid):
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_die_with_a_killed_sweep_and_a_rerun_completes_it(tmp_path, assert_one_line_error):
    """Two workers running two falls; SIGKILL to the sweep's main process only (not its group):
    both workers are gone within 5 s (their parent-death signal, else their watchdog), a second
    sweep started meanwhile was refused (one line: the directory is taken), and the same command
    run at once completes the sweep: no run fails on a lock, both files end detached."""
    from sqfilm.io.h5io import load

    proc = subprocess.Popen([sys.executable, "-m", "sqfilm", *LONG_SWEEP, "--workers", "2", "--out", "sw"], cwd=tmp_path,
                            env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    files = [tmp_path / "sw" / "runs" / f"{name}.h5" for name in ("lam02", "lam04")]
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            try:
                if all(len(load(f)["trajectory"]["step"]) > 5 for f in files):
                    break
            except ValueError:  # not there yet
                continue
        assert proc.poll() is None, "the sweep ended before it could be killed: " + proc.stderr.read()
        second = sqfilm([*LONG_SWEEP, "--workers", "1", "--out", "sw"], tmp_path)
        assert_one_line_error(second, "being written by another process")
        workers = [p for p in _children(proc.pid) if _alive(p)]
        assert len(workers) >= 2, workers  # the two pool workers (and multiprocessing's resource tracker)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        gone_by = time.monotonic() + 5.0
        while time.monotonic() < gone_by and any(_alive(p) for p in workers):
            time.sleep(0.05)
        assert not [p for p in workers if _alive(p)], "workers outlived their sweep"
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()
    assert {load(f)["status"] for f in files} == {"running"}
    again = sqfilm([*LONG_SWEEP, "--workers", "2", "--out", "sw"], tmp_path)
    assert again.returncode == 0, again.stderr
    assert "2 resumed" in again.stdout and "0 failed" in again.stdout, again.stdout
    assert {load(f)["status"] for f in files} == {"detached"}
