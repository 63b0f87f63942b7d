"""Convergence of the plain piecewise-linear film under self-similar refinement (edge_far =
--far x edge, the default grading length, so the whole sizing field scales with the edge), and
of the corrected film (--correction on).

    PYTHONPATH=python python bench/convergence_study.py [--cases sphere4.5,cube4.5,cube4.0,offcentre]
        [--edges 0.16,0.08,0.04,0.02] [--far 4] [--grading 0.267] [--correction off|on]

The sphere's errors are against the exact axisymmetric film (sqfilm.reference.axisymmetric);
the other cases print differences between consecutive levels and the observed order
log2(|d_coarse| / |d_fine|).  docs/validation.md section 3 quotes this script.
"""
import argparse
import math
import time

import numpy as np

import sqfilm
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric

CASES = {"sphere4.5": (2, [0, 0, 4.5]), "sphere5.6": (2, [0, 0, 5.6]), "cube4.5": (10, [0, 0, 4.5]),
         "cube4.0": (10, [0, 0, 4.0]), "offcentre": (2, [1.0, 0, 4.5])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="sphere4.5,cube4.5,offcentre")
    ap.add_argument("--edges", default="0.16,0.08,0.04,0.02")
    ap.add_argument("--far", type=float, default=4.0)
    ap.add_argument("--grading", type=float, default=None)
    ap.add_argument("--correction", default="off", choices=("off", "on"))
    args = ap.parse_args()
    edges = [float(e) for e in args.edges.split(",")]
    for case in args.cases.split(","):
        lam, centre = CASES[case]
        truth = None
        if case.startswith("sphere"):
            f = solve_axisymmetric(SphereMeridian(1.0, centre[2]))
            truth = dict(area=f.area, dp=f.dp, Fn_z=f.Fn_z, Fp_z=f.Fp_z)
        rows = []
        for e in edges:
            kw = dict(lam=lam, edge=e, edge_far=args.far * e, correction=args.correction == "on")
            if args.grading is not None:
                kw["grading"] = args.grading
            t = time.perf_counter()
            r = sqfilm.equilibrium(sqfilm.Config(**kw), centre=centre, attached=True)
            vals = dict(area=r.area, dp=r.dp, Fn_x=r.Fn[0], Fn_z=r.Fn[2], Fp_z=r.Fp[2])
            rows.append((e, r.n_faces, time.perf_counter() - t, vals))
            print(f"{case} edge {e}: {r.n_faces} faces, {rows[-1][2]:.1f} s, " +
                  ", ".join(f"{k} {v:.9f}" for k, v in vals.items()), flush=True)
        keys = ["area", "dp", "Fn_z", "Fp_z"] + (["Fn_x"] if case == "offcentre" else [])
        for k in keys:
            v = np.array([row[3][k] for row in rows])
            if truth is not None and k in truth:
                err = v - truth[k]
                orders = [math.log2(abs(err[i] / err[i + 1])) for i in range(len(err) - 1)]
                print(f"  {k}: errors " + " / ".join(f"{x:+.3e}" for x in err) +
                      "; orders " + ", ".join(f"{o:.2f}" for o in orders))
            else:
                d = np.diff(v)
                orders = [math.log2(abs(d[i] / d[i + 1])) for i in range(len(d) - 1)]
                print(f"  {k}: differences " + " / ".join(f"{x:+.3e}" for x in d) +
                      "; observed orders " + ", ".join(f"{o:.2f}" for o in orders))


if __name__ == "__main__":
    main()
