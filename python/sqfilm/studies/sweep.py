"""Sweeps: many falls in parallel, one HDF5 file per run and a summary table.

Layout of a sweep directory::

    DIR/sweep.json          the study, its base config and every run's name and config
    DIR/runs/<name>.h5      one trajectory per run (the layout of ``sqfilm run``)
    DIR/summary.csv         one row per run (:data:`sqfilm.studies.outcomes.SUMMARY_COLUMNS`)
    DIR/summary.h5          the same table, one dataset per column

Running a sweep again is safe and cheap: a run whose file holds a finished fall of the same
config is skipped, an interrupted one (``running``/``stopped``) is resumed from its checkpoint, and
a failed one is run again from the start. A run that fails never stops the others; its status says
why. Work goes to a local process pool (``workers``) or to a Dask cluster (``scheduler``, an
address or a ``dask.distributed.Client``); the results do not depend on which.

Nothing outside the sweep is touched: a directory that holds another study's sweep, or files a
sweep would write without being a sweep, is refused unless ``force`` (:func:`check_sweep_directory`),
and that check, like connecting to the scheduler, comes before anything is written. One sweep
at a time per directory: the sweep holds a lock on its directory while it runs (a second one is
refused at once; the lock dies with its process), and the local workers die with the sweep's
process, however it ends (on Linux even by SIGKILL), so a sweep run again at once never meets a
run file still being written by an orphan.
"""

from __future__ import annotations

import csv
import ctypes
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, List, Optional, Sequence, Union

import numpy as np

from ..core.config import Config
from ..core.status import RunStatus, Status
from ..io.outputs import FileLock, OutputError, atomic_output
from .catalogue import Run
from .outcomes import SUMMARY_COLUMNS, outcome

__all__ = ["run_sweep", "SweepResult", "execute_run", "read_summary", "write_summary", "plan",
           "result_or_failure", "failed_row", "check_sweep_directory", "die_with_parent", "SWEEP_FILES",
           "RUN_LOCK_WAIT"]

#: What a sweep writes in its directory (besides runs/<name>.h5).
SWEEP_FILES = ("sweep.json", "summary.csv", "summary.h5", "runs")
#: How long a worker waits for a run file's lock (s): only a worker of a sweep that was just killed
#: can hold it (the directory lock keeps live sweeps apart), and it is dying.
RUN_LOCK_WAIT = 10.0


def _same_config(stored: dict, cfg: Config) -> bool:
    try:
        return Config.from_dict(stored) == cfg
    except ValueError:
        return False


def plan(run: Run, path: Path) -> str:
    """What a sweep does with ``run`` given its file: ``skip``, ``resume`` or ``start``.

    Parameters
    ----------
    run : Run
        The run.
    path : Path
        Its file.

    Returns
    -------
    str
        ``"skip"``, ``"resume"`` or ``"start"``.
    """
    from ..io.h5io import load

    if not path.exists():
        return "start"
    try:
        data = load(path)
    except (OSError, ValueError, KeyError):
        return "start"  # unreadable (killed while creating it): run it again
    if data.get("kind") != "run" or not _same_config(data["config"], run.cfg):
        return "start"
    status = RunStatus.parse(data["status"])
    if status.finished or status.kind is Status.REACHED_BOUNDARY:
        return "skip"  # done, or ended at the wall/base (deterministic: a retry ends there again)
    if status.resumable:
        return "resume"
    return "start"  # failed: retry from the start


def execute_run(name: str, cfg_json: str, path: str) -> dict:
    """Do one run of a sweep (in a worker process) and return its summary row.

    Never raises: an exception becomes the row's status ``failed: <message>`` (and the file's,
    when the run got as far as writing one).

    Parameters
    ----------
    name : str
        The run's name.
    cfg_json : str
        Its config as JSON (what crosses to the worker).
    path : str
        Its file.

    Returns
    -------
    dict
        The summary row, with the action taken (``_action``) and the wall time (``_wall``).
    """
    from ..engine.fall import resume, simulate
    from ..io.h5io import load

    p = Path(path)
    t0 = time.perf_counter()
    action = "start"
    try:
        cfg = Config.from_dict(json.loads(cfg_json))
        if p.exists():  # a worker of a sweep killed a moment ago may still be dying with the lock
            FileLock.acquire(p, wait=RUN_LOCK_WAIT).release()
        action = plan(Run(name, cfg), p)
        if action == "start":
            simulate(cfg, out=p, progress=False, overwrite=True)  # the sweep's own file: failed or stale
        elif action == "resume":
            resume(p, progress=False)
        row = outcome(name, load(p))
    except Exception as exc:  # one failed run must not stop the sweep
        row = failed_row(name, str(exc) or type(exc).__name__, cfg_json)
    row["_action"] = action
    row["_wall"] = time.perf_counter() - t0
    return row


@dataclass
class SweepResult:
    """The outcome of :func:`run_sweep`.

    Parameters
    ----------
    directory : Path
        The sweep directory.
    rows : list of dict
        Every run's summary row, in the order of the runs.
    actions : dict
        Run name -> ``"skip"``, ``"resume"`` or ``"start"``.
    """
    directory: Path
    rows: List[dict]
    actions: dict  # name -> "skip" / "resume" / "start"

    @property
    def failed(self) -> List[str]:
        """Runs that failed (solver failures; a run that ended at the wall or base is an outcome)."""
        return [r["name"] for r in self.rows if RunStatus.parse(r["status"]).failed]

    def counts(self) -> dict:
        """How many runs were skipped, resumed and started.

        Returns
        -------
        dict
            ``{"skip": int, "resume": int, "start": int}``.
        """
        out = {"skip": 0, "resume": 0, "start": 0}
        for a in self.actions.values():
            out[a] = out.get(a, 0) + 1
        return out


def _manifest(directory: Path, kind: str, base: Config, runs: Sequence[Run]) -> None:
    path = directory / "sweep.json"
    entries = {}
    if path.exists():  # a selection run later adds to the same directory
        try:
            old = json.loads(path.read_text())
            if old.get("kind") == kind:
                entries = {r["name"]: r for r in old.get("runs", [])}
        except ValueError:
            entries = {}
    for r in runs:
        entries[r.name] = {"name": r.name, "labels": r.labels, "config": r.cfg.to_dict()}
    doc = {"kind": kind, "base": base.to_dict(), "runs": list(entries.values())}
    with atomic_output(path, overwrite=True) as tmp:
        tmp.write_text(json.dumps(doc, indent=1, default=float))


def check_sweep_directory(directory: Union[str, Path], kind: str, force: bool = False) -> None:
    """Refuse (OutputError, one line) a ``directory`` a sweep of ``kind`` must not write into unless
    ``force``: one holding the sweep of another study, or files a sweep writes (summary.csv, ...)
    without being a sweep. A missing or empty directory, or a sweep of the same study (to complete
    it), is fine.

    Parameters
    ----------
    directory : str or Path
        The sweep directory.
    kind : str
        The study.
    force : bool, optional
        Skip the check.
    """
    directory = Path(directory)
    if not directory.is_dir() or force:
        return
    manifest = directory / "sweep.json"
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text())
            other = old.get("kind") if isinstance(old, dict) else None
        except (OSError, ValueError):
            other = None
        if other != kind:
            what = f"the {other!r} sweep" if other else "an unreadable sweep.json"
            raise OutputError(f"--out {directory} holds {what}, not a {kind!r} sweep; use another directory "
                              f"(or --force to add a {kind!r} sweep to it)")
        return
    found = [name for name in SWEEP_FILES if (directory / name).exists()]
    if found:
        raise OutputError(f"--out {directory} is not a sweep directory but holds {', '.join(found)}, which a sweep "
                          f"would overwrite; use another directory (or --force)")


def run_sweep(kind: str, runs: Sequence[Run], directory: Union[str, Path], base: Optional[Config] = None,
              workers: Optional[int] = None, scheduler=None, progress: bool = False,
              on_row: Optional[Callable[[dict], None]] = None, force: bool = False) -> SweepResult:
    """Run (or complete) the sweep of ``runs`` into ``directory``; returns every run's summary row.

    ``workers``: size of the local process pool (default: the number of cores). ``scheduler``: the
    address of a Dask scheduler (``tcp://...``) or a ``dask.distributed.Client``; then the runs go
    to that cluster instead. The summary files are rewritten after every finished run, so a sweep
    killed half-way leaves a table of what it finished. Before anything is written: the directory
    is checked (:func:`check_sweep_directory`; ``force`` skips it), the scheduler connected and the
    directory locked (another sweep in it: an OutputError).

    Parameters
    ----------
    kind : str
        The study (its name goes into ``sweep.json``).
    runs : sequence of Run
        The runs.
    directory : str or Path
        The sweep directory (created if missing).
    base : Config, optional
        The base config (stored in ``sweep.json``).
    workers : int, optional
        Size of the local process pool.
    scheduler : str or dask.distributed.Client, optional
        A Dask scheduler to run on instead.
    progress : bool, optional
        Whether to show a progress bar.
    on_row : callable, optional
        Called with each summary row as its run finishes.
    force : bool, optional
        Skip the check of the directory (:func:`check_sweep_directory`).

    Returns
    -------
    SweepResult
        The rows and what was done with each run.
    """
    directory = Path(directory).resolve()  # absolute: Dask workers may run elsewhere
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise ValueError("the runs of a sweep need distinct names")
    check_sweep_directory(directory, kind, force)
    client, own_client = None, False
    if scheduler is not None:  # connected before anything is written: a bad address leaves no file
        from dask.distributed import Client

        own_client = not isinstance(scheduler, Client)
        client = Client(scheduler) if own_client else scheduler
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with FileLock.acquire(directory, what=f"the sweep directory {directory}"):
            return _sweep(kind, runs, directory, base, workers, client, progress, on_row, names)
    finally:
        if own_client:
            client.close()


def _sweep(kind, runs, directory: Path, base, workers, client, progress, on_row, names) -> SweepResult:
    (directory / "runs").mkdir(exist_ok=True)
    _manifest(directory, kind, base or (runs[0].cfg if runs else Config()), runs)
    tasks = [(r.name, r.cfg.to_json(), str(directory / "runs" / f"{r.name}.h5")) for r in runs]
    done: dict = {}
    # rows of runs already in the table (an earlier selection) are kept
    previous = {row["name"]: row for row in read_summary(directory)} if (directory / "summary.csv").exists() else {}

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), unit="run", desc=kind)

    def finished(row: dict) -> None:
        done[row["name"]] = row
        previous[row["name"]] = row
        write_summary(directory, _ordered(previous, names))
        if bar is not None:
            bar.update(1)
            bar.set_postfix(last=row["name"], status=str(row["status"])[:20])
        if on_row is not None:
            on_row(row)

    try:
        if client is not None:
            _run_on_dask(tasks, client, finished)
        else:
            _run_on_pool(tasks, workers, finished)
    finally:
        if bar is not None:
            bar.close()
    rows = [done[n] for n in names]
    actions = {r["name"]: r.pop("_action") for r in rows}
    for r in rows:
        r.pop("_wall", None)
    write_summary(directory, _ordered(previous, names))
    return SweepResult(directory, rows, actions)


def _ordered(rows_by_name: dict, names: Sequence[str]) -> List[dict]:
    """This sweep's runs in its order, then rows kept from earlier selections, by name."""
    first = [rows_by_name[n] for n in names if n in rows_by_name]
    rest = [rows_by_name[n] for n in sorted(rows_by_name) if n not in set(names)]
    return first + rest


def die_with_parent(parent: int) -> None:
    """Worker initializer: the worker ends when the process ``parent`` (the sweep) does, however it
    ends. On Linux the kernel kills it (``prctl(PR_SET_PDEATHSIG, SIGKILL)``); everywhere a
    watchdog thread checks the parent once a second. A worker whose parent died before this
    runs ends at once.

    Parameters
    ----------
    parent : int
        The pid of the sweep.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # not glibc: the watchdog alone
            pass
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="sqfilm-parent-watchdog", daemon=True).start()


def _run_on_pool(tasks, workers: Optional[int], finished) -> None:
    workers = workers or multiprocessing.cpu_count()
    if workers == 1 or len(tasks) <= 1:
        for task in tasks:
            finished(execute_run(*task))
        return
    # spawn: a clean interpreter per worker (the parent may hold HDF5 handles and threads)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=die_with_parent, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(execute_run, *task): task for task in tasks}
        for future in as_completed(futures):
            finished(result_or_failure(future, futures[future]))
    except BaseException:  # Ctrl-C: drop the runs not started; the running ones stop with it
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def failed_row(name: str, reason: str, cfg_json: Optional[str] = None) -> dict:
    """The summary row of a run that produced no trajectory to summarise (its config columns from
    ``cfg_json`` where it can be read).

    Parameters
    ----------
    name : str
        The run's name.
    reason : str
        Why it failed.
    cfg_json : str, optional
        Its config as JSON.

    Returns
    -------
    dict
        A summary row with status ``failed: <reason>``.
    """
    row = {key: float("nan") for key in SUMMARY_COLUMNS}
    row.update(name=name, status=RunStatus(Status.FAILED, reason).text, lam=-1, steps=0, attach_step=-1,
               detach_step=-1, class_start="", class_end="", seconds=0.0)
    try:
        cfg = json.loads(cfg_json) if cfg_json is not None else {}
    except ValueError:
        cfg = {}
    if isinstance(cfg, dict):
        row.update({k: cfg[k] for k in ("lam", "phi0", "theta0", "psi0", "x0", "y0", "edge") if k in cfg})
    return row


def result_or_failure(future, task) -> dict:
    """The run's summary row, or a failed row if its worker died (a crash in the core, the OOM
    killer): one lost worker must not stop the sweep, and a re-run retries the run.

    Parameters
    ----------
    future : concurrent.futures.Future or dask Future
        The run's future.
    task : tuple
        ``(name, cfg_json, path)`` of the run.

    Returns
    -------
    dict
        Its summary row.
    """
    try:
        return future.result()
    except Exception as exc:  # BrokenProcessPool, dask's KilledWorker, ...
        row = failed_row(task[0], "worker died: " + (str(exc) or type(exc).__name__), task[1])
        row.update(_action="start", _wall=0.0)
        return row


def _run_on_dask(tasks, client, finished) -> None:
    from dask.distributed import as_completed as dask_completed

    names, cfgs, paths = zip(*tasks) if tasks else ((), (), ())
    # pure=False: a run is an action with a file as its result, never to be deduplicated
    futures = client.map(execute_run, names, cfgs, paths, pure=False)
    task_of = {f.key: t for f, t in zip(futures, tasks)}
    for future in dask_completed(futures):
        finished(result_or_failure(future, task_of[future.key]))


# ---------------------------------------------------------------------- the summary table
_INT_COLUMNS = ("lam", "steps", "attach_step", "detach_step")
_STR_COLUMNS = ("name", "status", "class_start", "class_end")


def write_summary(directory: Union[str, Path], rows: Sequence[dict]) -> None:
    """``summary.csv`` and ``summary.h5`` (written to temporary files, then renamed into place,
    so a reader never sees half a table).

    Parameters
    ----------
    directory : str or Path
        The sweep directory.
    rows : sequence of dict
        The summary rows.
    """
    import h5py

    directory = Path(directory)
    with atomic_output(directory / "summary.csv", overwrite=True) as tmp:
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(SUMMARY_COLUMNS)
            for row in rows:
                w.writerow([_cell(row.get(c)) for c in SUMMARY_COLUMNS])
    with atomic_output(directory / "summary.h5", overwrite=True) as tmp:
        with h5py.File(tmp, "w") as f:
            for c in SUMMARY_COLUMNS:
                values = [row.get(c) for row in rows]
                if c in _STR_COLUMNS:
                    f.create_dataset(c, data=np.array([str(v) for v in values], dtype=h5py.string_dtype()))
                elif c in _INT_COLUMNS:
                    f.create_dataset(c, data=np.array([int(v) for v in values], dtype=np.int64))
                else:
                    f.create_dataset(c, data=np.array([float(v) for v in values], dtype=np.float64))


def _cell(value) -> str:
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else "nan"
    return str(value)


def read_summary(directory_or_file: Union[str, Path]) -> List[dict]:
    """The rows of ``summary.csv`` with numbers as numbers.

    Parameters
    ----------
    directory_or_file : str or Path
        The sweep directory or its ``summary.csv``.

    Returns
    -------
    list of dict
        The rows.
    """
    path = Path(directory_or_file)
    if path.is_dir():
        path = path / "summary.csv"
    rows = []
    with open(path, newline="") as f:
        for raw in csv.DictReader(f):
            row = {}
            for key, text in raw.items():
                if key in _STR_COLUMNS:
                    row[key] = text or ""
                elif key in _INT_COLUMNS:
                    row[key] = int(text) if text not in (None, "") else -1
                else:
                    row[key] = float(text) if text not in (None, "") else float("nan")
            rows.append(row)
    return rows
