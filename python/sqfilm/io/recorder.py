"""The rows of a probe or a fall as they are made: in memory, in the HDF5 file, on the progress bar."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from ..core.config import Config
from ..core.rotations import orientation_angles
from ..core.status import RunStatus, Status
from .outputs import sigint_deferred

__all__ = ["Recorder", "Trajectory", "sigint_deferred"]


@dataclass
class Trajectory:
    """A probe's or a fall's status, events and rows, as :func:`sqfilm.simulate` returns them.

    The same data as a run file: :meth:`columns` is what :func:`sqfilm.load` reads from the file
    (``load(path)["trajectory"]``), :meth:`to_pandas` one table row per step, and
    :meth:`from_file` reads a run file back into a Trajectory.

    Parameters
    ----------
    status : RunStatus
        How the run stands or ended.
    events : list of (str, int)
        ``(kind, step)`` of each attach and detach.
    rows : list of dict
        One dict per step, keyed by the run-file fields (:data:`sqfilm.io.schema.FIELDS`).
    """

    status: RunStatus = field(default_factory=lambda: RunStatus(Status.RUNNING))
    events: List[Tuple[str, int]] = field(default_factory=list)
    rows: List[dict] = field(default_factory=list)

    def columns(self) -> Dict[str, np.ndarray]:
        """The rows as one array per field, exactly as :func:`sqfilm.load` returns a file's rows.

        Returns
        -------
        dict of str to ndarray
            ``field -> array`` of shape ``(n,) + shape`` and the field's dtype (the run-file
            layout, :data:`sqfilm.io.schema.FIELDS`), zero-length for no rows.
        """
        from .schema import FIELDS

        n = len(self.rows)
        return {name: (np.array([np.asarray(row[name]) for row in self.rows], dtype=f.dtype).reshape((n,) + f.shape)
                       if n else np.zeros((0,) + f.shape, dtype=f.dtype))
                for name, f in FIELDS.items()}

    def to_pandas(self):
        """The rows as a :class:`pandas.DataFrame`, one row per step (index ``step``).

        Returns
        -------
        pandas.DataFrame
            The scalar fields as columns of their name; vectors split by component (``centre_x``,
            ``centre_y``, ``centre_z``, likewise ``Fn``, ``Fp``, ``taun``, ``taup``; ``alpha_1`` ..
            ``alpha_3`` by body axis); ``R_ij`` the entry of row i and column j of R (1-based:
            column j is the body axis N_j). Units as in :data:`sqfilm.io.schema.FIELDS`.
        """
        from .tables import trajectory_frame

        return trajectory_frame(self.columns())

    @classmethod
    def from_file(cls, path) -> "Trajectory":
        """The Trajectory stored in a run file (its complete rows, events and status).

        Parameters
        ----------
        path : str or Path
            A run or probe file.

        Returns
        -------
        Trajectory
            Equal to what the run that wrote the file returned.
        """
        from .h5io import load

        data = load(path)
        columns = data["trajectory"]
        rows = [{name: columns[name][i] for name in columns} for i in range(len(columns["step"]))]
        return cls(RunStatus.parse(data["status"]), list(data["events"]), rows)


class Recorder:
    """Collects the rows of a probe or a fall: the Trajectory in memory, the HDF5 file (one
    flushed row per pose, events, snapshots every ``snapshot_every`` steps) and the progress bar.

    A context manager: the file is closed with the trajectory's status however the loop ends, and
    an interrupt leaves status ``stopped``. ``overwrite``: replace an existing ``out`` (else it is
    an OutputError); ``lock``: a FileLock already held on ``out``, handed to the writer.

    Parameters
    ----------
    cfg : Config
        The parameters.
    kind : str
        ``"probe"`` or ``"run"``.
    out : str or Path, optional
        The run file (none: rows in memory only).
    progress : bool, optional
        Whether to show a progress bar.
    total : int, optional
        The number of rows expected (a probe's poses; None for a fall).
    snapshot_every : int, optional
        Store the film mesh every this many steps.
    append : bool, optional
        Continue the file ``out`` (a resumed run).
    checkpoint : bool, optional
        Save the film after every step (runs).
    overwrite : bool, optional
        Replace an existing ``out``.
    lock : FileLock, optional
        A lock already held on ``out``, handed to the writer.
    """

    def __init__(self, cfg: Config, kind: str, out=None, progress: bool = False, total: Optional[int] = None,
                 snapshot_every: int = 0, append: bool = False, checkpoint: bool = False, overwrite: bool = False,
                 lock=None):
        self.traj = Trajectory()
        self.snapshot_every = snapshot_every
        self.checkpoint = checkpoint
        self.writer = None
        self.bar = None
        if out is not None:  # before the progress bar: a file that cannot be written leaves no bar behind
            from .h5io import TrajectoryWriter, load

            if append:
                # a resumed run: the rows on disk are part of the trajectory this run returns
                data = load(out)
                rows = data["trajectory"]
                self.traj.rows = [{name: rows[name][i] for name in rows} for i in range(len(rows["step"]))]
                last = int(rows["step"][-1]) if len(rows["step"]) else -1
                self.traj.events = [(k, s) for k, s in data["events"] if s <= last]
                self.writer = TrajectoryWriter.reopen(out, cfg, lock=lock)
            else:
                self.writer = TrajectoryWriter(out, cfg, kind=kind, overwrite=overwrite, lock=lock)
        # A fall's length is not known in advance (it ends when the film detaches): its bar counts
        # steps and shows z0, without a total or an estimate of the time left.
        if progress:  # nothing can fail between here and __enter__
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="pose" if kind == "probe" else "step", desc=kind)
        if self.bar is not None and self.traj.rows:
            self.bar.update(len(self.traj.rows))

    def record(self, step: int, centre, R, res, tracker) -> dict:
        """Record the step ``res`` (a :class:`~sqfilm.engine.tracker.StepResult`) of ``tracker``'s
        film at the pose (``centre``, ``R``); returns the row.

        Parameters
        ----------
        step : int
            The step.
        centre : array_like, shape (3,)
            The object's centre [r_s].
        R : array_like, shape (3, 3)
            Its orientation.
        res : StepResult
            The step's equilibrium.
        tracker : FilmTracker
            The tracker that made it (its film is saved).

        Returns
        -------
        dict
            The row.
        """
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
                    self.writer.snapshot(step, tracker.film.vertices, tracker.film.faces, tracker.film.tags)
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
