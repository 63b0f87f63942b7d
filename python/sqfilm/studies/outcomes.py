"""What a run's outcome is: one summary row per trajectory, orientation classes and their fractions."""

from __future__ import annotations

import math
from typing import Dict, Sequence

import numpy as np

from ..core.config import default_epsilon
from ..core.status import RunStatus

__all__ = ["ORIENTATIONS", "CLASS_TOL", "classify", "class_fractions", "wilson_interval", "SUMMARY_COLUMNS",
           "outcome"]

PI = math.pi

#: sorted folded angles beta = min(alpha, pi - alpha) of the cube's stable orientations
ORIENTATIONS = {
    "flat": (0.0, PI / 2, PI / 2),
    "diagonal": (PI / 4, PI / 4, PI / 2),
    "rotated": (math.acos(1 / math.sqrt(3)),) * 3,
}


#: How close (rad) the folded angles must be to a named orientation to be classified as it.
CLASS_TOL = 0.15


def classify(alpha, tol: float = CLASS_TOL) -> str:
    """flat / diagonal / rotated / other: the named orientation whose folded, sorted angles are all
    within ``tol`` rad of those of ``alpha`` (the cube's symmetry makes alpha and pi - alpha, and any
    order of the axes, the same orientation)."""
    beta = np.sort(np.minimum(np.asarray(alpha, float), PI - np.asarray(alpha, float)))
    for name, ref in ORIENTATIONS.items():
        if np.max(np.abs(beta - np.array(ref))) <= tol:
            return name
    return "other"


def class_fractions(rows: Sequence[dict], column: str = "class_end") -> Dict[str, tuple]:
    """For the finished runs among ``rows``: class -> (count, fraction, (low, high)) with the 95 %
    Wilson interval of the fraction; every named orientation and "other" is listed."""
    done = [r for r in rows if RunStatus.parse(r.get("status")).finished]
    n = len(done)
    out = {}
    for name in (*ORIENTATIONS, "other"):
        k = sum(1 for r in done if r.get(column) == name)
        out[name] = (k, k / n if n else float("nan"), wilson_interval(k, n))
    return out


def wilson_interval(k: int, n: int, z: float = 1.959964) -> tuple:
    """The Wilson score interval of a binomial proportion k / n (95 % by default)."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


SUMMARY_COLUMNS = (
    "name", "status", "lam", "phi0", "theta0", "psi0", "x0", "y0", "edge", "epsilon", "steps",
    "attach_step", "attach_z", "detach_step", "detach_z",
    "Fnz_min", "Fnz_max", "Fpz_min", "Fpz_max", "Fnz_after_attach", "Fnz_before_detach",
    "area_max", "alpha1_start", "alpha2_start", "alpha3_start", "alpha1_end", "alpha2_end", "alpha3_end",
    "class_start", "class_end", "r_xy_start", "r_xy_end", "drift", "seconds",
)


def outcome(name: str, data: dict) -> dict:
    """One summary row (keys :data:`SUMMARY_COLUMNS`) from a loaded trajectory file."""
    cfg = data["config"]
    t = data["trajectory"]
    n = len(t["step"])
    nan = float("nan")
    row = {key: nan for key in SUMMARY_COLUMNS}
    row.update(name=name, status=data["status"], lam=int(cfg["lam"]), phi0=cfg["phi0"], theta0=cfg["theta0"],
               psi0=cfg["psi0"], x0=cfg["x0"], y0=cfg["y0"], edge=cfg["edge"],
               epsilon=cfg["epsilon"] if cfg.get("epsilon") is not None else default_epsilon(cfg["bond"]),
               steps=n, attach_step=-1, detach_step=-1, class_start="", class_end="", seconds=0.0)
    if n == 0:
        return row
    z = t["centre"][:, 2]
    events = dict((kind, step) for kind, step in data["events"])
    step_index = {int(s): i for i, s in enumerate(t["step"])}
    if "attach" in events and events["attach"] in step_index:
        i = step_index[events["attach"]]
        row.update(attach_step=int(events["attach"]), attach_z=float(z[i]), Fnz_after_attach=float(t["Fn"][i, 2]))
    if "detach" in events and events["detach"] in step_index:
        i = step_index[events["detach"]]
        row.update(detach_step=int(events["detach"]), detach_z=float(z[i]))
        if i > 0:
            row["Fnz_before_detach"] = float(t["Fn"][i - 1, 2])
    att = t["attached"]
    if att.any():
        row.update(Fnz_min=float(t["Fn"][att, 2].min()), Fnz_max=float(t["Fn"][att, 2].max()),
                   Fpz_min=float(t["Fp"][att, 2].min()), Fpz_max=float(t["Fp"][att, 2].max()))
    row["area_max"] = float(t["area"].max())
    a0, a1 = t["alpha"][0], t["alpha"][-1]
    for k in range(3):
        row[f"alpha{k + 1}_start"] = float(a0[k])
        row[f"alpha{k + 1}_end"] = float(a1[k])
    if row["lam"] == 2:  # a sphere has no orientation to classify
        row["class_start"] = row["class_end"] = "sphere"
    else:
        row["class_start"], row["class_end"] = classify(a0), classify(a1)
    r = np.hypot(t["centre"][:, 0], t["centre"][:, 1])
    row.update(r_xy_start=float(r[0]), r_xy_end=float(r[-1]), drift=float(r[-1] - r[0]),
               seconds=float(t["seconds"].sum()))
    return row
