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
from .probe import FilmTracker, Trajectory, orientation_angles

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
    traj = Trajectory()
    writer = None
    if out is not None:
        from .h5io import TrajectoryWriter

        writer = TrajectoryWriter(out, cfg, kind="run")
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.max_steps, unit="step", desc="fall")
    c = cfg.initial_centre().astype(float)
    R = cfg.initial_rotation()
    eps = cfg.epsilon_value
    weight = np.array([0.0, 0.0, -cfg.weight])
    try:
        for step in range(cfg.max_steps):
            try:
                make_object(cfg, c, R)
            except ValueError as exc:
                traj.status = f"failed: {exc}"
                break
            res = tracker.step(c, R)
            if not res.converged:
                traj.status = f"failed: step {step} (z0 = {c[2]:.4f}): {res.reason}"
                break
            f = res.forces
            row = dict(step=step, centre=c.copy(), R=R.copy(), alpha=orientation_angles(R), Fn=f["Fn"],
                       Fp=f["Fp"], taun=f["taun"], taup=f["taup"], area=res.area, dp=res.dp,
                       volume_lower=res.volume_lower, contact_length=f["contact_length"],
                       attached=res.attached, n_vertices=tracker.film.n_vertices,
                       solver_iterations=res.iterations, seconds=res.seconds)
            traj.rows.append(row)
            if res.event:
                traj.events.append((res.event, step))
            if writer is not None:
                writer.append(row)
                if res.event:
                    writer.event(res.event, step)
                if cfg.snapshot_every and step % cfg.snapshot_every == 0:
                    writer.snapshot(step, tracker.film.vertices, tracker.film.faces)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(z0=f"{c[2]:.3f}", state=tracker.state, Fnz=f"{f['Fn'][2]:+.3f}")
            if res.event == "detach":
                traj.status = "detached"
                break
            force = weight + f["Fn"] + f["Fp"]
            torque = f["taun"] + f["taup"]
            c = c + eps * force
            R = orthonormalize(rotation_step(torque, eps) @ R)
        else:
            traj.status = "completed"
    except KeyboardInterrupt:
        traj.status = "stopped"
        raise
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.close(traj.status)
    return traj
