"""The quasi-static fall (docs/model.md, "The quasi-static fall").

Each iteration equilibrates the film with the object fixed (the attach/slide/detach engine of
:mod:`sqfilm.probe`), then moves the object by epsilon F and turns it by R_j = R_z(eps tau_z)
R_y(eps tau_y) R_x(eps tau_x) about its centre. The run ends after detachment (the film has then
re-equilibrated flat), at ``max_steps``, or when the object would leave the tube.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from ..core.config import Config, require_config
from ..core.equilibria import make_object
from ..core.rotations import orthonormalize, rotation_step
from ..core.status import BOUNDARY_REASON, RunStatus, Status
from ..io.h5io import RunFileError, checkpoint_steps, load, load_checkpoint
from ..io.outputs import FileLock
from ..io.recorder import Recorder, Trajectory
from .tracker import FilmState, FilmTracker

__all__ = ["simulate", "resume", "next_pose"]


def simulate(cfg: Config, out=None, progress: bool = True, tracker: Optional[FilmTracker] = None,
             overwrite: bool = False) -> Trajectory:
    """Run the fall from ``cfg.initial_centre()`` / ``cfg.initial_rotation()``.

    Returns the trajectory (rows as in :func:`sqfilm.engine.probe.probe`) and writes it to HDF5
    when ``out`` is given, row by row; an existing ``out`` is replaced only if ``overwrite``
    (else an :class:`~sqfilm.io.outputs.OutputError`, before any work). Status
    (:class:`~sqfilm.core.status.RunStatus`): detached (the normal end), completed (max_steps
    reached first), stopped (interrupted), reached_boundary (the object came within d_c of the tube
    wall or base) or failed (the solver failed).

    Parameters
    ----------
    cfg : Config
        The parameters; the fall starts at its initial pose.
    out : str or Path, optional
        The run file to write.
    progress : bool, optional
        Whether to show a progress bar.
    tracker : FilmTracker, optional
        The tracker to use (default: a new one).
    overwrite : bool, optional
        Replace ``out`` if it exists.

    Returns
    -------
    Trajectory
        The status, events and one row per step.
    """
    cfg = require_config(cfg)
    cfg.check_fall_start()  # before any file is written
    return _simulate(cfg, out, progress, tracker, overwrite=overwrite)


def _simulate(cfg: Config, out, progress: bool, tracker: Optional[FilmTracker], overwrite: bool = False,
              lock=None) -> Trajectory:
    tracker = tracker or FilmTracker(cfg)
    with Recorder(cfg, "run", out, progress, total=None, snapshot_every=cfg.snapshot_every,
                  checkpoint=True, overwrite=overwrite, lock=lock) as rec:
        _fall(cfg, tracker, rec, cfg.initial_centre().astype(float), cfg.initial_rotation(), first_step=0)
    return rec.traj


def resume(path, progress: bool = True, **overrides) -> Trajectory:
    """Continue the fall recorded in ``path`` after its last complete step.

    The config is the one stored in the file; ``max_steps`` and ``max_solver_iterations`` may be
    given to change it (to go on past a ``completed`` run, or retry a failed step). The next pose follows
    from the last row exactly as in an uninterrupted run (c + eps F, R_j R), and the film is the
    file's checkpoint (the mesh after the last step; two slots rewritten in turn, each before its
    step's row), so the resumed run repeats the uninterrupted one to round-off. A file without a
    checkpoint (written by an older sqfilm) has its film rebuilt from scratch in the recorded
    contact state; equilibria do not depend on the path to them beyond the discretisation
    (docs/validation.md, path independence), so that trajectory is the same to that level.
    Interrupted (stopped) and killed (running) runs resume; so do failed ones (retried from their
    last good step) and completed ones when ``max_steps`` is raised. Returns the whole trajectory
    (the rows on disk and the new ones).

    Everything is checked before the file is touched, under a lock on it: a file another process
    writes is an :class:`~sqfilm.io.outputs.OutputError`, a damaged one (a dataset missing, rows
    never written, a checkpoint that cannot be read or restored) a
    :class:`~sqfilm.io.h5io.RunFileError`, a finished one or bad overrides a ValueError; each leaves
    the file exactly as it was.

    Parameters
    ----------
    path : str or Path
        The run file.
    progress : bool, optional
        Whether to show a progress bar.
    **overrides
        ``max_steps`` and ``max_solver_iterations``.

    Returns
    -------
    Trajectory
        The whole fall.
    """
    path = Path(path)
    if not path.is_file():
        raise RunFileError(f"{path}: no such file" if not path.exists() else f"{path} is not a run file")
    unknown = sorted(set(overrides) - {"max_steps", "max_solver_iterations"})
    if unknown:
        raise ValueError(f"resume can change only max_steps and max_solver_iterations, not {', '.join(unknown)}")
    lock = FileLock.acquire(path)  # another writer: refused, nothing touched
    try:
        return _resume(path, progress, overrides, lock)
    finally:
        lock.release()  # a no-op once the writer has taken it over and closed


def _resume(path: Path, progress: bool, overrides: dict, lock: FileLock) -> Trajectory:
    data = load(path)
    if data["kind"] != "run":
        raise ValueError(f"{path} is a {data['kind'] or 'non-run'} file, not a run: only falls can be resumed")
    try:
        status = RunStatus.parse(data["status"])
        cfg = Config.from_dict(data["config"])
    except ValueError as exc:
        raise RunFileError(f"{path} is damaged: {exc}") from None
    cfg = cfg.replace(**overrides)
    rows = data["trajectory"]
    n = len(rows["step"])
    extendable = status.kind is Status.COMPLETED and cfg.max_steps > n  # stopped at max_steps, now raised
    if not (status.resumable or status.failed or extendable):
        more = " (raise --max-steps to continue it)" if status.kind is Status.COMPLETED else ""
        raise ValueError(f"{path} has status {status.text!r}: the run is finished, nothing to resume{more}")
    # killed after its last step, before closing: the run is complete, only its status is missing
    complete = status.kind is Status.RUNNING and n == cfg.max_steps and "max_steps" not in overrides
    if n and cfg.max_steps <= int(rows["step"][-1]) + 1 and not complete:
        raise ValueError(f"max_steps must be more than the {int(rows['step'][-1]) + 1} steps {path} already "
                         f"holds to resume it, got {cfg.max_steps}")
    if n == 0:  # killed before its first step: start again (the file holds nothing to keep)
        cfg.check_fall_start()
        return _simulate(cfg, path, progress, None, overwrite=True, lock=lock)
    last = {name: rows[name][-1] for name in rows}
    last_step = int(last["step"])
    steps = checkpoint_steps(path)  # RunFileError for a damaged checkpoint
    checkpoint = load_checkpoint(path, step=last_step) if steps else None
    if steps and checkpoint is None:
        raise RunFileError(f"{path} is damaged: its checkpoint holds the film of step(s) "
                           f"{', '.join(map(str, steps))}, not of its last row (step {last_step})")
    tracker = FilmTracker(cfg)
    c, R = next_pose(cfg, last)
    detached = any(kind == "detach" for kind, _ in data["events"]) or \
        (checkpoint is not None and checkpoint["state"] == FilmState.BELOW.value)
    if checkpoint is not None and not detached and not complete:
        try:  # the film of the last step as it was: the resumed run continues the same mesh
            tracker.restore_checkpoint(checkpoint, last["centre"], last["R"])
        except (ValueError, RuntimeError) as exc:
            raise RunFileError(f"{path} is damaged: its checkpoint of step {last_step} cannot be restored "
                               f"({' '.join(str(exc).split())})") from None
    with Recorder(cfg, "run", path, progress, total=None, snapshot_every=cfg.snapshot_every,
                  append=True, checkpoint=True, lock=lock) as rec:
        if detached:
            rec.traj.status = RunStatus(Status.DETACHED)  # killed after recording its last (the detachment) step
            return rec.traj
        if complete:
            rec.traj.status = RunStatus(Status.COMPLETED)
            return rec.traj
        if checkpoint is None:  # a file without the film of its last step (an older file): rebuild it
            try:
                tracker.restore(FilmState.ATTACHED if bool(last["attached"]) else FilmState.ABOVE, c, R)
            except ValueError as exc:
                rec.traj.status = RunStatus.failure(f"step {last_step + 1} (z0 = {c[2]:.4f}): {exc}")
                return rec.traj
        _fall(cfg, tracker, rec, c, R, first_step=last_step + 1)
    return rec.traj


def next_pose(cfg: Config, row) -> tuple:
    """The pose after a recorded step: ``c + eps F`` and ``R_j R`` (docs/model.md).

    Parameters
    ----------
    cfg : Config
        The parameters (epsilon, the weight).
    row : mapping
        The recorded step (centre, R, Fn, Fp, taun, taup).

    Returns
    -------
    centre : ndarray, shape (3,)
        The next centre [r_s].
    R : ndarray, shape (3, 3)
        The next orientation.
    """
    eps = cfg.epsilon_value
    force = np.array([0.0, 0.0, -cfg.weight]) + row["Fn"] + row["Fp"]
    c = np.asarray(row["centre"], float) + eps * force
    R = orthonormalize(rotation_step(np.asarray(row["taun"]) + np.asarray(row["taup"]), eps) @ np.asarray(row["R"]))
    return c, R


def _fall(cfg: Config, tracker: FilmTracker, rec: Recorder, c, R, first_step: int) -> None:
    for step in range(first_step, cfg.max_steps):
        # Closer than d_c the object touches the wall or the base (as it touches the film): the
        # model of a light object between two bubbles ends there (also if one step overshoots).
        shape = cfg.make_object(c, R)
        wall_gap, base_gap = cfg.r_c - shape.max_radius(), shape.z_min()
        if wall_gap < cfg.d_c or base_gap < cfg.d_c:
            where, gap = ("tube wall", wall_gap) if wall_gap < cfg.d_c else ("base", base_gap)
            rec.traj.status = RunStatus(Status.REACHED_BOUNDARY,
                                        f"{BOUNDARY_REASON}{where} at step {step} (z0 = {c[2]:.4f}, "
                                        f"r_xy = {np.hypot(c[0], c[1]):.4f}; gap {gap:.4f} < d_c = {cfg.d_c:g})")
            return
        try:
            make_object(cfg, c, R)
        except ValueError as exc:
            rec.traj.status = RunStatus.failure(f"step {step}: {exc}")
            return
        res = tracker.step(c, R)
        if not res.converged:
            rec.traj.status = RunStatus.failure(f"step {step} (z0 = {c[2]:.4f}): {res.reason}")
            return
        row = rec.record(step, c, R, res, tracker)
        if res.event == "detach":
            rec.traj.status = RunStatus(Status.DETACHED)
            return
        c, R = next_pose(cfg, row)
    rec.traj.status = RunStatus(Status.COMPLETED)
