"""The stress set of from-scratch equilibria: poses drawn with a fixed seed over the whole space a
user may ask about, at heights where an attached state exists.

A pose is (lam, R, x0, y0, z0): lam from {2, 4, 6, 10, 20} in turn, R uniform on SO(3) (Haar, from
normalised 4D Gaussians), (x0, y0) uniform over the disk r_xy <= 1.5. The heights come from that
pose's own descent (the prescribed path z0 down in steps of DESCENT_DZ with the orientation and
(x0, y0) fixed, as `sqfilm probe` runs it): the attached states of a descent lie between its
attachment (the first attached pose, where the object's bottom comes within d_c of the flat film:
geometry) and its detachment (the last attached pose before the contact loop collapses: found by
the solver, not scripted). Heights are drawn uniformly between them, at least one descent step
above the last attached pose: the detachment height itself moves by up to a step with the step
and with the mesh (docs/validation.md section 6), so closer to it "an attached state exists" is
not a property of the pose alone. Nothing here is a measured result; the set is a function of the
seed and of the solver's detection of detachment.

The descents' ranges are stored in stress_set_ranges.json (the 50 descents take 2 min of CPU,
half the stress test's time, and the poses depend on nothing else); ``python tests/stress_set.py``
recomputes and rewrites it, and tests/test_stress.py checks five of them (one of each lam) against
fresh descents.

Used by tests/test_stress.py and by bench/bench_scratch.py (which runs it on any core).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import List, Tuple

import numpy as np

import sqfilm
from sqfilm.core import equilibria
from sqfilm.core.rotations import uniform_rotations
from sqfilm.engine.probe import descent_poses
from sqfilm.engine.tracker import FilmState, FilmTracker

SEED = 20261216
LAMS = (2, 4, 6, 10, 20)
R_XY_MAX = 1.5
DESCENTS = 50  # orientations and positions; HEIGHTS poses each
HEIGHTS = 4
DESCENT_DZ = 0.02
RANGES_FILE = Path(__file__).with_name("stress_set_ranges.json")


@dataclass(frozen=True)
class Pose:
    lam: int
    R: np.ndarray
    centre: np.ndarray

    def config(self) -> sqfilm.Config:
        return sqfilm.Config(lam=self.lam, x0=float(self.centre[0]), y0=float(self.centre[1]),
                             z0=float(self.centre[2]))


def descents(seed: int = SEED, n: int = DESCENTS) -> List[Tuple[int, np.ndarray, float, float]]:
    """(lam, R, x0, y0) of the n descents: lam in turn, R Haar, (x0, y0) uniform on the disk."""
    rng = np.random.default_rng(seed)
    rotations = uniform_rotations(n, seed + 1)
    r = R_XY_MAX * np.sqrt(rng.random(n))
    phi = 2 * math.pi * rng.random(n)
    return [(LAMS[k % len(LAMS)], rotations[k], float(r[k] * math.cos(phi[k])), float(r[k] * math.sin(phi[k])))
            for k in range(n)]


def attached_range(lam: int, R: np.ndarray, x0: float, y0: float, dz: float = DESCENT_DZ):
    """(first attached z0, last attached z0) of the descent of this pose. The path starts with the
    object clear of the film and ends at detachment or where the object would come within 2 d_c of
    the base (or lower than object_reach above it, where some orientation would leave the tube)."""
    return descent_range(sqfilm.Config(lam=lam, x0=x0, y0=y0), R, dz)


def descent_range(cfg: sqfilm.Config, R: np.ndarray, dz: float = DESCENT_DZ):
    """attached_range for any object and tube: ``cfg`` gives them and (x0, y0)."""
    x0, y0 = cfg.x0, cfg.y0
    top = equilibria.make_object(cfg, [x0, y0, 6.0], R)
    z_start = cfg.flat_height_above + (6.0 - top.z_min()) + 2 * cfg.d_c
    # A path's end must keep the object inside the tube in every orientation (Config's z0 range:
    # above object_reach); the 2 d_c floor of a flat-lying object is lower than that.
    z_floor = max((6.0 - top.z_min()) + 2 * cfg.d_c, cfg.object_reach + 1e-9)
    tracker = FilmTracker(cfg)
    first = last = None
    for c, _ in descent_poses(cfg, z_start, z_floor, dz):
        res = tracker.step(c, R)
        if not res.converged:
            raise RuntimeError(f"descent of lam = {cfg.lam}, ({x0:.3f}, {y0:.3f}) failed at z0 = {c[2]:.4f}: "
                               f"{res.reason}")
        if tracker.state is FilmState.ATTACHED:
            first = c[2] if first is None else first
            last = c[2]
        elif tracker.state is FilmState.BELOW:
            break
    return first, last


def computed_ranges(seed: int = SEED, n: int = DESCENTS) -> List[Tuple[float, float]]:
    """attached_range of each descent, by running it."""
    return [attached_range(lam, R, x0, y0) for lam, R, x0, y0 in descents(seed, n)]


def stored_ranges(seed: int = SEED) -> List[Tuple[float, float]]:
    """The descents' attached ranges as RANGES_FILE holds them (for this seed, DESCENTS and
    DESCENT_DZ; ValueError, saying how to rewrite it, if it was written for others)."""
    doc = json.loads(RANGES_FILE.read_text(encoding="utf-8"))
    if (doc["seed"], doc["descents"], doc["dz"], len(doc["ranges"])) != (seed, DESCENTS, DESCENT_DZ, DESCENTS):
        raise ValueError(f"{RANGES_FILE.name} holds seed {doc['seed']}, {len(doc['ranges'])} of {doc['descents']} "
                         f"descents, dz {doc['dz']}; the set is seed {seed}, {DESCENTS}, {DESCENT_DZ}: rewrite it "
                         f"with python tests/stress_set.py")
    return [tuple(r) for r in doc["ranges"]]


def write_ranges(path: Path = RANGES_FILE, seed: int = SEED) -> None:
    """Run every descent and store its attached range (floats written exactly)."""
    computed = computed_ranges(seed)
    if any(first is None or last is None for first, last in computed):
        raise RuntimeError("a descent of the stress set never attached: the set has no heights for it")
    ranges = ",\n".join(f"  [{float(first)!r}, {float(last)!r}]" for first, last in computed)
    path.write_text(f'{{"seed": {seed}, "descents": {DESCENTS}, "dz": {DESCENT_DZ!r},\n'
                    f' "ranges": [\n{ranges}\n ]}}\n', encoding="utf-8")


def poses_of_descent(k: int, seed: int = SEED) -> List[Pose]:
    """The HEIGHTS poses of descent k: heights uniform in [last + DESCENT_DZ, first], the range
    as stored (for another seed, from the descent itself)."""
    lam, R, x0, y0 = descents(seed)[k]
    first, last = stored_ranges(seed)[k] if seed == SEED else attached_range(lam, R, x0, y0)
    rng = np.random.default_rng([seed, k])
    lo = last + DESCENT_DZ
    zs = lo + (first - lo) * rng.random(HEIGHTS)
    return [Pose(lam, R, np.array([x0, y0, z])) for z in zs]


if __name__ == "__main__":
    write_ranges()
    print(f"wrote {RANGES_FILE}")
