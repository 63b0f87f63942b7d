"""Prescribed motion of the object through the film (no dynamics): attach, slide, detach."""

from __future__ import annotations

import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from ..core import equilibria
from ..core.config import Config, require_config
from ..core.status import RunStatus, Status
from ..io.recorder import Recorder, Trajectory
from .paths import MAX_PROBE_POSES, MIN_DZ, check_path, pose_count
from .tracker import FilmState, FilmTracker

__all__ = ["descent_poses", "probe", "check_path", "pose_count", "MAX_PROBE_POSES", "MIN_DZ"]


def descent_poses(cfg: Config, z_from: float, z_to: float, dz: float) -> List[Tuple[np.ndarray, np.ndarray]]:
    """Poses on the vertical path z_from -> z_to in steps of dz at (x0, y0), orientation of cfg
    (checked by :func:`check_path` first).

    Parameters
    ----------
    cfg : Config
        Gives (x0, y0) and the orientation.
    z_from, z_to : float
        The first and last height of the centre [r_s].
    dz : float
        The step [r_s], positive.

    Returns
    -------
    list of (ndarray, ndarray)
        ``(centre, R)`` of each pose, z_to included.
    """
    cfg = require_config(cfg)
    check_path(cfg, z_from, z_to, dz)
    n = int(math.floor(abs(z_to - z_from) / dz + 1e-9))
    sign = 1.0 if z_to > z_from else -1.0
    zs = [z_from + sign * dz * k for k in range(n + 1)]
    if abs(zs[-1] - z_to) > 1e-12:
        zs.append(z_to)
    R = cfg.initial_rotation()
    return [(np.array([cfg.x0, cfg.y0, z]), R) for z in zs]


def probe(cfg: Config, poses: Sequence, out=None, progress: bool = False, snapshot_every: int = 0,
          tracker: Optional[FilmTracker] = None, overwrite: bool = False) -> Trajectory:
    """Move the object along ``poses`` [(centre, R), ...], equilibrating the film at each pose.

    Records area, dp, forces and torques per pose (and writes them to HDF5 when ``out`` is given,
    row by row; an existing ``out`` is replaced only if ``overwrite``). A pose whose film does not
    converge ends the probe with a failed status (its reason says which pose and why); the rows
    before it are kept. Every pose is checked (a centre of 3 numbers, a 3x3 rotation) before any
    work.

    Parameters
    ----------
    cfg : Config
        The parameters.
    poses : sequence of (array_like, array_like)
        ``(centre, R)`` of each pose, the first with the object above the film.
    out : str or Path, optional
        The run file to write.
    progress : bool, optional
        Whether to show a progress bar.
    snapshot_every : int, optional
        Store the film mesh every this many poses (0: never).
    tracker : FilmTracker, optional
        The tracker to continue (default: a new one).
    overwrite : bool, optional
        Replace ``out`` if it exists.

    Returns
    -------
    Trajectory
        The status, events and one row per pose.
    """
    cfg = require_config(cfg)
    try:
        poses = [(equilibria.as_centre(c), equilibria.as_rotation(R)) for c, R in poses]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"poses must be (centre, R) pairs: {exc}") from None
    if len(poses) == 0:
        raise ValueError("poses must hold at least one pose")
    if len(poses) > MAX_PROBE_POSES:
        raise ValueError(f"poses must hold at most {MAX_PROBE_POSES} poses, got {len(poses)}")
    if isinstance(snapshot_every, bool) or not isinstance(snapshot_every, int) or \
            not 0 <= snapshot_every <= 1_000_000:
        raise ValueError(f"snapshot_every must be an integer between 0 and 1000000, got {snapshot_every!r}")
    tracker = tracker or FilmTracker(cfg)
    if tracker.film is None:  # the first pose is checked before any file is written
        obj = equilibria.make_object(cfg, *poses[0])
        if obj.z_min() <= cfg.flat_height_above:
            raise ValueError(f"the path must start with the object above the film (z = {cfg.flat_height_above:.6g}); "
                             f"its first pose has the object's bottom at z = {obj.z_min():.6g}")
    with Recorder(cfg, "probe", out, progress, total=len(poses), snapshot_every=snapshot_every,
                  overwrite=overwrite) as rec:
        for k, (centre, R) in enumerate(poses):
            res = tracker.step(centre, R)
            if not res.converged:
                rec.traj.status = RunStatus.failure(f"pose {k} (z0 = {centre[2]:.4f}): {res.reason}")
                break
            rec.record(k, centre, R, res, tracker)
        else:
            rec.traj.status = RunStatus(Status.DETACHED if tracker.state is FilmState.BELOW else Status.COMPLETED)
    return rec.traj
