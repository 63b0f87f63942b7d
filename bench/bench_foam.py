"""Benchmark of a foam fall: the centred flat lam = 10 cube through N films (bubbles of length 5)
next to N times its fall through the paper's one film, in the same process.

    PYTHONPATH=python python bench/bench_foam.py [--films 6] [--edge 0.08] [--repeat 1]

A film the object is far from is flat and left alone, so a foam should cost N one-film passes and
the cheap steps of the free fall between the films (target: foam / (N x one film) <= 1.2). The one-
film fall and the foam fall run alternately (``--repeat`` times each) and the ratio is formed from
the sums: the machine is shared, so only numbers from one run compare. Both falls are written to a
run file as ``sqfilm run`` writes it (rows, checkpoints).
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import sqfilm
from sqfilm.engine.fall import simulate


def fall(cfg, tmp: Path, name: str) -> dict:
    t0 = time.perf_counter()
    traj = simulate(cfg, out=tmp / f"{name}.h5", progress=False)
    wall = time.perf_counter() - t0
    state = np.array([r["film_state"] for r in traj.rows])
    return {"status": traj.status.text, "wall": wall, "steps": len(traj.rows),
            "attached": int((state == 1).any(axis=1).sum()), "solver": sum(r["seconds"] for r in traj.rows),
            "detach": [float(traj.rows[s]["centre"][2]) for k, s in traj.events if k == "detach"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--films", type=int, default=6)
    ap.add_argument("--edge", type=float, default=0.08)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    one = sqfilm.Config(lam=10, edge=args.edge)
    foam = sqfilm.Config.from_dict(dict(lam=10, edge=args.edge, films=args.films, bubble_length=5.0))
    totals = {"one": 0.0, "foam": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            for name, cfg in (("one", one), ("foam", foam)):
                row = fall(cfg, Path(tmp), f"{name}{k}")
                totals[name] += row["wall"]
                print(f"{name:4s} films {cfg.films}: {row['status']}, {row['wall']:7.1f} s wall, {row['steps']:5d} steps "
                      f"({row['attached']} attached), solver {row['solver']:.1f} s, detached at z0 = "
                      + ", ".join(f"{z:.4f}" for z in row["detach"]), flush=True)
    ratio = totals["foam"] / (args.films * totals["one"])
    print(f"foam of {args.films} films / ({args.films} x one film) = {totals['foam']:.1f} / "
          f"({args.films} x {totals['one']:.1f}) = {ratio:.3f}  (target <= 1.2)")


if __name__ == "__main__":
    main()
