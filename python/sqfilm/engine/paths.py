"""The vertical path of a probe: its poses counted and checked before any work (no core needed)."""

from __future__ import annotations

import math
import numbers

from ..core.config import Config

__all__ = ["check_path", "pose_count", "MAX_PROBE_POSES", "MIN_DZ"]

#: The most poses one probe may visit.
MAX_PROBE_POSES = 100_000
#: The smallest step between poses (L): below it the poses differ by less than the solver resolves.
MIN_DZ = 1e-5


def pose_count(z_from: float, z_to: float, dz: float) -> int:
    """The number of poses of the path ``z_from -> z_to`` in steps of ``dz`` (both ends included,
    the last step shorter if ``dz`` does not divide the path).

    Parameters
    ----------
    z_from, z_to : float
        The first and last height [L].
    dz : float
        The step [L].

    Returns
    -------
    int
        The number of poses.
    """
    span = abs(z_to - z_from)
    n = int(math.floor(span / dz + 1e-9))
    return n + 1 + (1 if abs(span - n * dz) > 1e-12 else 0)


def check_path(cfg: Config, z_from: float, z_to: float, dz: float, names=("z_from", "z_to", "dz")) -> int:
    """Check a vertical path (each end inside the tube, a step between MIN_DZ and the tube height,
    at most MAX_PROBE_POSES poses) before any work; returns its number of poses. ValueError (one
    line) naming the bad value by ``names``.

    Parameters
    ----------
    cfg : Config
        The parameters (the tube, the object).
    z_from, z_to : float
        The first and last height [L].
    dz : float
        The step [L].
    names : tuple of str, optional
        How the three values are named in messages.

    Returns
    -------
    int
        The number of poses.
    """
    n_from, n_to, n_dz = names
    for name, value in ((n_from, z_from), (n_to, z_to), (n_dz, dz)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
            raise ValueError(f"{name} must be a finite number, got {value!r}")
    if not MIN_DZ <= dz <= cfg.h:
        raise ValueError(f"{n_dz} must be a number between {MIN_DZ:g} and the tube height h = {cfg.h:g} "
                         f"(the path goes from {n_from} to {n_to}), got {dz!r}")
    if z_from == z_to:
        raise ValueError(f"{n_from} and {n_to} must differ, both are {z_from!r}")
    for name, z in ((n_from, z_from), (n_to, z_to)):
        try:
            cfg.replace(z0=float(z))
        except ValueError as exc:
            text = str(exc)
            raise ValueError(name + text[2:] if text.startswith("z0 ") else f"{name}: {text}") from None
    count = pose_count(z_from, z_to, dz)
    if count > MAX_PROBE_POSES:
        raise ValueError(f"the path from z = {z_from!r} to {z_to!r} in steps of {n_dz} {dz!r} has {count} poses, "
                         f"more than {MAX_PROBE_POSES}; use a larger {n_dz}")
    return count


