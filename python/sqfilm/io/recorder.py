"""The rows of a probe or a fall as they are made: in memory, in the HDF5 file, on the progress bar."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..core.config import Config
from ..core.rotations import orientation_angles
from ..core.foam import FILM_STATE_CODES
from ..core.status import RunStatus, Status
from .outputs import sigint_deferred

__all__ = ["Recorder", "Trajectory", "sigint_deferred", "NO_CONTACT"]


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
        ``(kind, step)`` of each event: a film's attach and detach, the object's contacts with
        the wall and the base.
    rows : list of dict
        One dict per step, keyed by the run-file fields (:func:`sqfilm.io.schema.fields_for`).
    event_films : list of int
        The film of each event (its index, top first; -1 for the wall and the base).
    """

    status: RunStatus = field(default_factory=lambda: RunStatus(Status.RUNNING))
    events: List[Tuple[str, int]] = field(default_factory=list)
    rows: List[dict] = field(default_factory=list)
    event_films: List[int] = field(default_factory=list)


    def columns(self) -> Dict[str, np.ndarray]:
        """The rows as one array per field, exactly as :func:`sqfilm.load` returns a file's rows.

        Returns
        -------
        dict of str to ndarray
            ``field -> array`` of shape ``(n,) + shape`` and the field's dtype (the run-file
            layout, :func:`sqfilm.io.schema.fields_for` the tube's films), zero-length for no rows.
        """
        from .schema import fields_for

        n = len(self.rows)
        films = int(np.size(self.rows[0]["film_state"])) if n and "film_state" in self.rows[0] else 1
        return {name: (np.array([np.asarray(row[name]) for row in self.rows], dtype=f.dtype).reshape((n,) + f.shape)
                       if n else np.zeros((0,) + f.shape, dtype=f.dtype))
                for name, f in fields_for(films).items()}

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
        return cls(RunStatus.parse(data["status"]), list(data["events"]), rows, list(data["event_films"]))


#: What a step records when the tube did not push on the object.
NO_CONTACT = {"Fc": np.zeros(3), "tauc": np.zeros(3), "wall_reaction": 0.0, "base_reaction": 0.0}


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
                kept = [(e, film) for e, film in zip(data["events"], data["event_films"]) if e[1] <= last]
                self.traj.events = [e for e, _ in kept]
                self.traj.event_films = [film for _, film in kept]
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

    def record(self, step: int, centre, R, res, tracker, contact: Optional[dict] = None,
               contact_events: Sequence[str] = ()) -> dict:
        """Record the step ``res`` of ``tracker``'s films at the pose (``centre``, ``R``); returns the row.

        Parameters
        ----------
        step : int
            The step.
        centre : array_like, shape (3,)
            The object's centre [r_s].
        R : array_like, shape (3, 3)
            Its orientation.
        res : FoamStep
            The step's equilibria (:class:`~sqfilm.engine.foam.FoamStep`).
        tracker : FoamTracker
            The tracker that made it (:class:`~sqfilm.engine.foam.FoamTracker`; its films are saved).
        contact : dict, optional
            The tube's reaction during the step after it (the keys of :data:`NO_CONTACT`);
            none: no reaction.
        contact_events : sequence of str, optional
            The contact events of the step (``wall_contact``, ``wall_release``, ...).

        Returns
        -------
        dict
            The row.
        """
        f = res.forces
        films = res.films
        row = dict(step=step, centre=np.array(centre, float), R=np.array(R, float),
                   alpha=orientation_angles(R), Fn=f.Fn, Fp=f.Fp, taun=f.taun, taup=f.taup,
                   area=res.area, dp=res.dp, volume_lower=res.volume_lower,
                   contact_length=f.contact_length, attached=res.attached,
                   n_vertices=tracker.n_vertices, solver_iterations=res.iterations,
                   seconds=res.seconds, **(contact or NO_CONTACT),
                   film_state=np.array([FILM_STATE_CODES[r.state.value] for r in films], dtype=np.int8),
                   film_height=np.array([r.height for r in films], float),
                   film_area=np.array([r.result.area for r in films], float),
                   film_dp=np.array([r.result.dp for r in films], float),
                   film_volume=np.array([r.result.volume_lower for r in films], float),
                   film_contact_length=np.array([r.result.forces.contact_length for r in films], float),
                   film_Fn=np.array([r.result.forces.Fn for r in films], float).reshape(len(films), 3),
                   film_Fp=np.array([r.result.forces.Fp for r in films], float).reshape(len(films), 3))
        events = list(res.events) + [(kind, -1) for kind in contact_events]
        self.traj.rows.append(row)
        for kind, film in events:
            self.traj.events.append((kind, step))
            self.traj.event_films.append(film)
        if self.writer is not None:
            with sigint_deferred():  # a step's row, event and checkpoint land together or not at all
                # Everything of a step before its row: a kill in between leaves the previous step
                # complete (reopen drops events and snapshots newer than the last row, and the
                # other checkpoint slot still holds the previous films).
                if self.checkpoint:
                    self.writer.checkpoint(step, [dict(state=t.state.value, vertices=t.film.vertices,
                                                       faces=t.film.faces, tags=t.film.tags, dp=t.film.dp,
                                                       object_below=t.film.object_below,
                                                       cone_reference=t.film.cone_reference,
                                                       path_term=t.film.path_term,
                                                       linearisation=t.film.linearisation, version=v)
                                                  for t, v in zip(tracker.trackers, tracker.versions())])
                for kind, film in events:
                    self.writer.event(kind, step, film)
                if self.snapshot_every and step % self.snapshot_every == 0:
                    self.writer.snapshot(step, *tracker.mesh())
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
