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

from .config import Config
from .equilibria import equilibrium

__all__ = ["richardson", "Richardson", "RICHARDSON_KEYS"]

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
    levels) is log(|F2 - F1| / |F1 - F0|) / log(ratio) for F0 the finest, for the largest
    component.
    """

    edges: tuple
    results: tuple
    order: float
    ratio: float
    values: dict
    errors: dict
    observed_order: dict

    def to_json_dict(self) -> dict:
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


def richardson(cfg: Config, centre=None, R=None, attached: Optional[bool] = None, levels: int = 2,
               ratio: float = 2.0, order: float = 2.0) -> Richardson:
    """Equilibria at ``levels`` (2 or 3) edges ``cfg.edge * ratio**k`` and their Richardson
    extrapolation at ``order`` (2: the piecewise-linear film's). Needs ``cfg.correction`` off
    (the corrected film's error is of higher, mesh-dependent order). ValueError for bad
    arguments, including a coarsest level whose edge or far edge leaves Config's range."""
    if cfg.correction:
        raise ValueError("richardson extrapolates the plain film: set correction off")
    if isinstance(levels, bool) or levels not in (2, 3):
        raise ValueError(f"levels must be 2 or 3, got {levels!r}")
    if not (isinstance(ratio, (int, float)) and math.isfinite(ratio) and 1.2 <= ratio <= 4.0):
        raise ValueError(f"ratio must be a number between 1.2 and 4, got {ratio!r}")
    if not (isinstance(order, (int, float)) and math.isfinite(order) and 0.5 <= order <= 6.0):
        raise ValueError(f"order must be a number between 0.5 and 6, got {order!r}")
    far = cfg.edge_far_value
    cfgs = []
    for k in range(levels):
        try:
            cfgs.append(cfg.replace(edge=cfg.edge * ratio ** k, edge_far=far * ratio ** k))
        except ValueError as exc:
            raise ValueError(f"richardson level {k} (edge {cfg.edge * ratio ** k:.4g}, edge_far "
                             f"{far * ratio ** k:.4g}): {exc}; use a smaller ratio or fewer levels") from None
    results = tuple(equilibrium(c, centre=centre, R=R, attached=attached) for c in cfgs)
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
