"""The quasi-static fall (docs/model.md, "The quasi-static fall").

Each iteration equilibrates the film with the object fixed (the attach/slide/detach engine of
:mod:`sqfilm.probe`), then moves the object by epsilon F and turns it by R_j = R_z(eps tau_z)
R_y(eps tau_y) R_x(eps tau_x) about its centre. The run ends after detachment (the film has then
re-equilibrated flat), at ``max_steps``, or when the object would leave the tube.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..core.config import Config
from ..core.equilibria import make_object
from ..core.native import native
from ..core.rotations import orthonormalize, rotation_step
from ..core.status import BOUNDARY_REASON, RunStatus, Status
from ..io.recorder import Recorder, Trajectory
from .tracker import FilmState, FilmTracker

__all__ = ["simulate", "resume", "next_pose"]


def simulate(cfg: Config, out=None, progress: bool = True, tracker: Optional[FilmTracker] = None) -> Trajectory:
    """Run the fall from ``cfg.initial_centre()`` / ``cfg.initial_rotation()``.

    Returns the trajectory (rows as in :func:`sqfilm.engine.probe.probe`) and writes it to HDF5
    when ``out`` is given, row by row. Status (:class:`~sqfilm.core.status.RunStatus`): detached
    (the normal end), completed (max_steps reached first), stopped (interrupted), reached_boundary
    (the object came within d_c of the tube wall or base) or failed (the solver failed).
    """
    cfg.check_fall_start()  # before any file is written
    tracker = tracker or FilmTracker(cfg)
    with Recorder(cfg, "run", out, progress, total=None, snapshot_every=cfg.snapshot_every,
                  checkpoint=True) as rec:
        _fall(cfg, tracker, rec, cfg.initial_centre().astype(float), cfg.initial_rotation(), first_step=0)
    return rec.traj


def resume(path, progress: bool = True, **overrides) -> Trajectory:
    """Continue the fall recorded in ``path`` after its last complete step.

    The config is the one stored in the file; ``max_steps`` and ``max_solver_iterations`` may be
    given to change it (to go on past a ``completed`` run, or retry a failed step). The next pose follows
    from the last row exactly as in an uninterrupted run (c + eps F, R_j R), and the film is the
    file's checkpoint (the mesh after the last step; two slots rewritten in turn, each before its
    step's row), so the resumed run repeats the uninterrupted one to round-off. A file without a
    checkpoint of its last step (written by an older sqfilm, or damaged) has its film rebuilt from
    scratch in the recorded contact state; equilibria do not depend on the path to them beyond the
    discretisation (docs/validation.md, path independence), so that trajectory is the same to that
    level. Interrupted (stopped) and killed (running) runs resume; so do failed ones (retried from
    their last good step) and completed ones when ``max_steps`` is raised. Returns the whole
    trajectory (the rows on disk and the new ones).
    """
    from ..io.h5io import load, load_checkpoint

    data = load(path)
    status = RunStatus.parse(data["status"])
    if data["kind"] != "run":
        raise ValueError(f"{path} is a {data['kind'] or 'non-run'} file, not a run: only falls can be resumed")
    unknown = sorted(set(overrides) - {"max_steps", "max_solver_iterations"})
    if unknown:
        raise ValueError(f"resume can change only max_steps and max_solver_iterations, not {', '.join(unknown)}")
    cfg = Config.from_dict(data["config"]).replace(**overrides)
    rows = data["trajectory"]
    n = len(rows["step"])
    extendable = status.kind is Status.COMPLETED and cfg.max_steps > n  # stopped at max_steps, now raised
    if not (status.resumable or status.failed or extendable):
        more = " (raise --max-steps to continue it)" if status.kind is Status.COMPLETED else ""
        raise ValueError(f"{path} has status {status.text!r}: the run is finished, nothing to resume{more}")
    if n and cfg.max_steps <= int(rows["step"][-1]) + 1:
        raise ValueError(f"max_steps must be more than the {int(rows['step'][-1]) + 1} steps {path} already "
                         f"holds to resume it, got {cfg.max_steps}")
    if n == 0:  # killed before its first step: start again
        return simulate(cfg, out=path, progress=progress)
    last = {name: rows[name][-1] for name in rows}
    tracker = FilmTracker(cfg)
    checkpoint = load_checkpoint(path, step=int(rows["step"][-1]))
    with Recorder(cfg, "run", path, progress, total=None, snapshot_every=cfg.snapshot_every,
                  append=True, checkpoint=True) as rec:
        if any(kind == "detach" for kind, _ in rec.traj.events) or \
                (checkpoint is not None and checkpoint["state"] == FilmState.BELOW.value):
            rec.traj.status = RunStatus(Status.DETACHED)  # killed after recording its last (the detachment) step
            return rec.traj
        c, R = next_pose(cfg, last)
        try:
            if checkpoint is not None and checkpoint["step"] == int(last["step"]):
                # the film of the last step as it was: the resumed run continues the same mesh
                tracker.restore_checkpoint(checkpoint, last["centre"], last["R"])
            else:  # a file without the film of its last step (older or damaged): rebuild it
                tracker.restore(FilmState.ATTACHED if bool(last["attached"]) else FilmState.ABOVE, c, R)
        except ValueError as exc:
            rec.traj.status = RunStatus.failure(f"step {int(last['step']) + 1} (z0 = {c[2]:.4f}): {exc}")
            return rec.traj
        _fall(cfg, tracker, rec, c, R, first_step=int(last["step"]) + 1)
    return rec.traj


def next_pose(cfg: Config, row) -> tuple:
    """The pose after a recorded step: ``c + eps F`` and ``R_j R`` (docs/model.md)."""
    eps = cfg.epsilon_value
    force = np.array([0.0, 0.0, -cfg.weight]) + row["Fn"] + row["Fp"]
    c = np.asarray(row["centre"], float) + eps * force
    R = orthonormalize(rotation_step(np.asarray(row["taun"]) + np.asarray(row["taup"]), eps) @ np.asarray(row["R"]))
    return c, R


def _fall(cfg: Config, tracker: FilmTracker, rec: Recorder, c, R, first_step: int) -> None:
    for step in range(first_step, cfg.max_steps):
        # Closer than d_c the object touches the wall or the base (as it touches the film): the
        # model of a light object between two bubbles ends there (also if one step overshoots).
        shape = native().SuperQuadric(cfg.lam, cfg.r_s, np.asarray(c, float), np.asarray(R, float))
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
