"""A fall that slides down the tube wall: the flat lam = 10 cube from x0 = 1 (r_xy/r_c = 0.25) at
edge 0.2 and twice the paper's step, the case of tests/test_contact.py. Prints the wall time, the
solver iterations and the steps that took more than 1000 of them (the steps where the warm
solver's ladder had to go past Newton on the mesh as it stands to the descent flow).

    PYTHONPATH=python python bench/bench_wall_fall.py
"""

import argparse
import time

import numpy as np

import sqfilm
from sqfilm.engine.fall import simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edge", type=float, default=0.2, help="target edge at the object [r_s] (default 0.2)")
    args = ap.parse_args()
    bond = sqfilm.Config().bond
    cfg = sqfilm.Config(lam=10, x0=1.0, edge=args.edge, epsilon=2.0 / (400.0 * bond))
    t0 = time.perf_counter()
    traj = simulate(cfg, progress=False)
    seconds = time.perf_counter() - t0
    its = np.array([r["solver_iterations"] for r in traj.rows])
    wall = np.array([r["wall_reaction"] for r in traj.rows]) > 0
    print(f"| status | steps | wall time [s] | solver iterations | steps > 1000 iterations | steps at the wall |")
    print(f"|---|---|---|---|---|---|")
    print(f"| {traj.status.text} | {len(traj.rows)} | {seconds:.1f} | {its.sum()} | {(its > 1000).sum()} | "
          f"{wall.sum()} |")


if __name__ == "__main__":
    main()
