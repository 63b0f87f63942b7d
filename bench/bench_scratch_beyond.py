"""From-scratch equilibria beyond the stress set: the objects, tubes and contact angles the stress
set (tests/stress_set.py: lam <= 20, the paper's tube, right-angle contact, r_xy <= 1.5) leaves out.

Cases in turn, drawn with a fixed seed: (a) the paper's object with lam in {24, 30, 36, 40};
(b) super-ellipsoids, semi-axes uniform in [0.5, 1.4] and lam_h, lam_v uniform in [2, 12];
(c) lam in {2, 4, 10} with the contact angle uniform in [0.35 pi, 0.65 pi]; (d) lam in {2, 6, 10}
in a tube of radius uniform in [2.6, 6]. Orientation uniform on SO(3); (x0, y0) uniform on the disk
of radius r_c - 1.1 reach - 0.1 (the object's reach from its centre plus 0.1 + 10 % of it clear of
the wall). As
for the stress set, each case's own descent (steps of 0.02) gives the heights where an attached
state exists, and three heights drawn between its attachment and one step above its detachment
are solved from scratch (``sqfilm.equilibrium(..., attached=True)``). Printed: every pose, its
time and status, then the count, median and worst time per kind.

    PYTHONPATH=python python bench/bench_scratch_beyond.py [--cases 60] [--seed 7]

Times are wall times of one process on one core (compare runs of one session).
"""

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

import sqfilm
from sqfilm.core.rotations import uniform_rotations

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import stress_set  # noqa: E402 (the stress set's descents, from the tests)

KINDS = ("lam 24-40", "super-ellipsoid", "contact angle", "tube radius")
DZ = stress_set.DESCENT_DZ


def case_config(kind: int, rng) -> dict:
    if kind == 0:
        return dict(lam=int(rng.choice([24, 30, 36, 40])))
    if kind == 1:
        return dict(axes=tuple(float(a) for a in rng.uniform(0.5, 1.4, 3)), lam_h=float(rng.uniform(2, 12)),
                    lam_v=float(rng.uniform(2, 12)))
    if kind == 2:
        return dict(lam=int(rng.choice([2, 4, 10])), contact_angle=float(rng.uniform(0.35, 0.65) * math.pi))
    return dict(lam=int(rng.choice([2, 6, 10])), r_c=float(rng.uniform(2.6, 6.0)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=60)
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    rotations = uniform_rotations(args.cases, args.seed + 1)
    results = {kind: [] for kind in KINDS}
    for k in range(args.cases):
        kind = k % len(KINDS)
        kw = case_config(kind, rng)
        R = rotations[k]
        base = sqfilm.Config(**kw)
        r_max = max(0.0, base.r_c - 1.1 * base.object_reach - 0.1)
        r, phi = r_max * math.sqrt(rng.random()), 2 * math.pi * rng.random()
        x0, y0 = r * math.cos(phi), r * math.sin(phi)
        cfg = sqfilm.Config(**kw, x0=x0, y0=y0)
        first, last = stress_set.descent_range(cfg, R, DZ)
        if first is None:
            print(f"case {k} ({KINDS[kind]}) {kw}: the descent never attaches", flush=True)
            continue
        for z in (last + DZ) + (first - last - DZ) * rng.random(3):
            t0 = time.perf_counter()
            try:
                res = sqfilm.equilibrium(cfg, centre=(x0, y0, float(z)), R=R, attached=True)
                ok, why = res.converged and res.attached, res.reason
            except Exception as exc:  # a failure is a result here
                ok, why = False, f"{type(exc).__name__}: {exc}"
            seconds = time.perf_counter() - t0
            results[KINDS[kind]].append((ok, seconds))
            print(f"case {k} ({KINDS[kind]}) {kw} at ({x0:.3f}, {y0:.3f}, {z:.4f}): "
                  f"{'converged' if ok else 'FAILED ' + why} in {seconds:.2f} s", flush=True)
    print("\nkind              poses  converged  median s  worst s")
    everything = []
    for kind, rows in results.items():
        everything += rows
        if rows:
            t = np.array([s for _, s in rows])
            print(f"{kind:16s} {len(rows):6d} {sum(ok for ok, _ in rows):10d} {np.median(t):9.2f} {t.max():8.2f}")
    t = np.array([s for _, s in everything])
    print(f"{'all':16s} {len(everything):6d} {sum(ok for ok, _ in everything):10d} {np.median(t):9.2f} {t.max():8.2f}")


if __name__ == "__main__":
    main()
