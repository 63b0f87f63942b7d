"""Reading the tube and foam studies: per-film passages, wall contacts, fractions after each film.

The foam study (:func:`sqfilm.studies.catalogue.foam_runs`) has three groups of runs, told apart
by their ``group`` label: ``offcentre`` (objects started off the axis, through six films),
``random`` (cubes in random orientations through four films) and ``short`` (bubbles so short that
two films hold the object at once). The tube study varies the tube radius and the bubble length
for one film.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional, Tuple, Union

import numpy as np

from ..core.foam import FILM_STATE_CODES
from ..studies.outcomes import film_passages, wilson_interval
from .rundata import RunData, Sweep

__all__ = ["group_runs", "flat_after_each_film", "offcentre_table", "double_attachment", "tube_table",
           "wall_contact"]


def group_runs(sweep: Sweep, group: str) -> List[RunData]:
    """The runs of ``group`` with trajectory rows, in the sweep's order.

    Parameters
    ----------
    sweep : Sweep
        A foam or tube sweep.
    group : str
        The group label (``offcentre``, ``random``, ``short``).

    Returns
    -------
    list of RunData
        The runs.
    """
    return [r for r in sweep.present if r.labels.get("group") == group]


def flat_after_each_film(source: Union[str, Path, Sweep]) -> List[Tuple[int, int, Tuple[float, float]]]:
    """For each film of the foam's random group: (runs flat just after passing it, runs that passed
    it, 95 % Wilson interval of the fraction). A run that did not pass a film (failed, stopped) is
    not counted for it or the films below.

    Parameters
    ----------
    source : str, Path or Sweep
        A foam sweep or its directory.

    Returns
    -------
    list of (int, int, (float, float))
        One entry per film, top first.
    """
    sweep = source if isinstance(source, Sweep) else Sweep(source)
    runs = group_runs(sweep, "random")
    if not runs:
        return []
    films = max(int(r.config.get("films", 1)) for r in runs)
    out = []
    for k in range(films):
        classes = []
        for r in runs:
            passages = film_passages(r.data)
            if k < len(passages) and passages[k]["detach_step"] >= 0:
                classes.append(passages[k]["class"])
        flat = sum(1 for c in classes if c == "flat")
        out.append((flat, len(classes), wilson_interval(flat, len(classes))))
    return out


def wall_contact(run: RunData) -> Optional[dict]:
    """Where a run's object first met the wall: ``step``, ``z0``, ``r_xy`` and ``film`` (the film
    holding it then, -1 if none).

    Parameters
    ----------
    run : RunData
        A run of a sweep.

    Returns
    -------
    dict or None
        None if it never did.
    """
    data = run.data
    t = run.trajectory
    if t is None:
        return None
    index = {int(s): i for i, s in enumerate(t["step"])}
    for kind, step in data["events"]:
        if kind == "wall_contact" and step in index:
            i = index[step]
            attached = np.flatnonzero(t["film_state"][i] == FILM_STATE_CODES["attached"])
            return {"step": int(step), "z0": float(t["centre"][i, 2]), "r_xy": float(np.hypot(*t["centre"][i, :2])),
                    "film": int(attached[-1]) if len(attached) else -1}
    return None


def offcentre_table(sweep: Sweep) -> List[dict]:
    """One entry per off-centre foam run: ``name``, ``object``, ``r_fraction``, ``status``, the r_xy
    after each film it passed (``r_xy_after``, one per film, NaN where it did not pass) and where it
    met the wall (``wall``: :func:`wall_contact`).

    Parameters
    ----------
    sweep : Sweep
        A foam or tube sweep.

    Returns
    -------
    list of dict
        The entries, in the sweep's order.
    """
    rows = []
    for r in group_runs(sweep, "offcentre"):
        passages = film_passages(r.data)
        rows.append({"name": r.name, "object": r.position_object, "r_fraction": r.r_fraction, "status": r.status,
                     "r_c": float(r.config.get("r_c", 4.0)),
                     "r_xy_after": [p["r_xy"] for p in passages], "wall": wall_contact(r)})
    return rows


def double_attachment(run: RunData) -> dict:
    """How two films held a run's object at once: ``steps`` (the number of steps with two attached),
    ``z_range`` (z0 from the first to the last such step), ``pairs`` (the film pairs),
    ``max_force`` (the largest upward film force Fn_z + Fp_z summed over the films at such a step)
    and ``upper``, ``lower`` (the upper and the lowest attached film's parts of it there: the two
    may pull in opposite directions, so a share of the sum would say nothing).

    Parameters
    ----------
    run : RunData
        A run of a sweep.

    Returns
    -------
    dict
        As above.
    """
    t = run.trajectory
    attached = t["film_state"] == FILM_STATE_CODES["attached"]
    both = np.flatnonzero(attached.sum(axis=1) >= 2)
    out = {"steps": int(len(both)), "z_range": (float("nan"), float("nan")), "pairs": [], "max_force": float("nan"),
           "upper": float("nan"), "lower": float("nan")}
    if not len(both):
        return out
    z = np.asarray(t["centre"])[:, 2]
    fz = np.asarray(t["film_Fn"])[:, :, 2] + np.asarray(t["film_Fp"])[:, :, 2]
    total = fz[both].sum(axis=1)
    j = int(np.argmax(total))
    i = both[j]
    pair = np.flatnonzero(attached[i])
    out.update(z_range=(float(z[both[0]]), float(z[both[-1]])),
               pairs=sorted({tuple(int(k) for k in np.flatnonzero(attached[s])) for s in both}),
               max_force=float(total[j]), upper=float(fz[i, pair[0]]), lower=float(fz[i, pair[-1]]))
    return out


def tube_table(sweep: Sweep) -> Dict[str, Dict[Tuple[float, float], float]]:
    """Max Fn_z of each finished tube-study run.

    Parameters
    ----------
    sweep : Sweep
        A foam or tube sweep.

    Returns
    -------
    dict
        ``{object: {(r_c, bubble length): max Fn_z}}``.
    """
    out: Dict[str, Dict[Tuple[float, float], float]] = {}
    for r in sweep.runs:
        if r.row is None or not r.finished:
            continue
        value = float(r.value("Fnz_max"))
        if not np.isfinite(value):
            continue
        key = (float(r.config.get("r_c", 4.0)), float(r.labels.get("bubble_length", float(r.config.get("h", 10.0)) / 2)))
        out.setdefault(str(r.labels.get("object", r.name)), {})[key] = value
    return out
