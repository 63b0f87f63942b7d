"""The quasi-static fall (SPEC section 1, "Quasi-static fall"; issue 5).

Each iteration equilibrates the film with the object fixed (the attach/slide/detach engine of
:mod:`sqfilm.probe`), then moves the object by epsilon F and turns it by R_j = R_z(eps tau_z)
R_y(eps tau_y) R_x(eps tau_x) about its centre. The run ends after detachment (the film has then
re-equilibrated flat), at ``max_steps``, or when the object would leave the tube.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .config import Config
from .probe import FilmTracker, Recorder, Trajectory

__all__ = ["simulate", "rotation_step", "orthonormalize"]


def rotation_step(tau, eps: float) -> np.ndarray:
    """R_j = R_z(eps tau_z) R_y(eps tau_y) R_x(eps tau_x) (the paper's product, right-hand rule)."""
    from .config import _rx, _ry, _rz

    t = eps * np.asarray(tau, dtype=float)
    return _rz(t[2]) @ _ry(t[1]) @ _rx(t[0])


def orthonormalize(R: np.ndarray) -> np.ndarray:
    """The rotation nearest to R (polar decomposition): keeps the product of thousands of
    steps orthonormal to machine precision instead of letting round-off accumulate."""
    U, _, Vt = np.linalg.svd(R)
    Q = U @ Vt
    if np.linalg.det(Q) < 0:  # cannot happen for a product of rotations; kept as a guard
        U[:, -1] = -U[:, -1]
        Q = U @ Vt
    return Q


def simulate(cfg: Config, out=None, progress: bool = True, tracker: Optional[FilmTracker] = None) -> Trajectory:
    """Run the fall from ``cfg.initial_centre()`` / ``cfg.initial_rotation()``.

    Returns the trajectory (rows as in :func:`sqfilm.probe.probe`) and writes it to HDF5 when
    ``out`` is given, row by row. Status: ``detached`` (the normal end), ``completed`` (max_steps
    reached first), ``stopped`` (interrupted) or ``failed: <reason>``.
    """
    from .equilibria import make_object

    tracker = tracker or FilmTracker(cfg)
    c = cfg.initial_centre().astype(float)
    R = cfg.initial_rotation()
    eps = cfg.epsilon_value
    weight = np.array([0.0, 0.0, -cfg.weight])
    with Recorder(cfg, "run", out, progress, total=cfg.max_steps, snapshot_every=cfg.snapshot_every) as rec:
        for step in range(cfg.max_steps):
            try:
                make_object(cfg, c, R)
            except ValueError as exc:
                rec.traj.status = f"failed: {exc}"
                break
            res = tracker.step(c, R)
            if not res.converged:
                rec.traj.status = f"failed: step {step} (z0 = {c[2]:.4f}): {res.reason}"
                break
            rec.record(step, c, R, res, tracker)
            if res.event == "detach":
                rec.traj.status = "detached"
                break
            f = res.forces
            c = c + eps * (weight + f["Fn"] + f["Fp"])
            R = orthonormalize(rotation_step(f["taun"] + f["taup"], eps) @ R)
        else:
            rec.traj.status = "completed"
    return rec.traj

