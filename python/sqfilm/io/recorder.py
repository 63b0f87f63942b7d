"""The rows of a probe or a fall as they are made: in memory, in the HDF5 file, on the progress bar."""

from __future__ import annotations

import contextlib
import signal
import threading
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np

from ..core.config import Config
from ..core.rotations import orientation_angles
from ..core.status import RunStatus, Status

__all__ = ["Recorder", "Trajectory", "sigint_deferred"]


@contextlib.contextmanager
def sigint_deferred():
    """Hold back Ctrl-C (SIGINT) until the block is done, then raise it: the writes of one step are
    not torn apart by an interrupt. Only the main thread can handle signals; elsewhere (a Dask
    worker thread) this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        # None: a handler installed outside Python, which cannot be put back; the default instead
        signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)
    if caught and previous is not signal.SIG_IGN:
        if callable(previous):
            previous(signal.SIGINT, None)
        else:  # SIG_DFL or a handler installed outside Python: Python's meaning of Ctrl-C
            raise KeyboardInterrupt


@dataclass
class Trajectory:
    """A probe's or a fall's status, events [(kind, step)] and rows (dicts of the run-file fields)."""

    status: RunStatus = field(default_factory=lambda: RunStatus(Status.RUNNING))
    events: List[Tuple[str, int]] = field(default_factory=list)
    rows: List[dict] = field(default_factory=list)


class Recorder:
    """Collects the rows of a probe or a fall: the Trajectory in memory, the HDF5 file (one
    flushed row per pose, events, snapshots every ``snapshot_every`` steps) and the progress bar.

    A context manager: the file is closed with the trajectory's status however the loop ends, and
    an interrupt leaves status ``stopped``.
    """

    def __init__(self, cfg: Config, kind: str, out=None, progress: bool = False, total: Optional[int] = None,
                 snapshot_every: int = 0, append: bool = False, checkpoint: bool = False):
        self.traj = Trajectory()
        self.snapshot_every = snapshot_every
        self.checkpoint = checkpoint
        self.writer = None
        self.bar = None
        # A fall's length is not known in advance (it ends when the film detaches): its bar counts
        # steps and shows z0, without a total or an estimate of the time left.
        if progress:  # before the file: nothing can fail between opening the file and __enter__
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="pose" if kind == "probe" else "step", desc=kind)
        if out is not None:
            from .h5io import TrajectoryWriter, load

            if append:
                # a resumed run: the rows on disk are part of the trajectory this run returns
                data = load(out)
                rows = data["trajectory"]
                self.traj.rows = [{name: rows[name][i] for name in rows} for i in range(len(rows["step"]))]
                last = int(rows["step"][-1]) if len(rows["step"]) else -1
                self.traj.events = [(k, s) for k, s in data["events"] if s <= last]
                self.writer = TrajectoryWriter.reopen(out, cfg)
            else:
                self.writer = TrajectoryWriter(out, cfg, kind=kind)
        if self.bar is not None and self.traj.rows:
            self.bar.update(len(self.traj.rows))

    def record(self, step: int, centre, R, res, tracker) -> dict:
        """Record the step ``res`` (a :class:`~sqfilm.engine.tracker.StepResult`) of ``tracker``'s
        film at the pose (``centre``, ``R``); returns the row."""
        f = res.forces
        row = dict(step=step, centre=np.array(centre, float), R=np.array(R, float),
                   alpha=orientation_angles(R), Fn=f.Fn, Fp=f.Fp, taun=f.taun, taup=f.taup,
                   area=res.area, dp=res.dp, volume_lower=res.volume_lower,
                   contact_length=f.contact_length, attached=res.attached,
                   n_vertices=tracker.film.n_vertices, solver_iterations=res.iterations,
                   seconds=res.seconds)
        self.traj.rows.append(row)
        if res.event:
            self.traj.events.append((res.event, step))
        if self.writer is not None:
            with sigint_deferred():  # a step's row, event and checkpoint land together or not at all
                # Everything of a step before its row: a kill in between leaves the previous step
                # complete (reopen drops events and snapshots newer than the last row, and the
                # other checkpoint slot still holds the previous film).
                if self.checkpoint:
                    film = tracker.film
                    self.writer.checkpoint(step, tracker.state.value, film.vertices, film.faces, film.tags, film.dp,
                                           film.object_below, film.cone_reference)
                if res.event:
                    self.writer.event(res.event, step)
                if self.snapshot_every and step % self.snapshot_every == 0:
                    self.writer.snapshot(step, tracker.film.vertices, tracker.film.faces)
                self.writer.append(row)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(z0=f"{centre[2]:.3f}", state=tracker.state.value, Fnz=f"{f.Fn[2]:+.3f}")
        return row

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            self.traj.status = RunStatus(Status.STOPPED)
        elif exc_type is not None and self.traj.status.kind is Status.RUNNING:
            self.traj.status = RunStatus.failure(str(exc) or exc_type.__name__)
        if self.bar is not None:
            self.bar.close()
        if self.writer is not None:
            self.writer.close(self.traj.status.text)
        return False
