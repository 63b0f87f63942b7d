"""Richardson extrapolation of one equilibrium over self-similar meshes.

The sizing field's grading is a length, so scaling ``edge`` and ``edge_far`` by one ratio scales
the whole mesh: the levels are one family, whose error in every quantity falls as edge² (the
piecewise-linear film's order, measured in docs/validation.md). Two levels then cancel the
leading term; a third estimates what is left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .config import Config, require_config
from .equilibria import equilibrium

__all__ = ["richardson", "richardson_levels", "Richardson", "RICHARDSON_KEYS"]

#: The quantities extrapolated (attributes of EquilibriumResult).
RICHARDSON_KEYS = ("area", "dp", "Fn", "Fp", "taun", "taup")


@dataclass(frozen=True)
class Richardson:
    """Richardson extrapolation of an equilibrium over self-similar meshes.

    ``edges`` run from the finest (``cfg.edge``) to the coarsest, each ``ratio`` times the last,
    with ``edge_far`` scaled alike. ``results`` are the plain equilibria there. ``values[k]`` is
    the extrapolation of quantity k (``area``, ``dp``, ``Fn``, ``Fp``, ``taun``, ``taup``) from
    the two finest levels at the assumed ``order``; ``errors[k]`` estimates its error: with
    three levels, the difference from the extrapolation of the two coarsest levels scaled down by
    ``ratio**(order + 1) - 1`` (the next term of the error expansion); with two levels, the size
    of the extrapolation step itself (a bound, not an estimate). ``observed_order[k]`` (three
    levels) is ``log(|F2 - F1| / |F1 - F0|) / log(ratio)`` for F0 the finest, for the largest
    component.

    Parameters
    ----------
    edges : tuple of float
        The levels' edges, finest first [r_s].
    results : tuple of EquilibriumResult
        The levels' equilibria.
    order : float
        The assumed order of the error.
    ratio : float
        The edge ratio between levels.
    values, errors : dict
        The extrapolated quantities and their error estimates (units of EquilibriumResult).
    observed_order : dict
        The observed orders (three levels; empty with two).
    """

    edges: tuple
    results: tuple
    order: float
    ratio: float
    values: dict
    errors: dict
    observed_order: dict

    def to_json_dict(self) -> dict:
        """The JSON form: ``edges``, ``n_faces``, ``order``, ``ratio``, and for every quantity its
        value, ``<key>_error`` and (three levels) ``<key>_observed_order``.

        Returns
        -------
        dict
            Plain floats and lists.
        """

        def plain(v):
            return [float(x) for x in np.ravel(v)] if np.ndim(v) else float(v)

        out = {"edges": list(self.edges), "n_faces": [r.n_faces for r in self.results], "order": self.order,
               "ratio": self.ratio}
        for k in RICHARDSON_KEYS:
            out[k] = plain(self.values[k])
            out[k + "_error"] = plain(self.errors[k])
            if k in self.observed_order:
                out[k + "_observed_order"] = self.observed_order[k]
        return out


def richardson_levels(cfg: Config, levels: int = 2, ratio: float = 2.0, order: float = 2.0) -> tuple:
    """The configs of the levels, finest first, checked before any work.

    Parameters
    ----------
    cfg : Config
        The finest level (its ``correction`` must be off: the corrected film's error is of
        higher, mesh-dependent order).
    levels : int, optional
        2 or 3.
    ratio : float, optional
        The edge ratio between levels, 1.2 to 4.
    order : float, optional
        The assumed order of the error, 0.5 to 6.

    Returns
    -------
    tuple of Config
        ``cfg`` with ``edge`` and ``edge_far`` times ``ratio**k``, k = 0 .. levels - 1.

    Raises
    ------
    ValueError
        One line naming the argument and its range, or the level whose edge or far edge leaves
        Config's range.
    """
    cfg = require_config(cfg)
    if cfg.correction:
        raise ValueError("richardson extrapolates the plain film: set correction off")
    if isinstance(levels, bool) or levels not in (2, 3):
        raise ValueError(f"levels must be 2 or 3, got {levels!r}")
    if isinstance(ratio, bool) or not (isinstance(ratio, (int, float)) and math.isfinite(ratio) and 1.2 <= ratio <= 4.0):
        raise ValueError(f"ratio must be a number between 1.2 and 4, got {ratio!r}")
    if isinstance(order, bool) or not (isinstance(order, (int, float)) and math.isfinite(order) and 0.5 <= order <= 6.0):
        raise ValueError(f"order must be a number between 0.5 and 6, got {order!r}")
    far = cfg.edge_far_value
    cfgs = []
    for k in range(levels):
        try:
            cfgs.append(cfg.replace(edge=cfg.edge * ratio ** k, edge_far=far * ratio ** k))
        except ValueError as exc:
            raise ValueError(f"richardson level {k} (edge {cfg.edge * ratio ** k:.4g}, edge_far "
                             f"{far * ratio ** k:.4g}): {exc}; use a smaller ratio or fewer levels") from None
    return tuple(cfgs)


def richardson(cfg: Config, centre=None, R=None, attached: Optional[bool] = None, levels: int = 2,
               ratio: float = 2.0, order: float = 2.0, finest=None) -> Richardson:
    """Equilibria at ``levels`` edges ``cfg.edge * ratio**k`` and their Richardson extrapolation.

    Parameters
    ----------
    cfg : Config
        The finest level (``correction`` off).
    centre, R, attached
        The pose and contact state, as for :func:`~sqfilm.core.equilibria.equilibrium`.
    levels : int, optional
        2 or 3.
    ratio : float, optional
        The edge ratio between levels, 1.2 to 4.
    order : float, optional
        The assumed order of the error (2: the piecewise-linear film's).
    finest : EquilibriumResult, optional
        The equilibrium of ``cfg`` at this pose if already solved (it is then not solved again).

    Returns
    -------
    Richardson
        The levels, the extrapolated values and their error estimates.

    Raises
    ------
    ValueError
        For bad arguments (:func:`richardson_levels`), before any work.
    """
    cfgs = richardson_levels(cfg, levels, ratio, order)
    results = tuple(finest if (k == 0 and finest is not None) else equilibrium(c, centre=centre, R=R, attached=attached)
                    for k, c in enumerate(cfgs))
    q = ratio ** order - 1.0
    values, errors, observed = {}, {}, {}
    for k in RICHARDSON_KEYS:
        f = [np.asarray(getattr(r, k), dtype=float) for r in results]
        values[k] = f[0] + (f[0] - f[1]) / q
        if levels == 3:
            coarse = f[1] + (f[1] - f[2]) / q
            errors[k] = np.abs(values[k] - coarse) / (ratio ** (order + 1) - 1.0)
            i = int(np.argmax(np.abs(np.atleast_1d(f[0]))))
            d01, d12 = np.atleast_1d(f[0] - f[1])[i], np.atleast_1d(f[1] - f[2])[i]
            observed[k] = float(math.log(abs(d12 / d01)) / math.log(ratio)) if d01 != 0 and d12 != 0 else float("nan")
        else:
            errors[k] = np.abs(values[k] - f[0])
        if np.ndim(values[k]) == 0:
            values[k], errors[k] = float(values[k]), float(errors[k])
    return Richardson(edges=tuple(c.edge for c in cfgs), results=results, order=order, ratio=ratio,
                      values=values, errors=errors, observed_order=observed)
