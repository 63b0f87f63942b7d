"""Prescribed motion of the object through the film (no dynamics): attach, slide, detach."""

from __future__ import annotations

import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from ..core import equilibria
from ..core.config import Config
from ..core.status import RunStatus, Status
from ..io.recorder import Recorder, Trajectory
from .tracker import FilmState, FilmTracker

__all__ = ["descent_poses", "probe"]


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


def probe(cfg: Config, poses: Sequence, out=None, progress: bool = False, snapshot_every: int = 0,
          tracker: Optional[FilmTracker] = None) -> Trajectory:
    """Move the object along ``poses`` [(centre, R), ...], equilibrating the film at each pose.

    Records area, dp, forces and torques per pose (and writes them to HDF5 when ``out`` is given,
    flushed row by row). A pose whose film does not converge ends the probe with a failed status
    (its reason says which pose and why); the rows before it are kept.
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
                rec.traj.status = RunStatus.failure(f"pose {k} (z0 = {centre[2]:.4f}): {res.reason}")
                break
            rec.record(k, centre, R, res, tracker)
        else:
            rec.traj.status = RunStatus(Status.DETACHED if tracker.state is FilmState.BELOW else Status.COMPLETED)
    return rec.traj
