"""What a run's outcome is: one summary row per trajectory, orientation classes and their fractions."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Sequence, Tuple

import numpy as np
from scipy.stats import binomtest

from ..core.config import default_epsilon
from ..core.status import RunStatus, Status

__all__ = ["ORIENTATIONS", "CLASS_TOL", "classify", "ClassFractions", "class_fractions", "wilson_interval", "SUMMARY_COLUMNS",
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
    order of the axes, the same orientation).

    Parameters
    ----------
    alpha : array_like, shape (3,)
        The angles of the body axes with the z axis [rad].
    tol : float, optional
        The tolerance [rad].

    Returns
    -------
    str
        ``"flat"``, ``"diagonal"``, ``"rotated"`` or ``"other"``.
    """
    beta = np.sort(np.minimum(np.asarray(alpha, float), PI - np.asarray(alpha, float)))
    for name, ref in ORIENTATIONS.items():
        if np.max(np.abs(beta - np.array(ref))) <= tol:
            return name
    return "other"


@dataclass(frozen=True)
class ClassFractions:
    """The final orientation classes of a sample of falls.

    The sample is the runs that detached: a run stopped at ``max_steps`` (``completed``) has no
    final orientation yet, and failed or interrupted runs none at all, so they are left out and
    counted in ``left_out`` (status kind -> number of runs). ``classes``: class -> (count,
    fraction, (low, high)) with the 95 % Wilson interval; every named orientation and "other" is
    listed.

    Parameters
    ----------
    n : int
        Size of the sample (detached runs).
    classes : dict
        Class -> (count, fraction, (low, high)).
    left_out : dict, optional
        Status kind -> runs left out.
    """

    n: int
    classes: Dict[str, Tuple[int, float, Tuple[float, float]]]
    left_out: Dict[str, int] = field(default_factory=dict)

    def __getitem__(self, name: str) -> Tuple[int, float, Tuple[float, float]]:
        return self.classes[name]

    def left_out_text(self) -> str:
        """``"2 completed, 1 failed left out"``, or ``""`` if none was.

        Returns
        -------
        str
            The text.
        """
        parts = [f"{k} {name}" for name, k in sorted(self.left_out.items()) if k]
        return (", ".join(parts) + " left out") if parts else ""


def class_fractions(rows: Sequence[dict], column: str = "class_end") -> ClassFractions:
    """The classes of the detached runs among the summary ``rows`` (see :class:`ClassFractions`).

    Parameters
    ----------
    rows : sequence of dict
        Summary rows (:func:`outcome`).
    column : str, optional
        The class column (``class_end`` or ``class_start``).

    Returns
    -------
    ClassFractions
        The classes with their intervals.
    """
    statuses = [RunStatus.parse(r.get("status")) for r in rows]
    done = [r for r, st in zip(rows, statuses) if st.kind is Status.DETACHED]
    left_out: Dict[str, int] = {}
    for st in statuses:
        if st.kind is not Status.DETACHED:
            left_out[st.kind.value] = left_out.get(st.kind.value, 0) + 1
    n = len(done)
    classes = {}
    for name in (*ORIENTATIONS, "other"):
        k = sum(1 for r in done if r.get(column) == name)
        classes[name] = (k, k / n if n else float("nan"), wilson_interval(k, n))
    return ClassFractions(n, classes, left_out)


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple:
    """The Wilson score interval of a binomial proportion k / n (95 % by default); (0, 1) for n = 0.

    Parameters
    ----------
    k : int
        Successes.
    n : int
        Trials.
    confidence : float, optional
        Confidence level.

    Returns
    -------
    tuple of float
        ``(low, high)``.
    """
    if n <= 0:
        return (0.0, 1.0)
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


SUMMARY_COLUMNS = (
    "name", "status", "lam", "phi0", "theta0", "psi0", "x0", "y0", "edge", "epsilon", "steps",
    "attach_step", "attach_z", "detach_step", "detach_z",
    "Fnz_min", "Fnz_max", "Fpz_min", "Fpz_max", "Fnz_after_attach", "Fnz_before_detach",
    "area_max", "alpha1_start", "alpha2_start", "alpha3_start", "alpha1_end", "alpha2_end", "alpha3_end",
    "class_start", "class_end", "r_xy_start", "r_xy_end", "drift", "seconds",
)


def outcome(name: str, data: dict) -> dict:
    """One summary row (keys :data:`SUMMARY_COLUMNS`) from a loaded trajectory file.

    Parameters
    ----------
    name : str
        The run's name.
    data : dict
        The loaded run file (:func:`sqfilm.io.h5io.load`).

    Returns
    -------
    dict
        The row; NaN (and -1 for steps) where the run has no such value.
    """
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
