"""The rules that judge the paper's claims: each reads the sweeps and returns a :class:`Finding`.

A rule is a function ``check_*(results, tolerances)``: it computes the numbers the claim is about
from the sweep summaries and trajectories, compares them with the claim by the thresholds of
:class:`~sqfilm.analysis.report.tolerances.Tolerances`, and raises :class:`NotRun` when the data it
needs is absent (a study not swept, or too few of its runs). Nothing here is hard-coded to a result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ...core.status import Status
from ..rundata import RunData, Sweep
from .tolerances import Tolerances

PI = math.pi
#: The verdicts a rule can give.
VERDICTS = ("agrees", "differs", "not run")


class NotRun(Exception):
    """The data a rule needs is absent."""


@dataclass
class Finding:
    """What a rule found: the measured numbers as text, and the verdict (one of :data:`VERDICTS`).

    Parameters
    ----------
    measured : str
        The measured numbers, as text.
    verdict : str
        One of :data:`VERDICTS`.
    """

    measured: str
    verdict: str


# ---------------------------------------------------------------------- the data
class Results:
    """The sweeps under a root directory, by kind (the one named like its kind if several).

    Parameters
    ----------
    sweeps : sequence of Sweep
        The sweeps to judge.
    """

    def __init__(self, sweeps: Sequence[Sweep]):
        self.sweeps = list(sweeps)
        self.by_kind: Dict[str, Sweep] = {}
        for s in self.sweeps:
            if s.kind not in self.by_kind or s.directory.name == s.kind:
                self.by_kind[s.kind] = s

    def sweep(self, kind: str) -> Sweep:
        """The sweep of one kind.

        Parameters
        ----------
        kind : str
            ``"shape"``, ``"orientation"``, ``"position"`` or ``"random"``.

        Returns
        -------
        Sweep
            The sweep.

        Raises
        ------
        NotRun
            If there is no sweep of that kind.
        """
        s = self.by_kind.get(kind)
        if s is None:
            raise NotRun(f"no {kind} sweep")
        return s

    def all_runs(self, *kinds: str) -> List[RunData]:
        """The runs of the sweeps of the given kinds.

        Parameters
        ----------
        *kinds : str
            Kinds of sweeps.

        Returns
        -------
        list of RunData
            Their runs, kind by kind.
        """
        return [r for k in kinds if k in self.by_kind for r in self.by_kind[k].runs]


def _f(x: float, nd: int = 3) -> str:
    return "nan" if x is None or not math.isfinite(x) else f"{x:.{nd}f}"


def _verdict(ok: bool) -> str:
    return "agrees" if ok else "differs"


def _finite(x) -> bool:
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _increasing(values: Sequence[float]) -> bool:
    return all(b > a for a, b in zip(values, values[1:]))


def _increasing_within(values: Sequence[float], noise: float) -> bool:
    """Increasing from the first to the last value, no neighbour falling by more than ``noise`` of
    its size (a measure whose noise is known)."""
    return values[-1] > values[0] and all(b >= a - noise * max(abs(a), abs(b)) for a, b in zip(values, values[1:]))


def _decreasing(values: Sequence[float]) -> bool:
    return all(b < a for a, b in zip(values, values[1:]))


def _shape_runs(res: Results, column: Optional[str] = None, need: int = 1, finished: bool = True) -> List[RunData]:
    """The centred shape runs by lam (finished ones, with a finite ``column``); NotRun if fewer
    than ``need``."""
    s = res.sweep("shape")
    runs = [r for r in s.runs if r.row is not None and (r.finished or not finished)
            and (column is None or _finite(r.value(column)))]
    runs = sorted(runs, key=lambda r: r.lam)
    if len({r.lam for r in runs}) < need:
        raise NotRun(f"needs finished shape runs of at least {need} values of lam (have {len(runs)})")
    return runs


def _per_lam(runs: Sequence[RunData], column: str, absolute: bool = False, nd: int = 3) -> Tuple[list, str]:
    vals = [abs(float(r.value(column))) if absolute else float(r.value(column)) for r in runs]
    text = ", ".join(f"λ={r.lam}: {_f(v, nd)}" for r, v in zip(runs, vals))
    return vals, text


def _attached(t: dict) -> np.ndarray:
    return np.asarray(t["attached"], dtype=bool)


def _max_alpha_change(t: dict) -> float:
    a = np.asarray(t["alpha"], dtype=float)
    return float(np.max(np.abs(a - a[0])))


def _named(res: Results) -> Dict[str, RunData]:
    s = res.sweep("orientation")
    out = {}
    for r in s.runs:
        name = str(r.labels.get("orientation", r.name))
        if r.labels.get("group") == "named" and r.row is not None and r.trajectory is not None:
            out[name] = r
    if not out:
        raise NotRun("no flat / diagonal / rotated run in the orientation sweep")
    return out


def _need(d: dict, keys: Sequence[str], what: str) -> None:
    missing = [k for k in keys if k not in d]
    if missing:
        raise NotRun(f"needs the {', '.join(missing)} run{'s' if len(missing) > 1 else ''} ({what})")


def sphere_run(res: Results) -> Optional[RunData]:
    """The centred sphere run of the orientation or shape sweep, if any.

    Parameters
    ----------
    res : Results
        The sweeps.

    Returns
    -------
    RunData or None
        The run.
    """
    for kind in ("orientation", "shape"):
        s = res.by_kind.get(kind)
        if s is None:
            continue
        for r in s.runs:
            if r.lam == 2 and r.row is not None and float(r.config.get("x0", 0)) == 0 and float(r.config.get("y0", 0)) == 0:
                return r
    return None


# ---------------------------------------------------------------------- 3.1 shape
def check_attach_height(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S1 (section 3.1): Attachment occurs close to z0 ≈ 6 (film near z = 5).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "attach_z")
    vals, text = _per_lam(runs, "attach_z")
    return Finding(f"attach z0: {text}", _verdict(all(abs(v - 6.0) <= tol.attach_z for v in vals)))


def check_attach_force_independent(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S2 (section 3.1): The network drag just after attachment seems independent of λ
    (fig. 2c).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "Fnz_after_attach", need=2)
    vals, text = _per_lam(runs, "Fnz_after_attach", absolute=True)
    spread = (max(vals) - min(vals)) / float(np.mean(vals))
    trend = "decreasing" if _decreasing(vals) else "increasing" if _increasing(vals) else "not monotone"
    return Finding(f"|Fn_z| after attach: {text}; spread {spread:.0%} of the mean, {trend} with λ",
                   _verdict(spread <= tol.independent_spread))


def check_detach_force_increases(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S3 (section 3.1): abs(Fn_z) instantaneously before detachment increases with λ (fig.
    2c).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "Fnz_before_detach", need=2)
    vals, text = _per_lam(runs, "Fnz_before_detach", absolute=True)
    return Finding(f"|Fn_z| before detach: {text}", _verdict(_increasing_within(vals, tol.detach_force_noise)))


def check_detach_force_limit(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S4 (section 3.1): The network drag before detachment tends to 2π r_s as λ grows.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "Fnz_before_detach", need=3)
    vals, _ = _per_lam(runs, "Fnz_before_detach", absolute=True)
    r_s = float(res.sweep("shape").base.get("r_s", 1.0))
    limit = 2 * PI * r_s * 2 * float(res.sweep("shape").base.get("gamma", 0.5))
    steps = np.diff(vals)
    # saturating: the mean increment over the upper half of the lambdas is below that over the
    # lower half (single increments carry the step-size noise of "one step before detachment")
    half = len(steps) // 2
    saturating = float(np.mean(steps[half:])) < float(np.mean(steps[:max(1, half)]))
    ok = _increasing_within(vals, tol.detach_force_noise) and saturating and max(vals) <= limit
    return Finding(f"increments {', '.join(_f(x, 2) for x in steps)} (λ={runs[0].lam}→{runs[-1].lam}); "
                   f"largest {_f(max(vals))} = {max(vals) / limit:.0%} of 2π r_s = {_f(limit)}", _verdict(ok))


def check_detach_height(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S5 (section 3.1): The interval of heights in contact grows with λ: the film stays on
    the top edges longer and detaches lower.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "detach_z", need=2)
    runs = [r for r in runs if _finite(r.value("attach_z"))]
    if len(runs) < 2:
        raise NotRun("needs two shape runs that attached and detached")
    det = [float(r.value("detach_z")) for r in runs]
    span = [float(r.value("attach_z")) - d for r, d in zip(runs, det)]
    text = ", ".join(f"λ={r.lam}: {_f(float(r.value('attach_z')), 2)}→{_f(d, 2)} (Δ {_f(s, 2)})"
                     for r, d, s in zip(runs, det, span))
    return Finding(f"attach→detach z0: {text}", _verdict(_decreasing(det) and _increasing(span)))


def check_max_network(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S6 (section 3.1): The maximum network drag is reached by the most cubic object.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "Fnz_max", need=2)
    vals, text = _per_lam(runs, "Fnz_max")
    return Finding(f"max Fn_z: {text}; largest at λ={runs[int(np.argmax(vals))].lam}", _verdict(_increasing(vals)))


def _pressure_vs_network(t: dict, tol: Tolerances) -> Tuple[float, float]:
    att = _attached(t)
    if att.sum() < 3:
        raise NotRun("a shape run has fewer than 3 attached steps")
    fn = np.asarray(t["Fn"])[att, 2]
    fp = np.asarray(t["Fp"])[att, 2]
    ratio = float(np.max(np.abs(fp)) / max(np.max(np.abs(fn)), 1e-300))
    strong = np.abs(fn) > tol.sign_floor * np.max(np.abs(fn))
    same = float(np.mean(np.sign(fp[strong]) == np.sign(fn[strong]))) if strong.any() else float("nan")
    return ratio, same


def check_pressure_small_same_sign(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S7 (section 3.1): The pressure drag is an order of magnitude smaller than the
    network drag and acts in the same direction.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = [r for r in _shape_runs(res) if r.trajectory is not None]
    if not runs:
        raise NotRun("no shape trajectory")
    parts, ok = [], True
    for r in runs:
        ratio, same = _pressure_vs_network(r.trajectory, tol)
        ok &= ratio <= tol.order_of_magnitude and same >= tol.same_sign_fraction
        parts.append(f"λ={r.lam}: {ratio:.3f}, {same:.0%}")
    return Finding("max|Fp_z|/max|Fn_z|, same sign: " + "; ".join(parts), _verdict(ok))


def check_max_pressure(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S8 (section 3.1): The pressure drag is smallest for the sphere; its maximum
    increases with λ.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "Fpz_max", need=2)
    vals, text = _per_lam(runs, "Fpz_max")
    return Finding(f"max Fp_z: {text}", _verdict(_increasing(vals) and runs[0].lam == min(r.lam for r in runs)))


def _interp_at(z: np.ndarray, y: np.ndarray, z0: float) -> float:
    order = np.argsort(z)
    zs, ys = z[order], y[order]
    if not (zs[0] <= z0 <= zs[-1]):
        return float("nan")
    return float(np.interp(z0, zs, ys))


def check_pressure_zero_mid(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S9 (section 3.1): Fp_z is negative after attachment, zero when the centre is level
    with the film, positive up to detachment.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = [r for r in _shape_runs(res) if r.trajectory is not None]
    if not runs:
        raise NotRun("no shape trajectory")
    parts, ok = [], True
    for r in runs:
        t = r.trajectory
        att = _attached(t)
        if att.sum() < 3:
            raise NotRun(f"{r.name} has fewer than 3 attached steps")
        z = np.asarray(t["centre"])[att, 2]
        fp = np.asarray(t["Fp"])[att, 2]
        mid = float(r.config.get("h", 10.0)) / 2
        at_mid = _interp_at(z, fp, mid) / np.max(np.abs(fp))
        first, last = fp[0], fp[-1]
        ok &= abs(at_mid) <= tol.zero_at_mid and first < 0 < last
        parts.append(f"λ={r.lam}: {first:+.3f} / {at_mid:+.1e}·max / {last:+.3f}")
    return Finding("Fp_z after attach / at z0=h/2 / before detach: " + "; ".join(parts), _verdict(ok))


def check_area_course(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S10 (section 3.1): The film area is π r_c² before attachment, minimal when the
    centre is level with the film and maximal just before detachment (fig. 2e).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = [r for r in _shape_runs(res) if r.trajectory is not None]
    if not runs:
        raise NotRun("no shape trajectory")
    parts, ok = [], True
    for r in runs:
        t = r.trajectory
        cfg = r.config
        area = np.asarray(t["area"], dtype=float)
        z = np.asarray(t["centre"])[:, 2]
        flat = PI * float(cfg.get("r_c", 4.0)) ** 2
        first_err = abs(area[0] - flat) / flat
        att = _attached(t)
        a_att, z_att = area[att], z[att]
        near = a_att <= a_att.min() + tol.near_min * (a_att.max() - a_att.min())
        z_min = 0.5 * (z_att[near].max() + z_att[near].min())
        mid = float(cfg.get("h", 10.0)) / 2
        events = dict(r.data["events"])
        index = {int(s): i for i, s in enumerate(t["step"])}
        i_det = index.get(events.get("detach"))
        i_max = int(np.argmax(area))
        before = (i_det - i_max) if i_det is not None else None
        ok &= (first_err <= tol.flat_area_rtol and abs(z_min - mid) <= tol.min_area_z and before is not None
               and 1 <= before <= tol.max_area_steps)
        parts.append(f"λ={r.lam}: A(0)/πr_c² − 1 = {first_err:.1e}, min at z0 ≈ {z_min:.2f}, max "
                     + (f"{before} step(s) before detach" if before is not None else "(no detachment)"))
    return Finding("; ".join(parts), _verdict(ok))


def check_stretch(res: Results, tol: Tolerances) -> Finding:
    """Judge claim S11 (section 3.1): The film stretches more before detachment as λ increases.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "area_max", need=2)
    vals, text = _per_lam(runs, "area_max")
    return Finding(f"max area: {text}", _verdict(_increasing(vals)))


# ---------------------------------------------------------------------- 3.2 orientation
def check_named_stable(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O1 (section 3.2): Flat, diagonal and rotated cubes falling centrally keep their
    orientation (negligible torque).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    named = _named(res)
    parts, ok = [], True
    for key in ("flat", "diagonal", "rotated"):
        if key not in named:
            continue
        r = named[key]
        change = _max_alpha_change(r.trajectory)
        kept = r.value("class_end", "") == r.value("class_start", "?")
        ok &= change <= tol.keep_alpha and r.finished
        parts.append(f"{key}: {change:.1e} rad{'' if r.finished else ' (' + r.status[:30] + ')'}"
                     f"{', class kept' if kept else ', class changed'}")
    return Finding("max |α_k − α_k(0)|: " + "; ".join(parts), _verdict(ok))


def _after_attach(named: Dict[str, RunData], res: Results) -> Dict[str, float]:
    vals = {k: abs(float(r.value("Fnz_after_attach"))) for k, r in named.items()
            if k in ("flat", "diagonal", "rotated") and _finite(r.value("Fnz_after_attach"))}
    s = sphere_run(res)
    if s is not None and _finite(s.value("Fnz_after_attach")):
        vals["sphere"] = abs(float(s.value("Fnz_after_attach")))
    return vals


def _ranked(vals: Dict[str, float]) -> str:
    return ", ".join(f"{k} {_f(v)}" for k, v in sorted(vals.items(), key=lambda kv: -kv[1]))


def _against_others(vals: Dict[str, float], name: str, others: str) -> Dict[str, float]:
    """``vals`` if it holds ``name`` and at least one other entry to compare it with (else NotRun)."""
    _need(vals, [name], "to compare")
    if len(vals) < 2:
        raise NotRun(f"needs the {name} run and at least one other {others}")
    return vals


def _named_column(res: Results, column: str) -> Dict[str, float]:
    return {k: float(r.value(column)) for k, r in _named(res).items() if _finite(r.value(column))}


def check_diagonal_attach(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O2 (section 3.2): The network force just after attachment is largest for the
    diagonal cube.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    vals = _against_others(_after_attach(_named(res), res), "diagonal", "orientation")
    return Finding(f"|Fn_z| after attach: {_ranked(vals)}", _verdict(max(vals, key=vals.get) == "diagonal"))


def check_rotated_attach(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O3 (section 3.2): The attachment jump is shortest for the rotated cube (it engulfs
    only the apex).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    cubes = {k: v for k, v in _after_attach(_named(res), res).items() if k != "sphere"}
    vals = _against_others(cubes, "rotated", "cube orientation")
    return Finding(f"|Fn_z| after attach: {_ranked(vals)}", _verdict(min(vals, key=vals.get) == "rotated"))


def check_rotated_most_negative(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O4 (section 3.2): The downward network force reaches its minimum for the rotated
    cube (largest cross-section).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    vals = _against_others(_named_column(res, "Fnz_min"), "rotated", "orientation")
    text = ", ".join(f"{k} {_f(v)}" for k, v in sorted(vals.items(), key=lambda kv: kv[1]))
    return Finding(f"min Fn_z: {text}", _verdict(min(vals, key=vals.get) == "rotated"))


def check_rotated_largest(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O5 (section 3.2): Of the three, the rotated cube experiences the largest network
    drag.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    vals = _against_others(_named_column(res, "Fnz_max"), "rotated", "orientation")
    return Finding(f"max Fn_z: {_ranked(vals)}", _verdict(max(vals, key=vals.get) == "rotated"))


def antisymmetry(t: dict, mid: float) -> float:
    """How far Fp_z is from antisymmetric about z0 = ``mid``: rms over the attached steps of
    Fp(z) + Fp(2 mid - z), relative to rms Fp(z), with Fp = 0 where the film is free (outside the
    attached interval). 0: exactly antisymmetric; about 1 when the two halves are unrelated.

    Parameters
    ----------
    t : dict
        A run's trajectory columns.
    mid : float
        The height of the mirror plane [r_s].

    Returns
    -------
    float
        The relative rms deviation.
    """
    att = _attached(t)
    z = np.asarray(t["centre"])[att, 2]
    fp = np.asarray(t["Fp"])[att, 2]
    if len(z) < 5:
        return float("nan")
    order = np.argsort(z)
    zs, fs = z[order], fp[order]
    mirror = 2 * mid - zs
    inside = (mirror >= zs[0]) & (mirror <= zs[-1])
    f_m = np.where(inside, np.interp(mirror, zs, fs), 0.0)
    return float(np.sqrt(np.mean((fs + f_m) ** 2)) / np.sqrt(np.mean(fs ** 2)))


def check_antisymmetry(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O6 (section 3.2): The pressure drag is nearly antisymmetric between attachment and
    detachment for the rotated and diagonal cubes, not for the flat cube.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    named = _named(res)
    _need(named, ["flat", "diagonal", "rotated"], "to compare")
    vals = {k: antisymmetry(named[k].trajectory, float(named[k].config.get("h", 10.0)) / 2)
            for k in ("flat", "diagonal", "rotated")}
    if not all(math.isfinite(v) for v in vals.values()):
        raise NotRun("an attached interval too short to mirror")
    ok = vals["rotated"] < vals["flat"] and vals["diagonal"] < vals["flat"]
    return Finding("rms(Fp(z)+Fp(h−z))/rms(Fp): " + ", ".join(f"{k} {v:.3f}" for k, v in vals.items()), _verdict(ok))


def _single_axis(res: Results) -> Dict[float, RunData]:
    s = res.sweep("orientation")
    out = {}
    for r in s.runs:
        if r.labels.get("group") == "single_axis" and r.row is not None and r.finished:
            out[round(float(r.config.get("phi0", 0.0)) / PI, 6)] = r
    if not out:
        raise NotRun("no finished single-axis run (tilt_x_*)")
    return out


def check_mirror_pairs(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O7 (section 3.2): Single-axis tilts α_2 = 0.1π and 0.4π are equivalent, as are 0.2π
    and 0.3π.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    fam = _single_axis(res)
    pairs = [(a, round(0.5 - a, 6)) for a in sorted(fam) if a < 0.25 and round(0.5 - a, 6) in fam]
    if not pairs:
        raise NotRun("needs a mirror pair of tilts (0.1π with 0.4π, or 0.2π with 0.3π)")
    parts, ok = [], True
    for a, b in pairs:
        ra, rb = fam[a], fam[b]
        # tilt phi about x ends at alpha_2; its mirror pi/2 - phi ends at pi/2 - alpha_2
        da = abs(float(ra.value("alpha2_end")) - (PI / 2 - float(rb.value("alpha2_end"))))
        dz = abs(float(ra.value("detach_z")) - float(rb.value("detach_z")))
        ok &= da <= tol.mirror_alpha and dz <= tol.mirror_z
        parts.append(f"{a:g}π/{b:g}π: Δα_2,end {da:.1e} rad, Δz_detach {dz:.1e}")
    return Finding("; ".join(parts), _verdict(ok))


def check_single_axis_flat(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O8 (section 3.2): A cube tilted about one axis is turned to the flat orientation
    (fig. 6a).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    fam = _single_axis(res)
    ends = {k: str(r.value("class_end", "")) for k, r in sorted(fam.items())}
    flat = sum(1 for v in ends.values() if v == "flat")
    text = ", ".join(f"{k:g}π→{v} (α_2 {float(fam[k].value('alpha2_end')) / PI:.3f}π)" for k, v in ends.items())
    return Finding(f"{flat}/{len(ends)} end flat: {text}", _verdict(flat == len(ends)))


def _wilson_text(k: int, n: int) -> Tuple[str, Tuple[float, float]]:
    from ...studies.outcomes import wilson_interval

    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} = {k / n:.2f} (95 % CI {lo:.2f}–{hi:.2f})", (lo, hi)


def _exact_named(r) -> bool:
    from ...studies.outcomes import classify

    alpha = [float(r.value(f"alpha{k}_start")) for k in (1, 2, 3)]
    return classify(alpha, tol=1e-6) != "other"


def check_grid_to_flat(res: Results, tol: Tolerances) -> Finding:
    """Judge claim O9 (section 3.2): Over the (φ0, θ0) grid, named starts stay; all other starts are
    rotated towards flat (fig. 6b).

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    s = res.sweep("orientation")
    # only runs that detached have a final orientation (a run stopped at max_steps has not)
    runs = [r for r in s.runs if r.labels.get("group") in ("grid", "single_axis") and r.row is not None
            and r.run_status.kind is Status.DETACHED]
    # named: starts that ARE a named orientation (to 1e-6 rad); a start merely near one is "other"
    named = [r for r in runs if _exact_named(r)]
    other = [r for r in runs if not _exact_named(r)]
    if not other:
        raise NotRun("no detached grid or single-axis run that starts off the named orientations")
    k = sum(1 for r in other if r.value("class_end", "") == "flat")
    text, (lo, _) = _wilson_text(k, len(other))
    kept = sum(1 for r in named if r.value("class_end") == r.value("class_start"))
    ok = lo > tol.likely and kept == len(named)
    return Finding(f"unstable starts ending flat: {text}; named starts keeping their class: {kept}/{len(named)}",
                   _verdict(ok))


# ---------------------------------------------------------------------- 3.3 position
def _position(res: Results) -> Dict[str, List[RunData]]:

    s = res.sweep("position")
    out: Dict[str, List[RunData]] = {}
    for r in s.runs:
        if r.trajectory is not None and len(r.trajectory["step"]) >= 2 and r.r_fraction > 0:
            out.setdefault(r.position_object, []).append(r)
    if not out:
        raise NotRun("no position run with trajectory rows")
    for v in out.values():
        v.sort(key=lambda run: run.r_fraction)
    return out


def _r_xy(r: RunData) -> Tuple[np.ndarray, np.ndarray]:
    c = np.asarray(r.trajectory["centre"])
    return c[:, 2], np.hypot(c[:, 0], c[:, 1])


def _common_height(runs: Sequence[RunData]) -> float:
    """The lowest z0 every run reaches: a detached run falls straight on (no film, no horizontal
    force), so it reaches every height; any other stops at its last."""
    lows = [float(r.trajectory["centre"][-1, 2]) for r in runs if not r.detached]
    return max(lows) if lows else -math.inf


def _drift_at(r: RunData, z_ref: float) -> float:
    z, rxy = _r_xy(r)
    if z_ref <= z.min():
        return float(rxy[int(np.argmin(z))] - rxy[0])
    return _interp_at(z, rxy, z_ref) - float(rxy[0])


def _drifts(groups: Dict[str, List[RunData]], objects: Sequence[str]) -> Tuple[Dict[str, float], str]:
    """Mean outward drift of each object, and how it was measured: over the starts (r_xy/r_c) at
    which every object's run detached (the whole drift), else, for all runs, up to the lowest
    height every run reaches (a run that stopped early cannot be followed further)."""

    done = [{round(r.r_fraction, 6): r for r in groups[o] if r.detached} for o in objects]
    common = sorted(set.intersection(*(set(d) for d in done))) if done else []
    if common:
        mean = {o: float(np.mean([_drift_at(d[f], -math.inf) for f in common])) for o, d in zip(objects, done)}
        return mean, "over the starts all detached (r_xy/r_c = " + ", ".join(f"{f:g}" for f in common) + ")"
    runs = [r for o in objects for r in groups[o]]
    z_ref = _common_height(runs)
    mean = {o: float(np.mean([_drift_at(r, z_ref) for r in groups[o]])) for o in objects}
    return mean, _zref_text(z_ref)


def _zref_text(z_ref: float) -> str:
    return "after detachment" if z_ref == -math.inf else f"at z0 = {z_ref:.2f} (lowest height all reach)"


def check_drift_outward(res: Results, tol: Tolerances) -> Finding:
    """Judge claim P1 (section 3.3): Off-centre objects move towards the nearest wall.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    groups = _position(res)
    runs = [r for v in groups.values() for r in v]
    drifts = [_drift_at(r, -math.inf) for r in runs]
    out = sum(1 for d in drifts if d > 0)
    unfinished = sum(1 for r in runs if not r.detached)
    touched = sum(1 for r in runs if int(r.value("wall_contact_step", -1)) >= 0)
    return Finding(f"{out}/{len(runs)} runs end further out; Δr_xy from {min(drifts):+.3f} to {max(drifts):+.3f}"
                   + (f"; {touched} met the wall and slid along it" if touched else "")
                   + (f" ({unfinished} stopped before detaching: drift up to their last step)" if unfinished else ""),
                   _verdict(out == len(runs)))


def check_sphere_drift(res: Results, tol: Tolerances) -> Finding:

    """Judge claim P2 (section 3.3): The sphere's outward drift is small and increases slightly with
    its initial r_xy.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    groups = _position(res)
    sph = groups.get("sphere", [])
    if len(sph) < 2:
        raise NotRun("needs at least two sphere starts")
    z_ref = _common_height(sph)
    d = [_drift_at(r, z_ref) for r in sph]
    text = ", ".join(f"{r.r_fraction:g}: {x:+.3f}" for r, x in zip(sph, d))
    return Finding(f"sphere Δr_xy {_zref_text(z_ref)} by r_xy/r_c: {text}", _verdict(_increasing(d) and d[0] > 0))


def check_flat_vs_sphere(res: Results, tol: Tolerances) -> Finding:
    """Judge claim P3 (section 3.3): Flat cubes drift more than the sphere, and more for λ = 10 than λ
    = 6.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    groups = _position(res)
    objs = [o for o in ("sphere", "flat06", "flat10") if o in groups]
    if len(objs) < 2 or objs == ["sphere"]:
        raise NotRun("needs the sphere and a flat cube (or both flat cubes)")
    mean, how = _drifts(groups, objs)
    return Finding(f"mean Δr_xy {how}: " + ", ".join(f"{o} {mean[o]:+.3f}" for o in objs),
                   _verdict(_increasing([mean[o] for o in objs])))


def check_diagonal_faces(res: Results, tol: Tolerances) -> Finding:
    """Judge claim P4 (section 3.3): A diagonal cube with slanted faces towards the wall drifts more
    than one with a vertical face towards it.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    groups = _position(res)
    _need(groups, ["diagonal_x", "diagonal_y"], "both diagonal cubes")
    mean, how = _drifts(groups, ["diagonal_x", "diagonal_y"])
    return Finding(f"mean Δr_xy {how}: vertical face to the wall (diagonal_x) {mean['diagonal_x']:+.3f}, "
                   f"slanted faces (diagonal_y) {mean['diagonal_y']:+.3f}",
                   _verdict(mean["diagonal_y"] > mean["diagonal_x"]))


def check_strongest_weakest(res: Results, tol: Tolerances) -> Finding:
    """Judge claim P5 (section 3.3): The wall effect is strongest for a flat cube, weakest for the
    sphere or the rotated cube.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    groups = _position(res)
    objs = list(groups)
    if len(objs) < 3 or not any(o.startswith("flat") for o in objs) or not ({"sphere", "rotated"} & set(objs)):
        raise NotRun("needs at least three objects, with a flat cube and the sphere or rotated cube")
    mean, how = _drifts(groups, objs)
    hi, lo = max(mean, key=mean.get), min(mean, key=mean.get)
    return Finding(f"mean Δr_xy {how}: " + ", ".join(f"{o} {v:+.3f}" for o, v in
                                                                    sorted(mean.items(), key=lambda kv: -kv[1])),
                   _verdict(hi.startswith("flat") and lo in ("sphere", "rotated")))


def _tilt(r: RunData) -> Tuple[float, float]:
    """(largest angle of the body axis N3 from the vertical over the fall, the radial component
    of N3 at that moment: > 0 when the top leans towards the nearest wall)."""
    R = np.asarray(r.trajectory["R"], dtype=float)
    n3 = R[:, :, 2]
    n3 = n3 * np.sign(n3[:, 2:3] + 1e-300)
    ang = np.arccos(np.clip(n3[:, 2], -1.0, 1.0))
    i = int(np.argmax(ang))
    c = np.asarray(r.trajectory["centre"])[i]
    radial = c[:2] / max(float(np.hypot(c[0], c[1])), 1e-300)
    return float(ang[i]), float(n3[i, :2] @ radial)


def check_flat_tilts(res: Results, tol: Tolerances) -> Finding:
    """Judge claim P6 (section 3.3): Off-centre, the flat orientation is no longer stable: the film
    tilts the cube.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    groups = _position(res)
    runs = [r for o in ("flat06", "flat10") for r in groups.get(o, []) if r.lam > 2]
    if not runs:
        raise NotRun("no off-centre flat cube")
    tilts = [_tilt(r) for r in runs]
    towards = sum(1 for _, lean in tilts if lean > 0)
    return Finding(f"largest tilt of N3 {min(t for t, _ in tilts):.3f}–{max(t for t, _ in tilts):.3f} rad over "
                   f"{len(runs)} runs; top leaning towards the wall in {towards}/{len(runs)}",
                   _verdict(all(t > tol.tilt_min for t, _ in tilts) and towards == len(runs)))


# ---------------------------------------------------------------------- conclusions
def check_drags_increase(res: Results, tol: Tolerances) -> Finding:
    """Judge claim C1 (section 4): Both the network and the pressure drag increase with λ.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = _shape_runs(res, "Fnz_max", need=2)
    runs = [r for r in runs if _finite(r.value("Fpz_max"))]
    fn = [float(r.value("Fnz_max")) for r in runs]
    fp = [float(r.value("Fpz_max")) for r in runs]
    return Finding(f"max Fn_z {_f(fn[0])}→{_f(fn[-1])}, max Fp_z {_f(fp[0])}→{_f(fp[-1])} "
                   f"(λ={runs[0].lam}→{runs[-1].lam}; monotone: {'yes' if _increasing(fn) else 'no'}, "
                   f"{'yes' if _increasing(fp) else 'no'})",
                   _verdict(_increasing(fn) and _increasing(fp)))


def check_metastable(res: Results, tol: Tolerances) -> Finding:
    """Judge claim C2 (section 4): Centrally, flat is the only stable orientation; diagonal and rotated
    are meta-stable.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    named = _named(res)
    exact = {k: r for k, r in named.items() if k in ("diagonal", "rotated")}
    if not exact:
        raise NotRun("needs the diagonal or rotated run")
    kept = all(r.value("class_end") == r.value("class_start") for r in exact.values())
    runs = [r for r in res.all_runs("orientation", "random") if r.row is not None and r.finished and r.lam > 2
            and r.labels.get("group") != "named"]
    other = [r for r in runs if r.value("class_start") == "other"]
    attracted = sum(1 for r in other if r.value("class_end") in ("diagonal", "rotated"))
    near = [r for r in runs if r.value("class_start") in ("diagonal", "rotated")]
    left = sum(1 for r in near if r.value("class_end") != r.value("class_start"))
    ok = kept and attracted == 0 and bool(other)
    return Finding(f"exact {'/'.join(exact)} keep their class: {'yes' if kept else 'no'}; "
                   f"{attracted}/{len(other)} off-named starts end diagonal or rotated; "
                   f"{left}/{len(near)} starts within 0.15 rad of diagonal/rotated leave it", _verdict(ok))


def check_random_flat(res: Results, tol: Tolerances) -> Finding:
    """Judge claim C3 (section 4): A cube falling centrally is highly likely to end in the flat
    orientation.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    from ...studies.outcomes import class_fractions

    s = res.sweep("random")
    rows = [r.row for r in s.runs if r.row is not None]
    frac = class_fractions(rows)
    n = frac.n
    if n == 0:
        raise NotRun("no detached random run")
    text = "; ".join(f"{k} {_wilson_text(v[0], n)[0]}" for k, v in frac.classes.items())
    if frac.left_out:
        text += f" ({frac.left_out_text()}: no final orientation)"
    return Finding(text, _verdict(frac["flat"][2][0] > tol.likely))


def check_bubble_size(res: Results, tol: Tolerances) -> Finding:
    """Judge claim C4 (section 4): Changing the bubble size (r_c, h) does not change the forces.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = [r for r in res.all_runs("tube", "shape", "orientation") if r.row is not None
            and r.run_status is not None and r.run_status.kind is Status.DETACHED and _finite(r.value("Fnz_max"))
            and float(r.config.get("x0", 0)) == 0 and float(r.config.get("y0", 0)) == 0
            and int(r.config.get("films", 1)) == 1]
    groups: Dict[tuple, Dict[tuple, float]] = {}
    for r in runs:
        c = r.config
        pose = (r.lam, round(float(c.get("phi0", 0)), 6), round(float(c.get("theta0", 0)), 6))
        groups.setdefault(pose, {})[(float(c.get("r_c", 4.0)), float(c.get("h", 10.0)))] = float(r.value("Fnz_max"))
    varied = {p: g for p, g in groups.items() if len(g) >= 2}
    if not varied:
        raise NotRun("no sweep varies the tube radius r_c or height h (sqfilm sweep tube)")

    def spread(values):
        values = list(values)
        return (max(values) - min(values)) / max(abs(v) for v in values) if len(values) >= 2 else 0.0

    parts, worst = [], 0.0
    for (lam, phi0, theta0), g in sorted(varied.items()):
        by_h: Dict[float, list] = {}
        by_rc: Dict[float, list] = {}
        for (r_c, h), v in g.items():
            by_h.setdefault(h, []).append(v)
            by_rc.setdefault(r_c, []).append(v)
        across_rc = max((spread(v) for v in by_h.values()), default=0.0)
        across_h = max((spread(v) for v in by_rc.values()), default=0.0)
        radii = sorted({r_c for r_c, _ in g})
        lo, hi = min(g.values()), max(g.values())
        what = "sphere" if lam == 2 else f"λ={lam}"
        parts.append(f"{what}: max Fn_z {_f(lo)}–{_f(hi)} over r_c = {', '.join(f'{x:g}' for x in radii)} "
                     f"({across_rc:.1%} across r_c, {across_h:.1%} across h at one r_c)")
        worst = max(worst, spread(g.values()))
    return Finding("; ".join(parts) + f"; largest spread {worst:.1%}", _verdict(worst <= tol.bubble_rtol))


def _rotation_below_mid(r: RunData) -> float:
    t = r.trajectory
    R = np.asarray(t["R"], dtype=float)
    z = np.asarray(t["centre"])[:, 2]
    cos = (np.einsum("nij,nij->n", R[:-1], R[1:]) - 1.0) / 2.0
    step = np.arccos(np.clip(cos, -1.0, 1.0))
    total = float(step.sum())
    if total <= 0:
        return float("nan")
    mid = float(r.config.get("h", 10.0)) / 2
    return float(step[z[1:] < mid].sum() / total)


def check_realignment_late(res: Results, tol: Tolerances) -> Finding:
    """Judge claim C5 (section 4): The realignment happens mostly as the film reaches the upper half of
    the cube, before detachment.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    runs = [r for r in res.all_runs("orientation", "random") if r.row is not None and r.finished
            and r.trajectory is not None and r.value("class_start") == "other"]
    if not runs:
        raise NotRun("no finished run starting off the named orientations (orientation or random sweep)")
    fr = np.array([_rotation_below_mid(r) for r in runs])
    fr = fr[np.isfinite(fr)]
    if not len(fr):
        raise NotRun("no run turned")
    return Finding(f"share of the turning done with z0 < h/2: median {np.median(fr):.0%} "
                   f"(range {fr.min():.0%}–{fr.max():.0%}, {len(fr)} runs)", _verdict(float(np.median(fr)) >= tol.late_fraction))


def check_offcentre_wall(res: Results, tol: Tolerances) -> Finding:
    """Judge claim C6 (section 4): Off-centre, the object is pushed towards the nearest wall and
    tipped.

    Parameters
    ----------
    res : Results
        The sweeps.
    tol : Tolerances
        The thresholds of the rule.

    Returns
    -------
    Finding
        The measured numbers and the verdict.

    Raises
    ------
    NotRun
        If the sweeps lack the runs the claim needs.
    """
    a = check_drift_outward(res, tol)
    b = check_flat_tilts(res, tol)
    ok = a.verdict == "agrees" and b.verdict == "agrees"
    return Finding(f"{a.measured}; {b.measured}", _verdict(ok))


