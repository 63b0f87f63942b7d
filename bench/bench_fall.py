"""Benchmark of whole falls: wall time, steps, solver iterations and area-gradient
evaluations per step for the sphere, the flat lam = 10 cube, a prolate spheroid (c/a = 2, the unit
sphere's volume, tilted 30 degrees) and a rounded rod (lam_h = 2, lam_v = 12, radius 0.5,
half-length 1.2, upright, Bond number 5: at the default 1.95 the film holds it lying along x for
5000 steps), and how far the forces at the chosen edge length are from those
of the next finer mesh (edge / 2).

    PYTHONPATH=python python bench/bench_fall.py [--edge 0.08] [--cases sphere,flat10,spheroid,rod] [--no-convergence]

One process, one core (the solver is single-threaded). Wall time depends on the machine and its
load (this machine is shared: compare numbers from one run); gradient evaluations per step do not.
Targets at the default edge: the lam = 10 fall in <= 4 s and the sphere's in <= 5 s, with forces
within 1 % of the next finer edge's.
"""

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

import sqfilm
from sqfilm.core.equilibria import equilibrium
from sqfilm.engine.tracker import FilmTracker
from sqfilm.engine.fall import simulate

_A = 2.0 ** (-1.0 / 3.0)
CASES = {"sphere": dict(lam=2), "flat10": dict(lam=10),
         "spheroid": dict(lam=2, axes=(_A, _A, 2.0 * _A), theta0=math.pi / 6, z0=6.6),
         "rod": dict(axes=(0.5, 0.5, 1.2), lam_h=2.0, lam_v=12.0, bond=5.0, z0=6.6)}


class CountingTracker(FilmTracker):
    """A FilmTracker that adds up what each step cost."""

    def __init__(self, cfg):
        super().__init__(cfg)
        self.evaluations = 0
        self.iterations = 0
        self.steps = 0
        self.attached_steps = 0

    def step(self, centre, R):
        res = super().step(centre, R)
        self.evaluations += res.gradient_evaluations
        self.iterations += res.iterations
        self.steps += 1
        self.attached_steps += bool(res.attached)
        return res


def fall_row(name, cfg):
    tracker = CountingTracker(cfg)
    with tempfile.TemporaryDirectory() as tmp:  # written as `sqfilm run` writes it: rows + checkpoints
        t0 = time.perf_counter()
        traj = simulate(cfg, out=Path(tmp) / "fall.h5", progress=False, tracker=tracker)
        wall = time.perf_counter() - t0
    att = [r for r in traj.rows if r["attached"]]
    return {
        "case": name, "edge": cfg.edge, "status": traj.status.kind.value, "wall_s": wall, "steps": tracker.steps,
        "attached": tracker.attached_steps, "ms_per_attached_step": 1e3 * wall / max(1, tracker.attached_steps),
        "iter_per_step": tracker.iterations / max(1, tracker.steps),
        "grad_per_attached_step": tracker.evaluations / max(1, tracker.attached_steps),
        "faces": max(r["n_vertices"] for r in traj.rows) * 2,
        "Fnz_max": max(r["Fn"][2] for r in att) if att else float("nan"),
        "heights": [float(r["centre"][2]) for r in att],
    }


def convergence(name, cfg, heights):
    """max over three attached poses of |F(edge) - F(edge/2)| / max |F_z| along the fall."""
    zs = np.quantile(heights, [0.2, 0.5, 0.8])
    errs, scale = [], 0.0
    for z in zs:
        c = np.array([cfg.x0, cfg.y0, z])
        a = equilibrium(cfg, centre=c, R=cfg.initial_rotation(), attached=True)
        b = equilibrium(cfg.replace(edge=cfg.edge / 2), centre=c, R=cfg.initial_rotation(), attached=True)
        fa, fb = a.Fn + a.Fp, b.Fn + b.Fp
        errs.append(float(np.abs(fa - fb).max()))
        scale = max(scale, float(np.abs(fb).max()))
    return max(errs) / scale, zs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edge", type=float, default=0.08)
    ap.add_argument("--cases", default="sphere,flat10,spheroid,rod")
    ap.add_argument("--no-convergence", action="store_true", help="skip the comparison with edge / 2")
    args = ap.parse_args()
    print(f"{'case':8s} {'edge':>6s} {'status':>9s} {'wall s':>7s} {'steps':>6s} {'attached':>8s} "
          f"{'ms/att.step':>11s} {'iter/step':>9s} {'grad/att.step':>13s} {'faces':>6s} {'force vs edge/2':>15s}")
    for name in args.cases.split(","):
        cfg = sqfilm.Config(edge=args.edge, **CASES[name])
        row = fall_row(name, cfg)
        conv = "" if args.no_convergence else f"{convergence(name, cfg, row['heights'])[0]:.2%}"
        print(f"{row['case']:8s} {row['edge']:6.3f} {row['status']:>9s} {row['wall_s']:7.1f} {row['steps']:6d} "
              f"{row['attached']:8d} {row['ms_per_attached_step']:11.1f} {row['iter_per_step']:9.1f} "
              f"{row['grad_per_attached_step']:13.1f} {row['faces']:6d} {conv:>15s}", flush=True)


if __name__ == "__main__":
    main()
