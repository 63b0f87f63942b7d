"""Scaling with the mesh: the centred sphere at z0 = 4.5, from scratch and warm, at several edges.

    PYTHONPATH=python python bench/bench_scaling.py [--edges 0.08,0.04,0.02,0.01] [--warm 8] [--lam 2]

From scratch: `sqfilm.equilibrium` (building the film included). Warm: steps of dz = -0.005 from
that equilibrium, each timed (median) with the production warm path: `Film.equilibrate_at` where
the core has it, else `set_object_pose` + `equilibrate` with one averaging sweep (the tracker's
warm options of cores before the predictor). The network force's error is against the Richardson
limit of the three finest edges (at their observed order), so it needs at least three edges.
Edge_far is Config's default, min(0.5, 5 edge). Wall times of one process on one core.
"""

import argparse
import time

import numpy as np

import sqfilm

try:  # the package's layout moved; the bench runs on either
    from sqfilm.core import equilibria
except ImportError:  # pragma: no cover - older cores
    from sqfilm import equilibria


def warm_steps(cfg, film, n, dz=0.005):
    opts = equilibria.solver_options(cfg)
    warm_new = hasattr(film, "equilibrate_at")
    if not warm_new and hasattr(opts, "smooth_sweeps"):
        opts.smooth_sweeps = 1
    times, iters = [], []
    R = np.eye(3)
    for _ in range(n):
        c = np.array(film.object.centre) - np.array([0.0, 0.0, dz])
        t0 = time.perf_counter()
        if warm_new:
            rep = film.equilibrate_at(c, R, opts)
        else:
            film.set_object_pose(c, R)
            rep = film.equilibrate(opts)
        times.append(time.perf_counter() - t0)
        iters.append(rep.iterations)
        if not rep.converged:
            print(f"  warm step did not converge: {rep.reason}")
    return float(np.median(times)), float(np.mean(iters))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edges", default="0.08,0.04,0.02,0.01")
    ap.add_argument("--warm", type=int, default=8)
    ap.add_argument("--lam", type=int, default=2)
    args = ap.parse_args()
    rows = []
    for e in [float(x) for x in args.edges.split(",")]:
        cfg = sqfilm.Config(lam=args.lam, edge=e)
        centre = np.array([0.0, 0.0, 4.5])
        t0 = time.perf_counter()
        obj = equilibria.make_object(cfg, centre, np.eye(3))
        film, _ = equilibria.build_film(cfg, obj, True)
        rep = equilibria.solve(cfg, film)
        scratch = time.perf_counter() - t0
        F = film.forces()
        fnz = float(F["Fn"][2] if isinstance(F, dict) else F.Fn[2])
        warm, its = warm_steps(cfg, film, args.warm)
        rows.append((e, film.n_faces, scratch, rep.converged, fnz, warm, its))
        print(f"edge {e}: {film.n_faces} faces, from scratch {scratch:.3f} s ({'converged' if rep.converged else rep.reason}), "
              f"Fn_z {fnz:.6f}, warm median {1e3 * warm:.1f} ms ({its:.1f} iterations)", flush=True)
    if len(rows) >= 3:
        f0, f1, f2 = rows[-3][4], rows[-2][4], rows[-1][4]
        ratio = min(4.0, max(2.0, (f0 - f1) / (f1 - f2)))  # error(e) / error(e/2): order 1..2
        limit = f2 - (f1 - f2) / (ratio - 1.0)
        print(f"observed order {np.log2(ratio):.2f}, Fn_z limit {limit:.6f}")
        print(f"\n{'edge':>6} {'faces':>7} {'scratch s':>10} {'x faces':>8} {'x time':>7} {'warm ms':>8} {'x time':>7} "
              f"{'Fn_z err':>9}")
        for k, (e, nf, sc, ok, fnz, warm, its) in enumerate(rows):
            r = (f"{nf / rows[k - 1][1]:8.2f} {sc / rows[k - 1][2]:7.2f}" if k else f"{'':8} {'':7}")
            w = f"{warm / rows[k - 1][5]:7.2f}" if k else f"{'':7}"
            print(f"{e:6.3f} {nf:7d} {sc:10.3f} {r} {1e3 * warm:8.1f} {w} {abs(fnz / limit - 1):9.1e}")


if __name__ == "__main__":
    main()
