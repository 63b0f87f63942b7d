"""Prescribed motion of the object through the film: attach, slide, detach (issue 4).

`FilmTracker` is the engine that the fall will reuse: it carries one film from pose to pose,
warm-starting each equilibrium from the previous film, and detects the two topological events:

* attach: the free film is flat before contact, so the object is within ``d_c`` of it exactly when
  ``z_min(object) - z_film < d_c``; the attached state is then built by continuation from a pose
  that the rest plane cuts deeply (the main state, not the small-neck saddle);
* detach: the contact loop shrinks over the top of the object until the solver reports it
  collapsed (no attached equilibrium); the hole is closed and the free film re-equilibrated.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import equilibria
from .config import Config

__all__ = ["descent_poses", "FilmTracker", "StepResult", "Trajectory", "Recorder", "probe", "orientation_angles"]

ABOVE, ATTACHED, BELOW = "above", "attached", "below"


def orientation_angles(R) -> np.ndarray:
    """alpha_k = arccos(R[2, k]): the angles of the body axes N_k with the z axis."""
    return np.arccos(np.clip(np.asarray(R)[2], -1.0, 1.0))


def descent_poses(cfg: Config, z_from: float, z_to: float, dz: float) -> List[Tuple[np.ndarray, np.ndarray]]:
    """Poses on the vertical path z_from -> z_to in steps of dz at (x0, y0), orientation of cfg."""
    if not (dz > 0 and math.isfinite(dz)):
        raise ValueError(f"dz must be a positive number, got {dz}")
    if not (math.isfinite(z_from) and math.isfinite(z_to)) or z_from == z_to:
        raise ValueError(f"z_from and z_to must be finite and different, got {z_from}, {z_to}")
    n = int(math.floor(abs(z_to - z_from) / dz + 1e-9))
    sign = 1.0 if z_to > z_from else -1.0
    zs = [z_from + sign * dz * k for k in range(n + 1)]
    if abs(zs[-1] - z_to) > 1e-12:
        zs.append(z_to)
    R = cfg.initial_rotation()
    return [(np.array([cfg.x0, cfg.y0, z]), R) for z in zs]


@dataclass
class StepResult:
    attached: bool
    event: Optional[str]  # "attach", "detach" or None
    area: float
    dp: float
    volume_lower: float
    forces: dict
    iterations: int
    seconds: float
    converged: bool
    reason: str
    gradient_evaluations: int = 0


class FilmTracker:
    """One film carried through a sequence of object poses."""

    def __init__(self, cfg: Config):
        self.cfg = cfg
        self.state = ABOVE
        self.film = None
        self._C = equilibria._core()

    def _options(self, warm: bool = False):
        """The core's SolverOptions for this tracker's config (``warm`` is kept for callers: the
        core's warm path, Film.equilibrate_at, needs no options of its own)."""
        return equilibria.solver_options(self.cfg)

    def fixed_mesh_options(self, jiggle: float = 0.0, seed: int = 0):
        """Solver options that equilibrate the film on its mesh as it stands (no upkeep, every
        Newton iteration in one sweep), optionally from a random normal jiggle of ``jiggle``
        local edge lengths."""
        o = self._options(warm=True)
        o.upkeep = False
        o.sweep_iterations = o.max_iterations
        o.jiggle, o.seed = jiggle, seed
        return o

    def _free_film(self, obj, below: bool):
        cfg = self.cfg
        C = self._C
        z = cfg.flat_height_below if below else cfg.flat_height_above
        return C.Film.make_free(C.Cylinder(cfg.r_c, cfg.h), obj, z, cfg.target_volume, equilibria._sizing(cfg))

    def restore(self, state: str, centre, R) -> None:
        """Start the tracker in ``state`` at a pose, with a film built from scratch (used to resume a
        run from its last recorded step: the equilibrium does not depend on the path that led to it,
        which tests/test_probe.py checks, so a rebuilt film continues the same trajectory)."""
        if state not in (ABOVE, ATTACHED, BELOW):
            raise ValueError(f"state must be one of {ABOVE}, {ATTACHED}, {BELOW}, got {state!r}")
        obj = equilibria.make_object(self.cfg, centre, R)
        if state == ATTACHED:
            self.film, _ = equilibria.build_film(self.cfg, obj, attached=True)
        else:
            self.film = self._free_film(obj, below=state == BELOW)
        self.state = state

    def restore_checkpoint(self, checkpoint: dict, centre, R) -> None:
        """Continue from a film saved by :meth:`TrajectoryWriter.checkpoint` at the pose
        (``centre``, ``R``) it was equilibrated for: the same mesh, so the same next steps."""
        cfg, C = self.cfg, self._C
        obj = equilibria.make_object(cfg, centre, R)
        self.film = C.Film.from_arrays(C.Cylinder(cfg.r_c, cfg.h), obj, checkpoint["vertices"],
                                       checkpoint["faces"].astype(np.int32), checkpoint["tags"].astype(np.int32),
                                       cfg.target_volume, equilibria._sizing(cfg), checkpoint["object_below"],
                                       checkpoint["dp"])
        self.state = checkpoint["state"]

    def step(self, centre, R) -> StepResult:
        cfg, C = self.cfg, self._C
        t0 = time.perf_counter()
        obj = equilibria.make_object(cfg, centre, R)
        event = None
        iterations = 0
        evaluations = 0
        if self.state == ABOVE:
            if self.film is None:
                if obj.z_min() <= cfg.flat_height_above:
                    raise ValueError(f"the path starts with the object through the film (z_min = {obj.z_min():.4f})")
                self.film = self._free_film(obj, below=False)
            else:
                self.film.set_object_pose(np.asarray(centre, float), np.asarray(R, float))
            if obj.z_min() - cfg.flat_height_above < cfg.d_c:
                self.film, cont = equilibria.build_film(cfg, obj, attached=True)
                iterations += cont.iterations if cont is not None else 0
                self.state = ATTACHED
                event = "attach"
        if self.state == ATTACHED and event is None:
            # The core's warm path: the predicted film at the new pose, Newton, and when that fails
            # the ladder of sub-steps and descent flow that tells a hard step from detachment.
            report = self.film.equilibrate_at(np.asarray(centre, float), np.asarray(R, float), self._options())
        else:
            if self.state == BELOW:
                self.film.set_object_pose(np.asarray(centre, float), np.asarray(R, float))
            report = self.film.equilibrate(self._options())
        iterations += report.iterations
        evaluations += report.gradient_evaluations
        if self.state == ATTACHED and report.status == C.SolveStatus.loop_collapsed:
            self.film = self.film.closed()
            self.state = BELOW
            event = "detach"
            report = self.film.equilibrate(self._options())
            iterations += report.iterations
            evaluations += report.gradient_evaluations
        forces = self.film.forces()
        return StepResult(attached=self.state == ATTACHED, event=event, area=report.area, dp=report.dp,
                          volume_lower=report.volume, forces=forces, iterations=iterations,
                          seconds=time.perf_counter() - t0,
                          converged=report.status == C.SolveStatus.converged, reason=report.reason,
                          gradient_evaluations=evaluations)


@contextlib.contextmanager
def _sigint_deferred():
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
    status: str = "running"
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

    def record(self, step: int, centre, R, res: StepResult, tracker: "FilmTracker") -> dict:
        f = res.forces
        row = dict(step=step, centre=np.array(centre, float), R=np.array(R, float),
                   alpha=orientation_angles(R), Fn=f["Fn"], Fp=f["Fp"], taun=f["taun"], taup=f["taup"],
                   area=res.area, dp=res.dp, volume_lower=res.volume_lower,
                   contact_length=f["contact_length"], attached=res.attached,
                   n_vertices=tracker.film.n_vertices, solver_iterations=res.iterations,
                   seconds=res.seconds)
        self.traj.rows.append(row)
        if res.event:
            self.traj.events.append((res.event, step))
        if self.writer is not None:
            with _sigint_deferred():  # a step's row, event and checkpoint land together or not at all
                # Everything of a step before its row: a kill in between leaves the previous step
                # complete (reopen drops events and snapshots newer than the last row, and the
                # other checkpoint slot still holds the previous film).
                if self.checkpoint:
                    film = tracker.film
                    self.writer.checkpoint(step, tracker.state, film.vertices, film.faces, film.tags, film.dp,
                                           film.object_below)
                if res.event:
                    self.writer.event(res.event, step)
                if self.snapshot_every and step % self.snapshot_every == 0:
                    self.writer.snapshot(step, tracker.film.vertices, tracker.film.faces)
                self.writer.append(row)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(z0=f"{centre[2]:.3f}", state=tracker.state, Fnz=f"{f['Fn'][2]:+.3f}")
        return row

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            self.traj.status = "stopped"
        elif exc_type is not None and self.traj.status == "running":
            self.traj.status = "failed: " + (" ".join(str(exc).split()) or exc_type.__name__)
        if self.bar is not None:
            self.bar.close()
        if self.writer is not None:
            self.writer.close(self.traj.status)
        return False


def probe(cfg: Config, poses: Sequence, out=None, progress: bool = False, snapshot_every: int = 0,
          tracker: Optional[FilmTracker] = None) -> Trajectory:
    """Move the object along ``poses`` [(centre, R), ...], equilibrating the film at each pose.

    Records area, dp, forces and torques per pose (and writes them to HDF5 when ``out`` is given,
    flushed row by row). A pose whose film does not converge ends the probe with status
    ``failed: <reason>``; the rows before it are kept.
    """
    if len(poses) == 0:
        raise ValueError("poses must hold at least one pose")
    tracker = tracker or FilmTracker(cfg)
    if tracker.film is None:  # the first pose is checked before any file is written
        obj = equilibria.make_object(cfg, *poses[0])
        if obj.z_min() <= cfg.flat_height_above:
            raise ValueError(f"the path must start with the object above the film (z = {cfg.flat_height_above:.6g}); "
                             f"its first pose has the object's bottom at z = {obj.z_min():.6g}")
    with Recorder(cfg, "probe", out, progress, total=len(poses), snapshot_every=snapshot_every) as rec:
        for k, (centre, R) in enumerate(poses):
            res = tracker.step(centre, R)
            if not res.converged:
                rec.traj.status = f"failed: pose {k} (z0 = {centre[2]:.4f}): {res.reason}"
                break
            rec.record(k, centre, R, res, tracker)
        else:
            rec.traj.status = "detached" if tracker.state == BELOW else "completed"
    return rec.traj
