"""The paper's studies as lists of runs (SPEC section 4; issue 6), and what a run's outcome is.

A study is a list of :class:`Run` — a name (the file name of its trajectory), its
:class:`~sqfilm.Config` and a few labels that the summary table, the figures and the report group
by. :func:`runs_of` builds them from a base config (which sets everything the study does not vary:
edge length, epsilon, ...). :func:`outcome` reduces a trajectory file to one summary row.
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np

from .config import Config

__all__ = ["Run", "KINDS", "runs_of", "select", "uniform_rotations", "euler_angles", "classify",
           "ORIENTATIONS", "outcome", "SUMMARY_COLUMNS", "wilson_interval", "class_fractions"]

KINDS = ("shape", "orientation", "position", "random")

PI = math.pi
#: The rotated orientation (a body diagonal vertical): phi0 = pi/4, theta0 = -arctan(1/sqrt 2).
ROTATED_THETA0 = -math.atan(1.0 / math.sqrt(2.0))

#: The named orientations of the cube: (phi0, theta0).
NAMED = {
    "flat": (0.0, 0.0),
    "diagonal": (PI / 4, 0.0),  # an edge horizontal along x, two faces at 45 degrees
    "rotated": (PI / 4, ROTATED_THETA0),
}


#: How far above the free film a run of a study starts at least (the object falls freely until it
#: is within d_c of the film, so a higher start only adds cheap steps).
START_CLEARANCE = 0.1


def start_above_film(cfg: Config) -> Config:
    """``cfg`` with z0 raised, if needed, so the object starts START_CLEARANCE above the free film
    (a tilted cube reaches lower than a flat one, and a study uses one base z0 for all)."""
    z_min, _ = cfg.initial_z_extent()
    need = cfg.flat_height_above + START_CLEARANCE + (cfg.z0 - z_min)
    return cfg if cfg.z0 >= need else cfg.replace(z0=round(need, 6))


@dataclass(frozen=True)
class Run:
    name: str
    cfg: Config
    labels: Dict[str, object] = field(default_factory=dict, compare=False, hash=False)


def _pi_name(x: float) -> str:
    """0.1pi -> '0.10pi' (names sort in order and read as the angle)."""
    return f"{x / PI:.2f}pi"


def shape_runs(base: Config) -> List[Run]:
    """lam = 2, 4, ..., 20, flat, centred."""
    return [Run(f"lam{lam:02d}", base.replace(lam=lam, phi0=0.0, theta0=0.0, psi0=0.0, x0=0.0, y0=0.0),
                {"lam": lam, "orientation": "sphere" if lam == 2 else "flat"})
            for lam in range(2, 21, 2)]


def orientation_runs(base: Config) -> List[Run]:
    """lam = 10, centred: the flat, diagonal and rotated cubes; the single-axis family (a tilt
    phi0 about x, alpha_1 = pi/2 throughout: 0.1pi ... 0.4pi, with 0 = flat and pi/4 = diagonal);
    and the paper's 6 x 6 grid of (phi0, theta0) in {0, 0.1pi, ..., 0.5pi}. Grid points that repeat
    a run above are not run twice."""
    b = base.replace(lam=10, psi0=0.0, x0=0.0, y0=0.0)
    runs = [Run(name, b.replace(phi0=p, theta0=t), {"group": "named", "orientation": name})
            for name, (p, t) in NAMED.items()]
    for k in (1, 2, 3, 4):
        phi0 = k * PI / 10
        runs.append(Run(f"tilt_x_{_pi_name(phi0)}", b.replace(phi0=phi0, theta0=0.0),
                        {"group": "single_axis", "orientation": f"tilt {_pi_name(phi0)}"}))
    seen = {(r.cfg.phi0, r.cfg.theta0) for r in runs}
    for i in range(6):
        for j in range(6):
            phi0, theta0 = i * PI / 10, j * PI / 10
            if (phi0, theta0) in seen:
                continue
            runs.append(Run(f"grid_phi{_pi_name(phi0)}_theta{_pi_name(theta0)}", b.replace(phi0=phi0, theta0=theta0),
                            {"group": "grid", "orientation": "grid"}))
    return runs


#: The position study's objects: name -> (lam, phi0, theta0).
POSITION_OBJECTS = {
    "sphere": (2, 0.0, 0.0),
    "flat06": (6, 0.0, 0.0),
    "flat10": (10, 0.0, 0.0),
    "diagonal_x": (10, PI / 4, 0.0),  # its horizontal edge along the radial (x) direction
    "diagonal_y": (10, 0.0, PI / 4),  # its horizontal edge across it
    "rotated": (10, PI / 4, ROTATED_THETA0),
}
RADIAL_FRACTIONS = (0.125, 0.25, 0.375, 0.5)


def position_runs(base: Config) -> List[Run]:
    """r_xy / r_c = 0.125, 0.25, 0.375, 0.5 (along x) for the sphere, flat lam = 6 and 10, the two
    diagonal cubes and the rotated cube: 24 runs."""
    runs = []
    for name, (lam, phi0, theta0) in POSITION_OBJECTS.items():
        for frac in RADIAL_FRACTIONS:
            cfg = base.replace(lam=lam, phi0=phi0, theta0=theta0, psi0=0.0, x0=frac * base.r_c, y0=0.0)
            runs.append(Run(f"{name}_r{frac:.3f}", cfg, {"object": name, "r_fraction": frac}))
    return runs


def uniform_rotations(n: int, seed: int) -> np.ndarray:
    """n rotation matrices uniform on SO(3) (Haar measure): unit quaternions from normalised
    4D Gaussians, seeded. (n, 3, 3)."""
    rng = np.random.default_rng(seed)
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=1)


def euler_angles(R) -> tuple:
    """(phi0, theta0, psi0) with R = Rz(psi0) Ry(theta0) Rx(phi0), theta0 in [-pi/2, pi/2]."""
    R = np.asarray(R, dtype=float)
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    phi = math.atan2(R[2, 1], R[2, 2])
    psi = math.atan2(R[1, 0], R[0, 0])
    return phi, theta, psi


def random_runs(base: Config, n: int = 100, seed: int = 0) -> List[Run]:
    """n lam = 10 cubes (the base's lam) dropped centrally in orientations uniform on SO(3)."""
    runs = []
    for k, R in enumerate(uniform_rotations(n, seed)):
        phi0, theta0, psi0 = euler_angles(R)
        runs.append(Run(f"random_{k:04d}", base.replace(phi0=phi0, theta0=theta0, psi0=psi0, x0=0.0, y0=0.0),
                        {"sample": k, "sample_seed": seed}))
    return runs


def runs_of(kind: str, base: Config, n: int = 100, seed: int = 0) -> List[Run]:
    """The runs of study ``kind`` (one of :data:`KINDS`) on top of ``base``; each starts at the
    base's z0 or, if its object would reach into the film there, just above the film."""
    if kind == "shape":
        runs = shape_runs(base)
    elif kind == "orientation":
        runs = orientation_runs(base)
    elif kind == "position":
        runs = position_runs(base)
    elif kind == "random":
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"n must be an integer >= 1 (the number of random orientations), got {n!r}")
        runs = random_runs(base, n, seed)
    else:
        raise ValueError(f"the study must be one of {', '.join(KINDS)}, got {kind!r}")
    return [Run(r.name, start_above_film(r.cfg), r.labels) for r in runs]


def select(runs: Sequence[Run], patterns: Optional[Sequence[str]]) -> List[Run]:
    """The runs whose names match one of the glob ``patterns`` (all runs if None); an error if a
    pattern matches nothing (a typo would otherwise silently run nothing)."""
    if not patterns:
        return list(runs)
    chosen = []
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(r.name, pattern) for r in runs):
            names = ", ".join(r.name for r in runs[:6]) + (", ..." if len(runs) > 6 else "")
            raise ValueError(f"--select pattern {pattern!r} matches no run of this study (runs: {names})")
    for r in runs:
        if any(fnmatch.fnmatchcase(r.name, p) for p in patterns):
            chosen.append(r)
    return chosen


# ---------------------------------------------------------------------- outcomes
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
    done = [r for r in rows if str(r.get("status")) in ("detached", "completed")]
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
               epsilon=cfg["epsilon"] if cfg.get("epsilon") is not None else 1.0 / (400.0 * cfg["bond"]),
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
