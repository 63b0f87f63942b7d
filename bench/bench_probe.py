"""Benchmark of the prescribed descent: mean wall time and mean number of area-gradient
evaluations per pose along z0 = 6.2 -> 2.5 (dz = 0.01) at the default edge.

    PYTHONPATH=python python bench/bench_probe.py [--lam 10] [--edge 0.08] [--dz 0.01]

Wall time is machine-dependent (this machine is shared: compare within one run); the gradient
evaluations, Newton iterations and factorisations per pose are the machine-independent figures.
The warm predictor solves with the factorisation the last pose ended with; a predictor that has to
factorise (a new mesh, or a pose that converged at its prediction before) counts as a Newton
iteration. Targets per attached pose: <= 2 Newton iterations, <= 8 gradient evaluations and
<= 5 ms on one core.
"""

import argparse
import time

import numpy as np

import sqfilm
from sqfilm.engine.probe import descent_poses
from sqfilm.engine.tracker import FilmState, FilmTracker


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lam", type=int, default=10)
    ap.add_argument("--edge", type=float, default=0.08)
    ap.add_argument("--dz", type=float, default=0.01)
    args = ap.parse_args()
    cfg = sqfilm.Config(lam=args.lam, edge=args.edge)
    tracker = FilmTracker(cfg)
    times, evals, iters, facts, states = [], [], [], [], []
    t_all = time.perf_counter()
    for c, R in descent_poses(cfg, 6.2, 2.5, args.dz):
        t0 = time.perf_counter()
        res = tracker.step(c, R)
        times.append(time.perf_counter() - t0)
        evals.append(res.gradient_evaluations)
        iters.append(res.iterations)
        facts.append(res.factorisations)
        states.append(tracker.state)
        if not res.converged:
            raise SystemExit(f"pose at z0 = {c[2]:.3f} did not converge: {res.reason}")
    total = time.perf_counter() - t_all
    times, evals, iters, facts = map(np.asarray, (times, evals, iters, facts))
    att = np.array([s is FilmState.ATTACHED for s in states])
    print(f"lam = {args.lam}, edge = {args.edge}, dz = {args.dz}: {len(times)} poses in {total:.1f} s")
    print(f"{'poses':>10} {'n':>5} {'ms/pose':>9} {'median ms':>10} {'grad evals':>11} {'Newton its':>11} "
          f"{'factorisations':>15}")
    for name, m in (("all", np.ones_like(att)), ("attached", att), ("free", ~att)):
        if m.sum() == 0:
            continue
        print(f"{name:>10} {m.sum():5d} {1e3 * times[m].mean():9.1f} {1e3 * np.median(times[m]):10.1f} "
              f"{evals[m].mean():11.1f} {iters[m].mean():11.2f} {facts[m].mean():15.2f}")


if __name__ == "__main__":
    main()
