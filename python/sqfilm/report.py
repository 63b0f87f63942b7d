"""docs/reproduction.md: the paper's claims (sections 3.1-3.3 and the conclusions) against our sweeps.

:func:`write_report` reads a directory of sweep directories (``shape``, ``orientation``,
``position``, ``random``; any subset), draws the figures (:mod:`sqfilm.figures`) and writes a
markdown file with

* a header: the sqfilm version, and the resolution (edge, epsilon) of each sweep's base config;
* a table with one row per claim of :data:`CLAIMS`: the claim, the rule that judges it, our
  measured numbers, the verdict (``agrees`` / ``differs`` / ``not run``) and, where we differ, why
  we believe our number (a note kept with the claim, citing docs/validation.md);
* the figures, embedded by relative paths.

Every verdict comes from the claim's rule applied to the summaries and trajectories: nothing is
hard-coded. ``not run`` means the data a rule needs is absent (a study not swept, or too few runs
of it in a reduced sweep).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .figures import FINISHED, RunData, Sweep, find_sweeps, make_figures

__all__ = ["write_report", "CLAIMS", "Claim", "Finding", "Results", "evaluate", "VERDICTS"]

PI = math.pi
VERDICTS = ("agrees", "differs", "not run")

# ---------------------------------------------------------------------- tolerances of the rules
#: attachment "close to z0 = 6": |attach_z - 6| at most this
ATTACH_TOL = 0.1
#: "independent of lam": (max - min) / mean of |Fn_z| after attachment at most this
INDEPENDENT_SPREAD = 0.2
#: "an order of magnitude smaller": max|Fp_z| / max|Fn_z| at most this
ORDER_OF_MAGNITUDE = 0.2
#: "same direction": Fp_z and Fn_z of one sign on at least this fraction of the attached steps where
#: |Fn_z| exceeds SIGN_FLOOR of its maximum (near the zero crossing the sign is noise)
SAME_SIGN_FRACTION = 0.9
SIGN_FLOOR = 0.1
#: the pressure drag vanishes at z0 = h/2: |Fp_z(h/2)| at most this fraction of max|Fp_z|
ZERO_AT_MID = 0.02
#: "minimum area when the centre is level with the film": centre of the near-minimal region within
#: this of h/2 (near-minimal: within NEAR_MIN of the area's range above its minimum)
MIN_AREA_TOL = 0.15
NEAR_MIN = 0.01
#: "maximum just before detachment": the largest area is at most this many steps before it
MAX_AREA_STEPS = 3
#: the area before attachment equals pi r_c^2 to this relative accuracy
FLAT_AREA_RTOL = 1e-3
#: "orientation does not change": max_k |alpha_k(t) - alpha_k(0)| over the fall at most this (rad)
KEEP_ALPHA = 1e-3
#: single-axis mirror pairs: |alpha_2,end(phi) - (pi/2 - alpha_2,end(pi/2 - phi))| at most this (rad)
MIRROR_ALPHA = 0.02
MIRROR_Z = 0.02
#: "highly likely flat": the 95 % Wilson interval of the flat fraction lies above this
LIKELY = 0.5
#: an off-centre flat cube "tilts": its N3 leaves the vertical by more than this (rad)
TILT_MIN = 1e-2
#: "mostly in the upper half": at least this fraction of a run's rotation happens with z0 < h/2
LATE_FRACTION = 0.5
#: bubble size "does not affect the forces": max Fn_z equal to this relative tolerance
BUBBLE_RTOL = 0.05


class NotRun(Exception):
    """The data a rule needs is absent."""


@dataclass
class Finding:
    measured: str
    verdict: str


@dataclass(frozen=True)
class Claim:
    key: str
    section: str
    claim: str
    rule: str
    check: Callable[["Results"], Finding]
    note: str = ""


# ---------------------------------------------------------------------- the data
class Results:
    """The sweeps under a root directory, by kind (the one named like its kind if several)."""

    def __init__(self, sweeps: Sequence[Sweep]):
        self.sweeps = list(sweeps)
        self.by_kind: Dict[str, Sweep] = {}
        for s in self.sweeps:
            if s.kind not in self.by_kind or s.directory.name == s.kind:
                self.by_kind[s.kind] = s

    def sweep(self, kind: str) -> Sweep:
        s = self.by_kind.get(kind)
        if s is None:
            raise NotRun(f"no {kind} sweep")
        return s

    def all_runs(self, *kinds: str) -> List[RunData]:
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


def _sphere(res: Results) -> Optional[RunData]:
    for kind in ("orientation", "shape"):
        s = res.by_kind.get(kind)
        if s is None:
            continue
        for r in s.runs:
            if r.lam == 2 and r.row is not None and float(r.config.get("x0", 0)) == 0 and float(r.config.get("y0", 0)) == 0:
                return r
    return None


# ---------------------------------------------------------------------- 3.1 shape
def check_attach_height(res: Results) -> Finding:
    runs = _shape_runs(res, "attach_z")
    vals, text = _per_lam(runs, "attach_z")
    return Finding(f"attach z0: {text}", _verdict(all(abs(v - 6.0) <= ATTACH_TOL for v in vals)))


def check_attach_force_independent(res: Results) -> Finding:
    runs = _shape_runs(res, "Fnz_after_attach", need=2)
    vals, text = _per_lam(runs, "Fnz_after_attach", absolute=True)
    spread = (max(vals) - min(vals)) / float(np.mean(vals))
    trend = "decreasing" if _decreasing(vals) else "increasing" if _increasing(vals) else "not monotone"
    return Finding(f"|Fn_z| after attach: {text}; spread {spread:.0%} of the mean, {trend} with λ",
                   _verdict(spread <= INDEPENDENT_SPREAD))


def check_detach_force_increases(res: Results) -> Finding:
    runs = _shape_runs(res, "Fnz_before_detach", need=2)
    vals, text = _per_lam(runs, "Fnz_before_detach", absolute=True)
    return Finding(f"|Fn_z| before detach: {text}", _verdict(_increasing(vals)))


def check_detach_force_limit(res: Results) -> Finding:
    runs = _shape_runs(res, "Fnz_before_detach", need=3)
    vals, _ = _per_lam(runs, "Fnz_before_detach", absolute=True)
    r_s = float(res.sweep("shape").base.get("r_s", 1.0))
    limit = 2 * PI * r_s * 2 * float(res.sweep("shape").base.get("gamma", 0.5))
    steps = np.diff(vals)
    # saturating: the mean increment over the upper half of the lambdas is below that over the
    # lower half (single increments carry the step-size noise of "one step before detachment")
    half = len(steps) // 2
    saturating = float(np.mean(steps[half:])) < float(np.mean(steps[:max(1, half)]))
    ok = _increasing(vals) and saturating and max(vals) <= limit
    return Finding(f"increments {', '.join(_f(x, 2) for x in steps)} (λ={runs[0].lam}→{runs[-1].lam}); "
                   f"largest {_f(max(vals))} = {max(vals) / limit:.0%} of 2π r_s = {_f(limit)}", _verdict(ok))


def check_detach_height(res: Results) -> Finding:
    runs = _shape_runs(res, "detach_z", need=2)
    runs = [r for r in runs if _finite(r.value("attach_z"))]
    if len(runs) < 2:
        raise NotRun("needs two shape runs that attached and detached")
    det = [float(r.value("detach_z")) for r in runs]
    span = [float(r.value("attach_z")) - d for r, d in zip(runs, det)]
    text = ", ".join(f"λ={r.lam}: {_f(float(r.value('attach_z')), 2)}→{_f(d, 2)} (Δ {_f(s, 2)})"
                     for r, d, s in zip(runs, det, span))
    return Finding(f"attach→detach z0: {text}", _verdict(_decreasing(det) and _increasing(span)))


def check_max_network(res: Results) -> Finding:
    runs = _shape_runs(res, "Fnz_max", need=2)
    vals, text = _per_lam(runs, "Fnz_max")
    return Finding(f"max Fn_z: {text}; largest at λ={runs[int(np.argmax(vals))].lam}", _verdict(_increasing(vals)))


def _pressure_vs_network(t: dict) -> Tuple[float, float]:
    att = _attached(t)
    if att.sum() < 3:
        raise NotRun("a shape run has fewer than 3 attached steps")
    fn = np.asarray(t["Fn"])[att, 2]
    fp = np.asarray(t["Fp"])[att, 2]
    ratio = float(np.max(np.abs(fp)) / max(np.max(np.abs(fn)), 1e-300))
    strong = np.abs(fn) > SIGN_FLOOR * np.max(np.abs(fn))
    same = float(np.mean(np.sign(fp[strong]) == np.sign(fn[strong]))) if strong.any() else float("nan")
    return ratio, same


def check_pressure_small_same_sign(res: Results) -> Finding:
    runs = [r for r in _shape_runs(res) if r.trajectory is not None]
    if not runs:
        raise NotRun("no shape trajectory")
    parts, ok = [], True
    for r in runs:
        ratio, same = _pressure_vs_network(r.trajectory)
        ok &= ratio <= ORDER_OF_MAGNITUDE and same >= SAME_SIGN_FRACTION
        parts.append(f"λ={r.lam}: {ratio:.3f}, {same:.0%}")
    return Finding("max|Fp_z|/max|Fn_z|, same sign: " + "; ".join(parts), _verdict(ok))


def check_max_pressure(res: Results) -> Finding:
    runs = _shape_runs(res, "Fpz_max", need=2)
    vals, text = _per_lam(runs, "Fpz_max")
    return Finding(f"max Fp_z: {text}", _verdict(_increasing(vals) and runs[0].lam == min(r.lam for r in runs)))


def _interp_at(z: np.ndarray, y: np.ndarray, z0: float) -> float:
    order = np.argsort(z)
    zs, ys = z[order], y[order]
    if not (zs[0] <= z0 <= zs[-1]):
        return float("nan")
    return float(np.interp(z0, zs, ys))


def check_pressure_zero_mid(res: Results) -> Finding:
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
        ok &= abs(at_mid) <= ZERO_AT_MID and first < 0 < last
        parts.append(f"λ={r.lam}: {first:+.3f} / {at_mid:+.1e}·max / {last:+.3f}")
    return Finding("Fp_z after attach / at z0=h/2 / before detach: " + "; ".join(parts), _verdict(ok))


def check_area_course(res: Results) -> Finding:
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
        near = a_att <= a_att.min() + NEAR_MIN * (a_att.max() - a_att.min())
        z_min = 0.5 * (z_att[near].max() + z_att[near].min())
        mid = float(cfg.get("h", 10.0)) / 2
        events = dict(r.data["events"])
        index = {int(s): i for i, s in enumerate(t["step"])}
        i_det = index.get(events.get("detach"))
        i_max = int(np.argmax(area))
        before = (i_det - i_max) if i_det is not None else None
        ok &= (first_err <= FLAT_AREA_RTOL and abs(z_min - mid) <= MIN_AREA_TOL and before is not None
               and 1 <= before <= MAX_AREA_STEPS)
        parts.append(f"λ={r.lam}: A(0)/πr_c² − 1 = {first_err:.1e}, min at z0 ≈ {z_min:.2f}, max "
                     + (f"{before} step(s) before detach" if before is not None else "(no detachment)"))
    return Finding("; ".join(parts), _verdict(ok))


def check_stretch(res: Results) -> Finding:
    runs = _shape_runs(res, "area_max", need=2)
    vals, text = _per_lam(runs, "area_max")
    return Finding(f"max area: {text}", _verdict(_increasing(vals)))


# ---------------------------------------------------------------------- 3.2 orientation
def check_named_stable(res: Results) -> Finding:
    named = _named(res)
    parts, ok = [], True
    for key in ("flat", "diagonal", "rotated"):
        if key not in named:
            continue
        r = named[key]
        change = _max_alpha_change(r.trajectory)
        kept = r.value("class_end", "") == r.value("class_start", "?")
        ok &= change <= KEEP_ALPHA and r.finished
        parts.append(f"{key}: {change:.1e} rad{'' if r.finished else ' (' + r.status[:30] + ')'}"
                     f"{', class kept' if kept else ', class changed'}")
    return Finding("max |α_k − α_k(0)|: " + "; ".join(parts), _verdict(ok))


def _after_attach(named: Dict[str, RunData], res: Results) -> Dict[str, float]:
    vals = {k: abs(float(r.value("Fnz_after_attach"))) for k, r in named.items()
            if k in ("flat", "diagonal", "rotated") and _finite(r.value("Fnz_after_attach"))}
    s = _sphere(res)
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


def check_diagonal_attach(res: Results) -> Finding:
    vals = _against_others(_after_attach(_named(res), res), "diagonal", "orientation")
    return Finding(f"|Fn_z| after attach: {_ranked(vals)}", _verdict(max(vals, key=vals.get) == "diagonal"))


def check_rotated_attach(res: Results) -> Finding:
    cubes = {k: v for k, v in _after_attach(_named(res), res).items() if k != "sphere"}
    vals = _against_others(cubes, "rotated", "cube orientation")
    return Finding(f"|Fn_z| after attach: {_ranked(vals)}", _verdict(min(vals, key=vals.get) == "rotated"))


def check_rotated_most_negative(res: Results) -> Finding:
    vals = _against_others(_named_column(res, "Fnz_min"), "rotated", "orientation")
    text = ", ".join(f"{k} {_f(v)}" for k, v in sorted(vals.items(), key=lambda kv: kv[1]))
    return Finding(f"min Fn_z: {text}", _verdict(min(vals, key=vals.get) == "rotated"))


def check_rotated_largest(res: Results) -> Finding:
    vals = _against_others(_named_column(res, "Fnz_max"), "rotated", "orientation")
    return Finding(f"max Fn_z: {_ranked(vals)}", _verdict(max(vals, key=vals.get) == "rotated"))


def antisymmetry(t: dict, mid: float) -> float:
    """How far Fp_z is from antisymmetric about z0 = ``mid``: rms over the attached steps of
    Fp(z) + Fp(2 mid - z), relative to rms Fp(z), with Fp = 0 where the film is free (outside the
    attached interval). 0: exactly antisymmetric; about 1 when the two halves are unrelated."""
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


def check_antisymmetry(res: Results) -> Finding:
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


def check_mirror_pairs(res: Results) -> Finding:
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
        ok &= da <= MIRROR_ALPHA and dz <= MIRROR_Z
        parts.append(f"{a:g}π/{b:g}π: Δα_2,end {da:.1e} rad, Δz_detach {dz:.1e}")
    return Finding("; ".join(parts), _verdict(ok))


def check_single_axis_flat(res: Results) -> Finding:
    fam = _single_axis(res)
    ends = {k: str(r.value("class_end", "")) for k, r in sorted(fam.items())}
    flat = sum(1 for v in ends.values() if v == "flat")
    text = ", ".join(f"{k:g}π→{v} (α_2 {float(fam[k].value('alpha2_end')) / PI:.3f}π)" for k, v in ends.items())
    return Finding(f"{flat}/{len(ends)} end flat: {text}", _verdict(flat == len(ends)))


def _wilson_text(k: int, n: int) -> Tuple[str, Tuple[float, float]]:
    from .studies import wilson_interval

    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} = {k / n:.2f} (95 % CI {lo:.2f}–{hi:.2f})", (lo, hi)


def _exact_named(r) -> bool:
    from .studies import classify

    alpha = [float(r.value(f"alpha{k}_start")) for k in (1, 2, 3)]
    return classify(alpha, tol=1e-6) != "other"


def check_grid_to_flat(res: Results) -> Finding:
    s = res.sweep("orientation")
    runs = [r for r in s.runs if r.labels.get("group") in ("grid", "single_axis") and r.row is not None and r.finished]
    # named: starts that ARE a named orientation (to 1e-6 rad); a start merely near one is "other"
    named = [r for r in runs if _exact_named(r)]
    other = [r for r in runs if not _exact_named(r)]
    if not other:
        raise NotRun("no finished grid or single-axis run that starts off the named orientations")
    k = sum(1 for r in other if r.value("class_end", "") == "flat")
    text, (lo, _) = _wilson_text(k, len(other))
    kept = sum(1 for r in named if r.value("class_end") == r.value("class_start"))
    ok = lo > LIKELY and kept == len(named)
    return Finding(f"unstable starts ending flat: {text}; named starts keeping their class: {kept}/{len(named)}",
                   _verdict(ok))


# ---------------------------------------------------------------------- 3.3 position
def _position(res: Results) -> Dict[str, List[RunData]]:
    from .figures import _object_of, _r_fraction_of

    s = res.sweep("position")
    out: Dict[str, List[RunData]] = {}
    for r in s.runs:
        if r.trajectory is not None and len(r.trajectory["step"]) >= 2 and _r_fraction_of(r) > 0:
            out.setdefault(_object_of(r), []).append(r)
    if not out:
        raise NotRun("no position run with trajectory rows")
    for v in out.values():
        v.sort(key=_r_fraction_of)
    return out


def _r_xy(r: RunData) -> Tuple[np.ndarray, np.ndarray]:
    c = np.asarray(r.trajectory["centre"])
    return c[:, 2], np.hypot(c[:, 0], c[:, 1])


def _common_height(runs: Sequence[RunData]) -> float:
    """The lowest z0 every run reaches: a finished run has detached and falls straight on (no
    film, no horizontal force), so it reaches every height; an unfinished one stops at its last."""
    lows = [float(r.trajectory["centre"][-1, 2]) for r in runs if not r.finished]
    return max(lows) if lows else -math.inf


def _drift_at(r: RunData, z_ref: float) -> float:
    z, rxy = _r_xy(r)
    if z_ref <= z.min():
        return float(rxy[int(np.argmin(z))] - rxy[0])
    return _interp_at(z, rxy, z_ref) - float(rxy[0])


def _drifts(groups: Dict[str, List[RunData]], objects: Sequence[str]) -> Tuple[Dict[str, float], str]:
    """Mean outward drift of each object, and how it was measured: over the starts (r_xy/r_c) at
    which every object's run finished (the whole drift), else, for all runs, up to the lowest
    height every run reaches (a run that stopped early cannot be followed further)."""
    from .figures import _r_fraction_of

    done = [{round(_r_fraction_of(r), 6): r for r in groups[o] if r.finished} for o in objects]
    common = sorted(set.intersection(*(set(d) for d in done))) if done else []
    if common:
        mean = {o: float(np.mean([_drift_at(d[f], -math.inf) for f in common])) for o, d in zip(objects, done)}
        return mean, "over the starts all finished (r_xy/r_c = " + ", ".join(f"{f:g}" for f in common) + ")"
    runs = [r for o in objects for r in groups[o]]
    z_ref = _common_height(runs)
    mean = {o: float(np.mean([_drift_at(r, z_ref) for r in groups[o]])) for o in objects}
    return mean, _zref_text(z_ref)


def _zref_text(z_ref: float) -> str:
    return "after detachment" if z_ref == -math.inf else f"at z0 = {z_ref:.2f} (lowest height all reach)"


def check_drift_outward(res: Results) -> Finding:
    groups = _position(res)
    runs = [r for v in groups.values() for r in v]
    drifts = [_drift_at(r, -math.inf) for r in runs]
    out = sum(1 for d in drifts if d > 0)
    unfinished = sum(1 for r in runs if not r.finished)
    return Finding(f"{out}/{len(runs)} runs end further out; Δr_xy from {min(drifts):+.3f} to {max(drifts):+.3f}"
                   + (f" ({unfinished} stopped before detaching: drift up to their last step)" if unfinished else ""),
                   _verdict(out == len(runs)))


def check_sphere_drift(res: Results) -> Finding:
    from .figures import _r_fraction_of

    groups = _position(res)
    sph = groups.get("sphere", [])
    if len(sph) < 2:
        raise NotRun("needs at least two sphere starts")
    z_ref = _common_height(sph)
    d = [_drift_at(r, z_ref) for r in sph]
    text = ", ".join(f"{_r_fraction_of(r):g}: {x:+.3f}" for r, x in zip(sph, d))
    return Finding(f"sphere Δr_xy {_zref_text(z_ref)} by r_xy/r_c: {text}", _verdict(_increasing(d) and d[0] > 0))


def check_flat_vs_sphere(res: Results) -> Finding:
    groups = _position(res)
    objs = [o for o in ("sphere", "flat06", "flat10") if o in groups]
    if len(objs) < 2 or objs == ["sphere"]:
        raise NotRun("needs the sphere and a flat cube (or both flat cubes)")
    mean, how = _drifts(groups, objs)
    return Finding(f"mean Δr_xy {how}: " + ", ".join(f"{o} {mean[o]:+.3f}" for o in objs),
                   _verdict(_increasing([mean[o] for o in objs])))


def check_diagonal_faces(res: Results) -> Finding:
    groups = _position(res)
    _need(groups, ["diagonal_x", "diagonal_y"], "both diagonal cubes")
    mean, how = _drifts(groups, ["diagonal_x", "diagonal_y"])
    return Finding(f"mean Δr_xy {how}: vertical face to the wall (diagonal_x) {mean['diagonal_x']:+.3f}, "
                   f"slanted faces (diagonal_y) {mean['diagonal_y']:+.3f}",
                   _verdict(mean["diagonal_y"] > mean["diagonal_x"]))


def check_strongest_weakest(res: Results) -> Finding:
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


def check_flat_tilts(res: Results) -> Finding:
    groups = _position(res)
    runs = [r for o in ("flat06", "flat10") for r in groups.get(o, []) if r.lam > 2]
    if not runs:
        raise NotRun("no off-centre flat cube")
    tilts = [_tilt(r) for r in runs]
    towards = sum(1 for _, lean in tilts if lean > 0)
    return Finding(f"largest tilt of N3 {min(t for t, _ in tilts):.3f}–{max(t for t, _ in tilts):.3f} rad over "
                   f"{len(runs)} runs; top leaning towards the wall in {towards}/{len(runs)}",
                   _verdict(all(t > TILT_MIN for t, _ in tilts) and towards == len(runs)))


# ---------------------------------------------------------------------- conclusions
def check_drags_increase(res: Results) -> Finding:
    runs = _shape_runs(res, "Fnz_max", need=2)
    runs = [r for r in runs if _finite(r.value("Fpz_max"))]
    fn = [float(r.value("Fnz_max")) for r in runs]
    fp = [float(r.value("Fpz_max")) for r in runs]
    return Finding(f"max Fn_z {_f(fn[0])}→{_f(fn[-1])}, max Fp_z {_f(fp[0])}→{_f(fp[-1])} "
                   f"(λ={runs[0].lam}→{runs[-1].lam}; monotone: {'yes' if _increasing(fn) else 'no'}, "
                   f"{'yes' if _increasing(fp) else 'no'})",
                   _verdict(_increasing(fn) and _increasing(fp)))


def check_metastable(res: Results) -> Finding:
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


def check_random_flat(res: Results) -> Finding:
    from .studies import class_fractions

    s = res.sweep("random")
    rows = [r.row for r in s.runs if r.row is not None]
    frac = class_fractions(rows)
    n = sum(1 for r in rows if str(r.get("status")) in FINISHED)
    if n == 0:
        raise NotRun("no finished random run")
    text = "; ".join(f"{k} {_wilson_text(v[0], n)[0]}" for k, v in frac.items())
    return Finding(text, _verdict(frac["flat"][2][0] > LIKELY))


def check_bubble_size(res: Results) -> Finding:
    runs = [r for r in res.all_runs("shape", "orientation") if r.row is not None and r.finished
            and _finite(r.value("Fnz_max"))]
    groups: Dict[tuple, Dict[tuple, float]] = {}
    for r in runs:
        c = r.config
        pose = (r.lam, round(float(c.get("phi0", 0)), 6), round(float(c.get("theta0", 0)), 6))
        groups.setdefault(pose, {})[(float(c.get("r_c", 4.0)), float(c.get("h", 10.0)))] = float(r.value("Fnz_max"))
    varied = {p: g for p, g in groups.items() if len(g) >= 2}
    if not varied:
        raise NotRun("no sweep varies the tube radius r_c or height h")
    worst = max((max(g.values()) - min(g.values())) / max(abs(v) for v in g.values()) for g in varied.values())
    return Finding(f"max Fn_z varies by up to {worst:.1%} across tube sizes", _verdict(worst <= BUBBLE_RTOL))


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


def check_realignment_late(res: Results) -> Finding:
    runs = [r for r in res.all_runs("orientation", "random") if r.row is not None and r.finished
            and r.trajectory is not None and r.value("class_start") == "other"]
    if not runs:
        raise NotRun("no finished run starting off the named orientations (orientation or random sweep)")
    fr = np.array([_rotation_below_mid(r) for r in runs])
    fr = fr[np.isfinite(fr)]
    if not len(fr):
        raise NotRun("no run turned")
    return Finding(f"share of the turning done with z0 < h/2: median {np.median(fr):.0%} "
                   f"(range {fr.min():.0%}–{fr.max():.0%}, {len(fr)} runs)", _verdict(float(np.median(fr)) >= LATE_FRACTION))


def check_offcentre_wall(res: Results) -> Finding:
    a = check_drift_outward(res)
    b = check_flat_tilts(res)
    ok = a.verdict == "agrees" and b.verdict == "agrees"
    return Finding(f"{a.measured}; {b.measured}", _verdict(ok))


# ---------------------------------------------------------------------- the claims
VALIDATION = "docs/validation.md"  # replaced by a relative link when the report is written

_NOTE_ATTACH = (
    "Ours is the first attached equilibrium, at the first pose within d_c of the film; "
    f"{VALIDATION} §6 shows the attach height converged in the step and the edge, and §4 that the "
    "forces equal −dA/dz (virtual work) to < 1 % at the default edge: the trend is far larger than "
    "either error. The first attached force depends on how deep the first attached pose reaches into "
    "the film, which the paper's coarser steps and tolerances may blur; we have not checked that.")
_NOTE_ATTACH_ORIENT = (
    "Ours is the first attached equilibrium, at the first pose within d_c of the film "
    f"({VALIDATION} §6: attach heights converged in the step and the edge; §4: forces = −dA/dz to "
    "< 1 %). The gap between the orientations is many times the validated error; why the paper "
    "ranks them otherwise we do not know.")
_NOTE_SYM = (
    f"The paper's 'does not change' is at plot resolution, and its own word is meta-stable. {VALIDATION} "
    "§7 shows the diagonal is an equilibrium by symmetry but unstable in the lower half of the fall "
    "(static torques at φ = π/4 ± 0.03 push away at z0 ≤ 4, gain 15–18), so the ~1e-4 rad seed of the "
    "mesh's residual asymmetry (§4, symmetry: ≤ 3.2e-3 |Fn_z| at edge 0.16, 9.9e-4 at 0.08) grows to "
    "~1e-3 rad; every orientation keeps its class, and a finer edge shrinks the seed (a re-run of "
    "diagonal and rotated at edge 0.1, epsilon 0.005 stayed within 3.1e-4 and 1.7e-4 rad).")
_NOTE_FORCE = (
    f"Forces are checked against −dA/dz by virtual work to < 1 % and converge at second order "
    f"({VALIDATION} §3–4), far below the gaps between the orientations here; the flat cube's peak "
    "comes just before detachment, when the film hangs from the rounded edges of its top face "
    "(the paper's own §3.1 mechanism), which the rotated cube never does.")
_NOTE_RANDOM = (
    "The paper's grid covers one octant of (φ0, θ0) with 36 starts; ours samples SO(3) uniformly. "
    f"{VALIDATION} §7: the film turns a tilted cube towards flat but not all the way (the single-axis "
    "family ends at 15–20 % of its start tilt, the same at edges 0.2 and 0.16, and for ε/2), so a "
    "start far from flat can detach still more than 0.15 rad (the class tolerance) from it and count "
    "as 'other'; see the start→end figure. More samples narrow the interval; they do not change "
    "what one fall does.")
_NOTE_POSITION = (
    f"Off-centre forces come from the same validated kernels ({VALIDATION} §4: virtual work to < 1 %; "
    "§6: off-centre descents of the sphere and the flat λ=10 cube). §7 follows the flat cube at "
    "x0 = 1: r_xy(z0) is the same to 1e-3 at edges 0.2, 0.16 and 0.1, it tips towards the wall and "
    "never detaches: it is dragged to the wall, where the run ends (status 'reached the tube wall', "
    "within d_c of it). The attached states along that path are also found from scratch, so this is "
    "the model's answer, not a warm-start artefact; the paper's cubes detached first. "
    "Runs that stopped before detaching are compared over the starts that all finished, else at "
    "the lowest height all reach.")
_NOTE_GENERIC = (
    f"Our forces and areas are validated in {VALIDATION} (closed forms §1, convergence §3, virtual "
    "work and symmetry §4, attach/detach heights §6); see the measured numbers for the size of the "
    "difference.")

CLAIMS: Tuple[Claim, ...] = (
    # 3.1
    Claim("S1", "3.1", "Attachment occurs close to z0 ≈ 6 (film near z = 5).",
          f"every shape run attaches with |z0 − 6| ≤ {ATTACH_TOL}", check_attach_height, _NOTE_GENERIC),
    Claim("S2", "3.1", "The network drag just after attachment seems independent of λ (fig. 2c).",
          f"(max − min)/mean of |Fn_z| after attachment over λ ≤ {INDEPENDENT_SPREAD:.0%}",
          check_attach_force_independent, _NOTE_ATTACH),
    Claim("S3", "3.1", "|Fn_z| instantaneously before detachment increases with λ (fig. 2c).",
          "|Fn_z| before detachment strictly increasing in λ", check_detach_force_increases, _NOTE_GENERIC),
    Claim("S4", "3.1", "The network drag before detachment tends to 2π r_s as λ grows.",
          "increasing in λ, mean increment of the upper half of the λ below that of the lower half, and "
          "never above 2π r_s (2γ = 1); needs 3 λ",
          check_detach_force_limit, _NOTE_GENERIC),
    Claim("S5", "3.1", "The interval of heights in contact grows with λ: the film stays on the top "
                       "edges longer and detaches lower.",
          "detach z0 strictly decreasing and attach − detach z0 strictly increasing in λ",
          check_detach_height, _NOTE_GENERIC),
    Claim("S6", "3.1", "The maximum network drag is reached by the most cubic object.",
          "max Fn_z strictly increasing in λ", check_max_network, _NOTE_GENERIC),
    Claim("S7", "3.1", "The pressure drag is an order of magnitude smaller than the network drag and "
                       "acts in the same direction.",
          f"per run max|Fp_z|/max|Fn_z| ≤ {ORDER_OF_MAGNITUDE} and same sign on ≥ {SAME_SIGN_FRACTION:.0%} of "
          f"attached steps with |Fn_z| > {SIGN_FLOOR:.0%} of its max", check_pressure_small_same_sign,
          _NOTE_GENERIC),
    Claim("S8", "3.1", "The pressure drag is smallest for the sphere; its maximum increases with λ.",
          "max Fp_z strictly increasing in λ", check_max_pressure, _NOTE_GENERIC),
    Claim("S9", "3.1", "Fp_z is negative after attachment, zero when the centre is level with the film, "
                       "positive up to detachment.",
          f"Fp_z < 0 at the first attached step, > 0 at the last, |Fp_z(z0 = h/2)| ≤ {ZERO_AT_MID:.0%} of max",
          check_pressure_zero_mid, _NOTE_GENERIC),
    Claim("S10", "3.1", "The film area is π r_c² before attachment, minimal when the centre is level "
                        "with the film and maximal just before detachment (fig. 2e).",
          f"A(0) = π r_c² to {FLAT_AREA_RTOL:g}; centre of the near-minimal region within {MIN_AREA_TOL} of h/2; "
          f"largest area 1–{MAX_AREA_STEPS} steps before detachment", check_area_course, _NOTE_GENERIC),
    Claim("S11", "3.1", "The film stretches more before detachment as λ increases.",
          "max film area strictly increasing in λ", check_stretch, _NOTE_GENERIC),
    # 3.2
    Claim("O1", "3.2", "Flat, diagonal and rotated cubes falling centrally keep their orientation "
                       "(negligible torque).",
          f"max_k |α_k(t) − α_k(0)| ≤ {KEEP_ALPHA:g} rad over each fall, and the run detaches",
          check_named_stable, _NOTE_SYM),
    Claim("O2", "3.2", "The network force just after attachment is largest for the diagonal cube.",
          "|Fn_z| after attachment largest for diagonal (vs flat, rotated and the sphere, when run)",
          check_diagonal_attach, _NOTE_ATTACH_ORIENT),
    Claim("O3", "3.2", "The attachment jump is shortest for the rotated cube (it engulfs only the apex).",
          "|Fn_z| after attachment smallest for rotated among the cubes", check_rotated_attach,
          _NOTE_ATTACH_ORIENT),
    Claim("O4", "3.2", "The downward network force reaches its minimum for the rotated cube (largest "
                       "cross-section).",
          "min Fn_z most negative for rotated", check_rotated_most_negative, _NOTE_FORCE),
    Claim("O5", "3.2", "Of the three, the rotated cube experiences the largest network drag.",
          "max Fn_z largest for rotated", check_rotated_largest, _NOTE_FORCE),
    Claim("O6", "3.2", "The pressure drag is nearly antisymmetric between attachment and detachment for "
                       "the rotated and diagonal cubes, not for the flat cube.",
          "antisymmetry residue of Fp_z about z0 = h/2 smaller for rotated and diagonal than for flat",
          check_antisymmetry, _NOTE_GENERIC),
    Claim("O7", "3.2", "Single-axis tilts α_2 = 0.1π and 0.4π are equivalent, as are 0.2π and 0.3π.",
          f"|α_2,end(φ) − (π/2 − α_2,end(π/2 − φ))| ≤ {MIRROR_ALPHA} rad and detach z0 equal to {MIRROR_Z}",
          check_mirror_pairs, _NOTE_GENERIC),
    Claim("O8", "3.2", "A cube tilted about one axis is turned to the flat orientation (fig. 6a).",
          "every finished single-axis tilt ends classified flat", check_single_axis_flat, _NOTE_GENERIC),
    Claim("O9", "3.2", "Over the (φ0, θ0) grid, named starts stay; all other starts are rotated "
                       "towards flat (fig. 6b).",
          f"95 % Wilson interval of the fraction of off-named starts ending flat above {LIKELY}, and every named "
          "start keeps its class", check_grid_to_flat, _NOTE_GENERIC),
    # 3.3
    Claim("P1", "3.3", "Off-centre objects move towards the nearest wall.",
          "r_xy at the end exceeds r_xy at the start for every position run", check_drift_outward, _NOTE_POSITION),
    Claim("P2", "3.3", "The sphere's outward drift is small and increases slightly with its initial r_xy.",
          "sphere Δr_xy (at a common height) positive and strictly increasing in r_xy/r_c",
          check_sphere_drift, _NOTE_POSITION),
    Claim("P3", "3.3", "Flat cubes drift more than the sphere, and more for λ = 10 than λ = 6.",
          "mean Δr_xy (over the starts all finished, else to a common height): sphere < flat λ=6 < "
          "flat λ=10 (those run)",
          check_flat_vs_sphere, _NOTE_POSITION),
    Claim("P4", "3.3", "A diagonal cube with slanted faces towards the wall drifts more than one with a "
                       "vertical face towards it.",
          "mean Δr_xy: diagonal_y > diagonal_x", check_diagonal_faces, _NOTE_POSITION),
    Claim("P5", "3.3", "The wall effect is strongest for a flat cube, weakest for the sphere or the "
                       "rotated cube.",
          "largest mean Δr_xy a flat cube, smallest the sphere or the rotated cube (≥ 3 objects)",
          check_strongest_weakest, _NOTE_POSITION),
    Claim("P6", "3.3", "Off-centre, the flat orientation is no longer stable: the film tilts the cube.",
          f"every off-centre flat cube's N3 leaves the vertical by > {TILT_MIN} rad, its top leaning towards "
          "the nearest wall",
          check_flat_tilts, _NOTE_POSITION),
    # 4
    Claim("C1", "4", "Both the network and the pressure drag increase with λ.",
          "max Fn_z and max Fp_z both strictly increasing in λ", check_drags_increase, _NOTE_GENERIC),
    Claim("C2", "4", "Centrally, flat is the only stable orientation; diagonal and rotated are meta-stable.",
          "exact diagonal/rotated keep their class, and no finished off-named start (orientation, random) "
          "ends diagonal or rotated", check_metastable, _NOTE_SYM),
    Claim("C3", "4", "A cube falling centrally is highly likely to end in the flat orientation.",
          f"random sweep: 95 % Wilson interval of the flat fraction above {LIKELY}", check_random_flat, _NOTE_RANDOM),
    Claim("C4", "4", "Changing the bubble size (r_c, h) does not change the forces.",
          f"max Fn_z of the same object and pose equal to {BUBBLE_RTOL:.0%} across tube sizes",
          check_bubble_size, _NOTE_GENERIC),
    Claim("C5", "4", "The realignment happens mostly as the film reaches the upper half of the cube, "
                     "before detachment.",
          f"median share of each off-named run's rotation done with z0 < h/2 ≥ {LATE_FRACTION:.0%}",
          check_realignment_late, _NOTE_GENERIC),
    Claim("C6", "4", "Off-centre, the object is pushed towards the nearest wall and tipped.",
          "P1 and P6 both agree", check_offcentre_wall, _NOTE_POSITION),
)


def evaluate(res: Results) -> List[Tuple[Claim, Finding]]:
    """Every claim's finding (verdict ``not run`` where its data is absent)."""
    out = []
    for claim in CLAIMS:
        try:
            finding = claim.check(res)
        except NotRun as exc:
            finding = Finding(f"— ({exc})", "not run")
        out.append((claim, finding))
    return out


# ---------------------------------------------------------------------- writing
def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _validation_link(out_dir: Path) -> str:
    repo_doc = Path(__file__).resolve().parents[2] / "docs" / "validation.md"
    if repo_doc.is_file():
        return os.path.relpath(repo_doc, out_dir.resolve()).replace(os.sep, "/")
    return "validation.md"


FIGURE_CAPTIONS = {
    "shape_forces": "Shape: network drag, pressure drag and film area versus height, one line per λ (paper fig. 2b, d, e).",
    "shape_attach_detach": "Shape: |Fn_z| just after attachment and just before detachment versus λ (fig. 2c).",
    "shape_films": "Shape: the film around one object, coloured by height (fig. 2a).",
    "orientation_stable_forces": "Orientation: drag on the flat, diagonal and rotated cubes and the sphere (fig. 4).",
    "orientation_single_axis": "Orientation: α_2 versus height for the single-axis tilts (fig. 6a).",
    "orientation_alpha_map": "Orientation: (α_2, α_3) start (empty), path (dashed), end (filled) of every run (fig. 6b).",
    "orientation_films": "Orientation: the film around a tilted cube, coloured by height (fig. 7).",
    "position_radial": "Position: radial position versus height for off-centre starts (fig. 9).",
    "position_films": "Position: the film around an off-centre object (fig. 8).",
    "random_classes": "Random orientations: final classes with 95 % Wilson intervals.",
    "random_start_end": "Random orientations: folded angles at the start and end of each fall.",
    "random_films": "Random orientations: the film around one cube.",
}


def write_report(root: Union[str, Path], out_md: Union[str, Path], figures_dir: Optional[Union[str, Path]] = None) -> Path:
    """Write the reproduction report of the sweeps under ``root`` to ``out_md`` (figures into
    ``figures_dir``, default ``figures/`` next to it, named ``reproduction_*``); returns its path.
    ValueError if ``root`` holds no sweep."""
    from . import __version__

    root = Path(root)
    out_md = Path(out_md)
    sweeps = find_sweeps(root)
    res = Results(sweeps)
    out_md.parent.mkdir(parents=True, exist_ok=True)
    figures_dir = Path(figures_dir) if figures_dir is not None else out_md.parent / "figures"
    sphere = _sphere(res)
    figures: Dict[str, List[Path]] = {}
    for kind, s in res.by_kind.items():  # one sweep per kind: files reproduction_<kind>_<figure>
        figures[kind] = make_figures(s.directory, figures_dir, prefix="reproduction_",
                                     sphere=sphere.path if (kind == "orientation" and sphere is not None
                                                            and sphere.exists) else None)
    findings = evaluate(res)
    link = _validation_link(out_md.parent)

    lines: List[str] = []
    lines.append("# Reproduction of the paper's results")
    lines.append("")
    lines.append(f"Written by `sqfilm report` (sqfilm {__version__}) from the sweeps in `{root}`. "
                 "Every verdict below is computed from the sweep summaries and trajectories by the rule "
                 "in its row (`sqfilm/report.py`); re-running the report on other sweeps re-judges them.")
    lines.append("")
    lines.append("## Resolution")
    lines.append("")
    lines.append("| study | directory | runs with data / in the sweep | finished | edge | edge_far | epsilon | run files by |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for s in sweeps:
        present = s.present
        finished = sum(1 for r in s.runs if r.finished)
        res_ = s.resolution()
        versions = sorted({r.data.get("sqfilm_version", "") for r in present if r.data} - {""})
        lines.append("| " + " | ".join(_cell(x) for x in (
            s.kind, s.directory.name, f"{len(present)} / {len(s.runs)}", str(finished),
            _num(res_["edge"]), _num(res_["edge_far"]) if res_["edge_far"] is not None else "default (min(0.5, 5 edge))",
            _num(res_["epsilon"]), ", ".join("sqfilm " + v for v in versions) or "—")) + " |")
    lines.append("")
    resolutions = {(_num(s.resolution()["edge"]), _num(s.resolution()["epsilon"])) for s in sweeps}
    if len(resolutions) == 1:
        edge, eps = resolutions.pop()
        lines.append(f"All sweeps at edge {edge}, epsilon {eps} (the paper's: epsilon = 1/(400 Bo) = "
                     f"{1 / (400 * 1.95):.5f}; our default edge 0.08).")
    else:
        lines.append("The sweeps differ in resolution (see the table).")
    lines.append("")
    absent = [k for k in ("shape", "orientation", "position", "random") if k not in res.by_kind]
    if absent:
        lines.append(f"Not swept: {', '.join(absent)} (their claims are marked *not run*).")
        lines.append("")
    counts = {v: sum(1 for _, f in findings if f.verdict == v) for v in VERDICTS}
    lines.append("## Claims")
    lines.append("")
    lines.append(f"{len(findings)} claims of the paper's sections 3.1–3.3 and its conclusions (§4): "
                 f"**{counts['agrees']} agree, {counts['differs']} differ, {counts['not run']} not run.** "
                 f"Where we differ, the last column says why we believe our number; the checks it cites "
                 f"are in [docs/validation.md]({link}).")
    lines.append("")
    lines.append("| # | § | paper's claim | rule | ours | verdict | why we believe ours |")
    lines.append("|---|---|---|---|---|---|---|")
    for claim, f in findings:
        note = claim.note.replace(VALIDATION, f"[validation.md]({link})") if f.verdict == "differs" else ""
        lines.append("| " + " | ".join([_cell(claim.key), _cell(claim.section), _cell(claim.claim), _cell(claim.rule),
                                         _cell(f.measured), f"**{f.verdict}**", _cell(note)]) + " |")
    lines.append("")
    lines.append("## Figures")
    lines.append("")
    titles = {"shape": "Variation of shape (§3.1)", "orientation": "Variation of initial orientation (§3.2)",
              "position": "Variation of initial position (§3.3)", "random": "Random orientations (Monte Carlo)"}
    if not any(p.suffix == ".png" for ps in figures.values() for p in ps):
        lines.append("No figure could be drawn (no run has trajectory rows yet).")
        lines.append("")
    for kind, paths in figures.items():
        pngs = [p for p in paths if p.suffix == ".png"]
        lines.append(f"### {titles.get(kind, kind)}")
        lines.append("")
        if not pngs:
            lines.append("No figure: no run of this sweep has trajectory rows yet.")
            lines.append("")
        for p in pngs:
            key = p.stem[len("reproduction_"):] if p.stem.startswith("reproduction_") else p.stem
            caption = FIGURE_CAPTIONS.get(key, key.replace("_", " "))
            rel = os.path.relpath(p.resolve(), out_md.parent.resolve()).replace(os.sep, "/")
            lines.append(f"**{caption}** ([PDF]({rel[:-4]}.pdf))")
            lines.append("")
            lines.append(f"![{key}]({rel})")
            lines.append("")
    tmp = out_md.with_name(out_md.name + ".part")
    tmp.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    tmp.replace(out_md)
    return out_md


def _num(x) -> str:
    if x is None:
        return "—"
    try:
        return f"{float(x):g}"
    except (TypeError, ValueError):
        return str(x)
