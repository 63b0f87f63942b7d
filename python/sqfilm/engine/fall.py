"""The quasi-static fall (docs/model.md, "The quasi-static fall").

Each iteration equilibrates the films with the object fixed (the attach/slide/detach engine of
:mod:`sqfilm.engine.foam`), then moves the object by epsilon F and turns it by R_j = R_z(eps
tau_z) R_y(eps tau_y) R_x(eps tau_x) about its centre; a step that would bring the object closer
than d_c to the tube's wall or base slides along it instead (:mod:`sqfilm.engine.contact`). The run
ends when the object has left the last film (the film has then re-equilibrated flat), when it has
come to rest on the base or, off it, held by a film, or at ``max_steps``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Tuple

import numpy as np

from ..core.config import Config, require_config
from ..core.equilibria import make_object
from ..core.foam import FILM_STATE_CODES
from ..core.rotations import orthonormalize, rotation_step
from ..core.status import RunStatus, Status
from ..io.h5io import RunFileError, checkpoint_steps, load, load_checkpoint
from ..io.outputs import FileLock
from ..io.recorder import Recorder, Trajectory
from .contact import CONTACT_KINDS, Body, ContactOptions, constrained_step
from .foam import FoamTracker
from .tracker import FilmState, FilmTracker

__all__ = ["simulate", "resume", "next_pose", "REST_FRACTION"]

#: The object rests on the base when a step, held off the tube, moves it (and turns it, times r_s)
#: by less than this fraction of the step of its free fall, eps W.
REST_FRACTION = 1e-3


def _foam_tracker(cfg: Config, tracker) -> FoamTracker:
    if tracker is None:
        return FoamTracker(cfg)
    if isinstance(tracker, FilmTracker):  # one film's tracker (one that counts its work, say)
        return FoamTracker(cfg, [tracker])
    return tracker


def simulate(cfg: Config, out=None, progress: bool = True, tracker=None, overwrite: bool = False) -> Trajectory:
    """Run the fall from ``cfg.initial_centre()`` / ``cfg.initial_rotation()``.

    Returns the trajectory (rows as in :func:`sqfilm.engine.probe.probe`) and writes it to HDF5
    when ``out`` is given, row by row; an existing ``out`` is replaced only if ``overwrite``
    (else an :class:`~sqfilm.io.outputs.OutputError`, before any work). Status
    (:class:`~sqfilm.core.status.RunStatus`): detached (the normal end: the object has left the
    last film), rested (it came to rest on the base, a film still holding it), held (a film holds
    it at rest off the base), completed (max_steps reached first), stopped (interrupted) or failed
    (the solver failed).

    Parameters
    ----------
    cfg : Config
        The parameters; the fall starts at its initial pose.
    out : str or Path, optional
        The run file to write.
    progress : bool, optional
        Whether to show a progress bar.
    tracker : FoamTracker or FilmTracker, optional
        The tracker to use: a :class:`~sqfilm.engine.foam.FoamTracker`, or for a one-film tube a
        :class:`~sqfilm.engine.tracker.FilmTracker` (default: a new one).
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


def _simulate(cfg: Config, out, progress: bool, tracker, overwrite: bool = False, lock=None) -> Trajectory:
    tracker = _foam_tracker(cfg, tracker)
    c, R = cfg.initial_centre().astype(float), cfg.initial_rotation()
    tracker.start(c, R)
    with Recorder(cfg, "run", out, progress, total=None, snapshot_every=cfg.snapshot_every,
                  checkpoint=True, overwrite=overwrite, lock=lock) as rec:
        _fall(cfg, tracker, rec, c, R, first_step=0)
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
        raise RunFileError(f"{path} is damaged: its checkpoint holds the films of step(s) "
                           f"{', '.join(map(str, steps))}, not of its last row (step {last_step})")
    if checkpoint is not None and len(checkpoint["films"]) != cfg.films:
        raise RunFileError(f"{path} is damaged: its checkpoint of step {last_step} holds "
                           f"{len(checkpoint['films'])} film(s), its tube {cfg.films}")
    try:
        states = [_STATE_OF_CODE[int(code)] for code in np.atleast_1d(last["film_state"])]
    except KeyError:
        raise RunFileError(f"{path} is damaged: its last row's film states {last['film_state']!r} are not "
                           f"codes of {', '.join(FILM_STATE_CODES)}") from None
    tracker = FoamTracker(cfg)
    c, R = next_pose(cfg, last)
    # the last film has detached: killed after recording that step, before closing
    detached = all(state is FilmState.BELOW for state in states) or \
        (checkpoint is not None and all(film["state"] == FilmState.BELOW.value for film in checkpoint["films"]))
    if checkpoint is not None and not detached and not complete:
        try:  # the films of the last step as they were: the resumed run continues the same meshes
            tracker.restore_checkpoints(checkpoint["films"], last["centre"], last["R"])
            tracker.settle_from_row(last)
        except (ValueError, RuntimeError) as exc:
            raise RunFileError(f"{path} is damaged: its checkpoint of step {last_step} cannot be restored "
                               f"({' '.join(str(exc).split())})") from None
    with Recorder(cfg, "run", path, progress, total=None, snapshot_every=cfg.snapshot_every,
                  append=True, checkpoint=True, lock=lock) as rec:
        if detached:
            rec.traj.status = RunStatus(Status.DETACHED)  # killed after recording its last (the last detachment) step
            return rec.traj
        if complete:
            rec.traj.status = RunStatus(Status.COMPLETED)
            return rec.traj
        if checkpoint is None:  # a file without the films of its last step (an older file): rebuild them
            try:
                tracker.restore(states, c, R)
            except ValueError as exc:
                rec.traj.status = RunStatus.failure(f"step {last_step + 1} (z0 = {c[2]:.4f}): {exc}")
                return rec.traj
        in_contact = {kind: float(last[f"{kind}_reaction"]) > 0.0 for kind in CONTACT_KINDS}
        _fall(cfg, tracker, rec, c, R, first_step=last_step + 1, in_contact=in_contact)
    return rec.traj


_STATE_OF_CODE = {code: FilmState(name) for name, code in FILM_STATE_CODES.items()}


def pose_after(cfg: Config, centre, R, force, torque) -> Tuple[np.ndarray, np.ndarray]:
    """The pose after one step from (``centre``, ``R``) under ``force`` and ``torque`` (the weight
    included): ``c + eps F`` and ``R_j R`` (docs/model.md).

    Parameters
    ----------
    cfg : Config
        The parameters (epsilon).
    centre : array_like, shape (3,)
        The centre [r_s].
    R : array_like, shape (3, 3)
        The orientation.
    force : array_like, shape (3,)
        The force on the object, its weight included [gamma r_s].
    torque : array_like, shape (3,)
        The torque about its centre [gamma r_s^2].

    Returns
    -------
    centre : ndarray, shape (3,)
        The next centre [r_s].
    R : ndarray, shape (3, 3)
        The next orientation.
    """
    eps = cfg.epsilon_value
    c = np.asarray(centre, float) + eps * np.asarray(force, float)
    return c, orthonormalize(rotation_step(np.asarray(torque, float), eps) @ np.asarray(R, float))


def next_pose(cfg: Config, row) -> tuple:
    """The pose after a recorded step: ``c + eps F`` and ``R_j R`` with F and τ the films' force
    and torque, the weight, and the tube's reaction (``Fc``, ``tauc``) where it pushed.

    Parameters
    ----------
    cfg : Config
        The parameters (epsilon, the weight).
    row : mapping
        The recorded step (centre, R, Fn, Fp, taun, taup; Fc, tauc if recorded).

    Returns
    -------
    centre : ndarray, shape (3,)
        The next centre [r_s].
    R : ndarray, shape (3, 3)
        The next orientation.
    """
    force = np.array([0.0, 0.0, -cfg.weight]) + row["Fn"] + row["Fp"]
    torque = np.asarray(row["taun"]) + np.asarray(row["taup"])
    Fc, tauc = row.get("Fc"), row.get("tauc")
    if Fc is not None and (np.any(Fc) or np.any(tauc)):
        force = force + Fc
        torque = torque + tauc
    return pose_after(cfg, row["centre"], row["R"], force, torque)


def _contact(cfg: Config, c, R, res):
    """The tube's reaction during the step after ``res`` (a dict of the run-file fields)."""
    force = np.array([0.0, 0.0, -cfg.weight]) + res.forces.Fn + res.forces.Fp
    torque = res.forces.taun + res.forces.taup
    step = constrained_step(Body.of(cfg), cfg.r_c, c, R, force, torque, cfg.epsilon_value,
                            lambda F, T: pose_after(cfg, c, R, F, T), ContactOptions(cfg.d_c))
    return {"Fc": step.force, "tauc": step.torque, "wall_reaction": step.wall, "base_reaction": step.base}


def _at_rest(cfg: Config, c, R, row, c1, R1) -> Optional[Status]:
    """How the object has come to rest, if the step after ``row`` (to ``c1``, ``R1``) hardly moves
    it: RESTED on the base, HELD off it by a film (whose force then balances the weight to
    REST_FRACTION); else None. A step moves the object by epsilon times the total force, so a free
    object never rests."""
    on_base = row["base_reaction"] > 0.0
    if not (on_base or row["attached"]):
        return None
    turn = np.linalg.norm(R1 - R) / np.sqrt(2.0)  # ~ the angle turned
    if not np.linalg.norm(c1 - c) + cfg.r_s * turn < REST_FRACTION * cfg.epsilon_value * cfg.weight:
        return None
    return Status.RESTED if on_base else Status.HELD


def _fall(cfg: Config, tracker: FoamTracker, rec: Recorder, c, R, first_step: int,
          in_contact: Optional[dict] = None) -> None:
    in_contact = dict(in_contact or {kind: False for kind in CONTACT_KINDS})
    for step in range(first_step, cfg.max_steps):
        try:
            make_object(cfg, c, R)
        except ValueError as exc:
            rec.traj.status = RunStatus.failure(f"step {step}: {exc}")
            return
        res = tracker.step(c, R)
        if not res.converged:
            rec.traj.status = RunStatus.failure(f"step {step} (z0 = {c[2]:.4f}): {res.reason}")
            return
        done = tracker.finished and any(kind == "detach" for kind, _ in res.events)
        contact = None
        if not done:
            try:
                contact = _contact(cfg, c, R, res)
            except RuntimeError as exc:
                rec.traj.status = RunStatus.failure(f"step {step} (z0 = {c[2]:.4f}): {exc}")
                return
        events = []
        if contact is not None:  # the last step has no move after it, so no contact to begin or end
            pushing = {kind: contact[f"{kind}_reaction"] > 0.0 for kind in CONTACT_KINDS}
            events = [f"{kind}_{'contact' if pushing[kind] else 'release'}" for kind in CONTACT_KINDS
                      if pushing[kind] != in_contact[kind]]
            in_contact = pushing
        row = rec.record(step, c, R, res, tracker, contact, events)
        if done:
            rec.traj.status = RunStatus(Status.DETACHED)
            return
        c1, R1 = next_pose(cfg, row)
        rest = _at_rest(cfg, c, R, row, c1, R1)
        if rest is not None:
            rec.traj.status = RunStatus(rest)
            return
        c, R = c1, R1
    rec.traj.status = RunStatus(Status.COMPLETED)
