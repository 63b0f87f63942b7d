"""Fault injection into the run-file writer: a fall killed by SIGKILL at seeded random points of its
steps, inside HDF5's own writes included, leaves a file that reads, resumes, and then equals the
uninterrupted run (or no file at all, when the kill came before the file was first published).

Two injectors, both seeded:

* at the system-call level: a small preloaded library (compiled here from ``_SHIM``) counts the
  ``write``/``pwrite`` calls into the run's directory (the file and its temporary versions) and
  sends SIGKILL to its own process before the N-th, after it, or half-way through it (a torn
  write). These are the points between HDF5's metadata writes, where a kill broke files before;
* at the Python level: SIGKILL from inside h5py's dataset writes, attribute writes and flushes,
  and the rename that publishes a new version of the file.

"Equals" includes: no temporary file of the killed writer is left once the run is resumed.

Each killed run happens in a fork of one driver process (so the imports are paid once); the fall is
short (the sphere on a coarse mesh, 16 steps with attachment at step 4, a snapshot every 5 steps,
room for 8 rows at a time so that the rows' room grows twice)."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import sqfilm  # noqa: E402

#: the directory holding the sqfilm this interpreter imports (the installed package, or the source
#: tree on PYTHONPATH): subprocesses must run the same one, with its compiled core
PYTHON_DIR = Path(sqfilm.__file__).resolve().parent.parent

_SHIM = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

static long n_writes = 0, kill_at = -1;
static int kill_mode = 0; /* 0: before the write, 1: after it, 2: after half of it */
static char prefix[4096], log_path[4096];

void fault_set(const char *dir, const char *log) {
  strncpy(prefix, dir, sizeof prefix - 1);
  strncpy(log_path, log, sizeof log_path - 1);
  n_writes = 0;
}
void fault_arm(long at, int mode) { kill_at = at; kill_mode = mode; }
long fault_count(void) { return n_writes; }

typedef ssize_t (*pwrite_t)(int, const void *, size_t, off_t);
typedef ssize_t (*write_t)(int, const void *, size_t);

static int in_dir(int fd, char *name, size_t size) {
  char link[64];
  if (!prefix[0]) return 0;
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  ssize_t n = readlink(link, name, size - 1);
  if (n < 0) return 0;
  name[n] = 0;
  return strncmp(name, prefix, strlen(prefix)) == 0;
}

static ssize_t hook(int fd, const void *buf, size_t count, off_t off, int positional) {
  static pwrite_t real_pwrite = 0;
  static write_t real_write = 0;
  char name[4096];
  if (!real_pwrite) real_pwrite = (pwrite_t)dlsym(RTLD_NEXT, "pwrite64");
  if (!real_write) real_write = (write_t)dlsym(RTLD_NEXT, "write");
  if (in_dir(fd, name, sizeof name) && ++n_writes == kill_at) {
    int log = open(log_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (log >= 0) {
      char line[4200];
      int len = snprintf(line, sizeof line, "%s %ld %zu\n", name, (long)off, count);
      real_write(log, line, len);
      close(log);
    }
    if (kill_mode == 2 && count > 1) {
      if (positional) real_pwrite(fd, buf, count / 2, off); else real_write(fd, buf, count / 2);
    } else if (kill_mode == 1) {
      if (positional) real_pwrite(fd, buf, count, off); else real_write(fd, buf, count);
    }
    raise(SIGKILL);
  }
  return positional ? real_pwrite(fd, buf, count, off) : real_write(fd, buf, count);
}

ssize_t pwrite64(int fd, const void *buf, size_t count, off_t off) { return hook(fd, buf, count, off, 1); }
ssize_t pwrite(int fd, const void *buf, size_t count, off_t off) { return hook(fd, buf, count, off, 1); }
ssize_t write(int fd, const void *buf, size_t count) { return hook(fd, buf, count, 0, 0); }
"""

_DRIVER = textwrap.dedent(r"""
    import ctypes, json, os, random, shutil, signal, sys
    import numpy as np
    import sqfilm
    import sqfilm.io.h5io as h5io
    from sqfilm.engine.fall import resume, simulate
    from sqfilm.io.h5io import load, load_checkpoint

    work, seed, points, level = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    h5io.ROW_CAPACITY = 8  # the rows' room grows (one replacement of the file) at rows 8 and 16
    CFG = sqfilm.Config(lam=2, edge=0.3, epsilon=0.005, z0=6.05, max_steps=16, snapshot_every=5)

    def fresh(name):
        d = os.path.join(work, name)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        return d

    shim = None
    if level == "syscall":
        shim = ctypes.CDLL(os.environ["SQFILM_SHIM"])
        shim.fault_set.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
        shim.fault_arm.argtypes = [ctypes.c_long, ctypes.c_int]
        shim.fault_count.restype = ctypes.c_long

    ref_dir = fresh("reference")
    ref = os.path.join(ref_dir, "run.h5")
    if shim is not None:
        shim.fault_set((ref_dir + "/").encode(), os.path.join(work, "unused.log").encode())
    simulate(CFG, out=ref, progress=False)
    reference = load(ref)
    total = shim.fault_count() if shim is not None else 0

    def killed_run(arm):
        d = fresh("killed")
        path = os.path.join(d, "run.h5")
        log = os.path.join(work, "kill.log")
        if os.path.exists(log):
            os.remove(log)
        pid = os.fork()
        if pid == 0:
            try:
                arm(d, log)
                simulate(CFG, out=path, progress=False)
            finally:
                os._exit(0)
        _, status = os.waitpid(pid, 0)
        where = open(log).read().split() if os.path.exists(log) else []
        return d, path, os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL, where

    def check(path):
        if not os.path.exists(path):
            return {"outcome": "no file"}
        n = len(load(path)["trajectory"]["step"])
        resume(path, progress=False)
        a, b = load(path), reference
        diff = max(float(np.abs(a["trajectory"][k] - b["trajectory"][k]).max())
                   for k in ("centre", "R", "Fn", "Fp", "taun", "taup", "area", "dp", "volume_lower"))
        leftovers = [n for n in os.listdir(os.path.dirname(path)) if n.endswith(".part")]
        same = (not leftovers and a["status"] == b["status"] and a["events"] == b["events"]
                and np.array_equal(a["trajectory"]["step"], b["trajectory"]["step"])
                and sorted(a["snapshots"]) == sorted(b["snapshots"])
                and load_checkpoint(path)["step"] == int(b["trajectory"]["step"][-1]))
        return {"outcome": "equal" if same and diff <= 1e-9 else "different", "rows_before": n, "diff": diff}

    rng = random.Random(seed)
    if level == "syscall":
        if points > 0:
            chosen = [(rng.randint(1, total), rng.randint(0, 2)) for _ in range(points)]
        else:  # every write, every way
            chosen = [(at, mode) for at in range(1, total + 1) for mode in (0, 1, 2)]

        def arming(at, mode):
            return lambda d, log: (shim.fault_set((d + "/").encode(), log.encode()), shim.fault_arm(at, mode))
    else:
        import h5py
        calls = {"dataset write": (h5py.Dataset, "__setitem__"), "attribute write": (h5py.AttributeManager, "modify"),
                 "flush": (h5py.File, "flush"), "rename": (os, "replace")}

        def hook_all(on_call):
            saved = {}
            for name, (owner, attr) in calls.items():
                real = saved[name] = getattr(owner, attr)

                def hooked(*args, _real=real, _name=name, **kwargs):
                    on_call(_name, False)
                    result = _real(*args, **kwargs)
                    on_call(_name, True)
                    return result

                setattr(owner, attr, hooked)
            return saved

        counts = dict.fromkeys(calls, 0)
        saved = hook_all(lambda name, after: counts.__setitem__(name, counts[name] + (not after)))
        simulate(CFG, out=os.path.join(fresh("counting"), "run.h5"), progress=False)
        for name, (owner, attr) in calls.items():
            setattr(owner, attr, saved[name])
        chosen = [(name, rng.randint(1, counts[name]), rng.randint(0, 1))
                  for name in (rng.choice(sorted(calls)) for _ in range(points))]

        def arming(name, nth, after):
            def arm(d, log):
                seen = dict.fromkeys(calls, 0)

                def on_call(call, is_after):
                    if not is_after:
                        seen[call] += 1
                    if call == name and seen[call] == nth and is_after == bool(after):
                        with open(log, "w") as stream:
                            stream.write(f"{name} {'after' if after else 'before'}")
                        os.kill(os.getpid(), signal.SIGKILL)

                hook_all(on_call)
            return arm

    print(json.dumps({"total_writes": total, "reference_rows": len(reference["trajectory"]["step"]),
                      "reference_events": reference["events"]}), flush=True)
    for point in chosen:
        d, path, killed, where = killed_run(arming(*point))
        if shim is not None:
            shim.fault_arm(-1, 0)
        try:
            result = check(path)
        except Exception as exc:  # the property under test: this must not happen
            result = {"outcome": f"{type(exc).__name__}: {exc}"}
        result.update(point=list(point), killed=killed, where=where)
        print(json.dumps(result), flush=True)
""")


def _compile_shim(tmp_path) -> Path:
    compiler = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if compiler is None or not sys.platform.startswith("linux"):
        pytest.skip("the system-call injector needs Linux and a C compiler (the C++ build needs one anyway)")
    source = tmp_path / "shim.c"
    source.write_text(_SHIM)
    library = tmp_path / "shim.so"
    subprocess.run([compiler, "-O2", "-shared", "-fPIC", "-o", str(library), str(source), "-ldl"], check=True,
                   capture_output=True)
    return library


def _drive(tmp_path, level, seed, points, shim=None):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(PYTHON_DIR), os.environ.get("PYTHONPATH", "")]))
    if shim is not None:
        env.update(LD_PRELOAD=str(shim), SQFILM_SHIM=str(shim))
    script = tmp_path / "driver.py"
    script.write_text(_DRIVER)
    proc = subprocess.run([sys.executable, str(script), str(tmp_path), str(seed), str(points), level], env=env,
                          capture_output=True, text=True, timeout=900 if points else 24 * 3600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [json.loads(line) for line in proc.stdout.splitlines()]
    return lines[0], lines[1:]


def _assert_every_kill_recovers(results):
    for r in results:
        assert r["killed"], r  # the injector fired: the process died by SIGKILL at that point
        assert r["outcome"] in ("equal", "no file"), r
    return sum(r["outcome"] == "equal" for r in results)


#: SQFILM_FAULT_POINTS=all kills at every write, in each of the three ways (about 1500 kills; an hour).
_POINTS = os.environ.get("SQFILM_FAULT_POINTS", "24")


def test_sigkill_between_hdf5_writes_never_loses_the_run(tmp_path):
    """24 seeded kill points among the run's write calls (before, after or half-way through a
    write): every file left reads, resumes and equals the uninterrupted run (steps, events,
    snapshots, status; every quantity to 1e-9, measured 0: the film is the checkpointed mesh); a
    kill before the file is first published leaves none (the next run simply starts). Kills land
    both in the file's in-place writes and in its temporary versions."""
    shim = _compile_shim(tmp_path)
    points = 0 if _POINTS == "all" else int(_POINTS)
    info, results = _drive(tmp_path, "syscall", seed=20240517, points=points, shim=shim)
    assert info["reference_rows"] == 16 and [k for k, _ in info["reference_events"]] == ["attach"]
    assert info["total_writes"] > 200  # the run's writes, among which the points are drawn
    recovered = _assert_every_kill_recovers(results)
    assert recovered >= 2 * len(results) // 3
    print(f"{len(results)} kills among {info['total_writes']} writes: {recovered} files resumed equal, "
          f"{len(results) - recovered} not yet published")
    places = {"temporary" if Path(r["where"][0]).name.startswith(".") else "in place" for r in results if r["where"]}
    assert places == {"temporary", "in place"}, places
    assert any(r["point"][1] == 2 for r in results)  # torn writes among them


def test_sigkill_inside_h5py_calls_never_loses_the_run(tmp_path):
    """12 seeded kills from inside h5py's dataset and attribute writes, its flushes and the rename
    that publishes a new version of the file, before or after the call: the same outcome."""
    info, results = _drive(tmp_path, "python", seed=7, points=12)
    assert _assert_every_kill_recovers(results) >= 8
    assert {r["point"][0] for r in results} >= {"dataset write", "attribute write", "flush"}
