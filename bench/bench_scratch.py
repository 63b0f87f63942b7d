"""From-scratch equilibria over the stress set (tests/stress_set.py): time, status, virtual-work
agreement and mesh quality per pose, and the median and worst time.

    PYTHONPATH=python python bench/bench_scratch.py --write-poses poses.json     # the stress set's poses
    PYTHONPATH=python python bench/bench_scratch.py --poses poses.json [--csv out.csv] [--no-virtual-work] [--preset accurate]

The first form saves the stress set's poses (the heights between attachment and detachment of
each pose's own descent, from the ranges in tests/stress_set_ranges.json; `python
tests/stress_set.py` first rewrites them from this core's descents); the second solves every pose from scratch with
whatever core `sqfilm` imports, so two cores can be compared on the same poses in one session.
It uses only `sqfilm.equilibrium` and `sqfilm.virtual_work`, which every core has (and
`Config.preset` for `--preset`, on cores that have presets; with the accurate preset's correction
the virtual work differentiates the corrected energy). Times are wall
times of one process on one core (this machine is shared: compare runs of one session).
"""

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import sqfilm

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def write_poses(path: Path, descents: int) -> None:
    import stress_set as ss

    poses = []
    for k in range(descents):
        for p in ss.poses_of_descent(k):
            poses.append({"descent": k, "lam": p.lam, "R": p.R.tolist(), "centre": p.centre.tolist()})
        print(f"descent {k}: {len(poses)} poses", flush=True)
    path.write_text(json.dumps(poses))


def solve_pose(p: dict, check_virtual_work: bool = True, preset: str = "default") -> dict:
    centre, R = np.array(p["centre"]), np.array(p["R"])
    fields = dict(lam=p["lam"], x0=float(centre[0]), y0=float(centre[1]), z0=float(centre[2]))
    cfg = sqfilm.Config.preset(preset, **fields) if preset != "default" else sqfilm.Config(**fields)
    row = {"descent": p["descent"], "lam": p["lam"], "x0": centre[0], "y0": centre[1], "z0": centre[2]}
    t0 = time.perf_counter()
    try:
        res = sqfilm.equilibrium(cfg, centre=centre, R=R, attached=True)
        row.update(seconds=time.perf_counter() - t0, status=res.reason, converged=res.converged,
                   iterations=res.iterations, faces=res.n_faces, area=res.area)
    except Exception as exc:  # a from-scratch failure is a result here, not an error
        row.update(seconds=time.perf_counter() - t0, status=f"error: {' '.join(str(exc).split())}",
                   converged=False, iterations=-1, faces=-1)
        return row
    if not check_virtual_work:
        return row
    try:
        vw = sqfilm.virtual_work(cfg, centre=centre, R=R, attached=True)
        g = np.concatenate([vw.force, vw.torque / cfg.r_s])
        d = np.concatenate([vw.force_difference, vw.torque_difference / cfg.r_s])
        row.update(force_error=float(np.linalg.norm(vw.force_difference) / np.linalg.norm(vw.force)),
                   wrench_error=float(np.linalg.norm(d) / np.linalg.norm(g)), force=float(np.linalg.norm(vw.force)))
    except Exception as exc:
        row.update(force_error=math.nan, wrench_error=math.nan, force=math.nan,
                   status=row["status"] + f"; virtual work: {' '.join(str(exc).split())}")
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-poses", type=Path, help="write the stress set's poses here")
    ap.add_argument("--descents", type=int, default=50)
    ap.add_argument("--poses", type=Path, help="solve the poses of this file")
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--no-virtual-work", action="store_true",
                    help="time and status only (virtual work costs a dozen more solves per pose)")
    ap.add_argument("--preset", default="default", help="solve with this Config preset (default: the defaults)")
    args = ap.parse_args()
    if args.write_poses:
        write_poses(args.write_poses, args.descents)
        return
    poses = json.loads(args.poses.read_text())
    rows = []
    for k, p in enumerate(poses):
        row = solve_pose(p, not args.no_virtual_work, args.preset)
        rows.append(row)
        print(f"{k:3d} lam {row['lam']:2d} z0 {row['z0']:.4f} {row['seconds']:7.3f} s {row['status'][:60]}"
              f"  F err {row.get('force_error', math.nan):.1e}", flush=True)
    t = np.array([r["seconds"] for r in rows])
    ok = [r for r in rows if r["converged"]]
    fe = np.array([r.get("force_error", math.nan) for r in ok])
    tc = np.array([r["seconds"] for r in ok])
    print(f"\n{len(rows)} poses: {len(ok)} converged; time median {np.median(t):.3f} s, worst {t.max():.3f} s, "
          f"total {t.sum():.1f} s; converged ones: median {np.median(tc) if len(tc) else math.nan:.3f} s, "
          f"worst {tc.max() if len(tc) else math.nan:.3f} s")
    if np.isfinite(fe).any():
        print(f"force vs virtual work: median {np.nanmedian(fe):.1e}, worst {np.nanmax(fe):.1e}, "
              f"over 1 %: {int(np.sum(fe > 0.01))}")
    for r in rows:
        if not r["converged"] or r.get("force_error", 0) > 0.01:
            print(f"  failed: descent {r['descent']} lam {r['lam']} ({r['x0']:.3f}, {r['y0']:.3f}, {r['z0']:.4f}): "
                  f"{r['status']}; force error {r.get('force_error', math.nan):.1e}")
    if args.csv:
        with args.csv.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=sorted({k for r in rows for k in r}))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
