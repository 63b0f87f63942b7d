"""Error against the number of faces: sphere (exact axisymmetric truth) and flat lam = 10 cube
(a fine reference), plain piecewise-linear film and with the consistency correction, over edge,
grading and far-edge factor.

    PYTHONPATH=python python bench/accuracy_per_face.py [--cases sphere4.5,cube4.0] [--edges 0.16,0.12,0.08]
        [--gradings 0.267,0.5,1] [--far 5] [--ref-edge 0.025] [--csv FILE]

Errors are signed (value - reference) for area, dp, Fn_z and Fp_z.  The cube's reference is the
corrected film at --ref-edge (grading 0.267, far 4 ref-edge), printed with the correction it
received (an upper bound on its own error, which the sphere's corrected convergence puts ~100x
lower).  The numbers are in
docs/validation.md section 3.
"""

import argparse
import csv
import math
import sys
import time

import numpy as np

import sqfilm
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric, track_axisymmetric

CASES = {
    "sphere4.5": (2, 4.5), "sphere5.6": (2, 5.6), "sphere3.8": (2, 3.8),
    "cube4.5": (10, 4.5), "cube4.0": (10, 4.0), "cube3.8": (10, 3.8), "cube3.2": (10, 3.2),
}


def sphere_truth(z0):
    if z0 >= 4.5:
        f = solve_axisymmetric(SphereMeridian(1.0, z0))
    else:  # the branch a descent follows (metastable below the rest plane)
        f = track_axisymmetric([SphereMeridian(1.0, z) for z in np.arange(4.5, z0 - 1e-9, -0.1)] +
                               [SphereMeridian(1.0, z0)])[-1]
    return dict(area=f.area, dp=f.dp, Fn=f.Fn_z, Fp=f.Fp_z)


def values(res):
    return dict(area=res.area, dp=res.dp, Fn=res.Fn[2], Fp=res.Fp[2])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="sphere4.5,sphere5.6,cube4.0,cube3.8")
    ap.add_argument("--edges", default="0.16,0.12,0.08,0.06")
    ap.add_argument("--gradings", default="0.267,0.5,1")
    ap.add_argument("--far", default="5", help="edge_far / edge factors, comma separated")
    ap.add_argument("--ref-edge", type=float, default=0.025)
    ap.add_argument("--csv", default=None)
    args = ap.parse_args()
    rows = []
    for case in args.cases.split(","):
        lam, z0 = CASES[case]
        centre = [0.0, 0.0, z0]
        if lam == 2:
            ref = sphere_truth(z0)
            print(f"{case}: exact axisymmetric reference {ref}", flush=True)
        else:
            e = args.ref_edge
            t = time.perf_counter()
            fine = sqfilm.equilibrium(sqfilm.Config(lam=lam, edge=e, edge_far=4 * e, grading=0.267, correction=True),
                                      centre=centre, attached=True)
            ref = values(fine)
            c = fine.correction
            print(f"{case}: reference corrected at edge {e} ({fine.n_faces} faces, {time.perf_counter() - t:.0f} s) "
                  f"{ref}; correction applied there: area {c['area']:+.2e}, dp {c['dp']:+.2e}, "
                  f"F_z {c['force'][2]:+.2e}", flush=True)
        for far in (float(x) for x in args.far.split(",")):
            for g in (float(x) for x in args.gradings.split(",")):
                for e in (float(x) for x in args.edges.split(",")):
                    ef = min(far * e, 1.0)
                    for corr in (False, True):
                        cfg = sqfilm.Config(lam=lam, edge=e, edge_far=ef, grading=g, correction=corr)
                        t = time.perf_counter()
                        res = sqfilm.equilibrium(cfg, centre=centre, attached=True)
                        dt = time.perf_counter() - t
                        err = {k: v - ref[k] for k, v in values(res).items()}
                        row = dict(case=case, edge=e, grading=g, edge_far=ef, corrected=corr, faces=res.n_faces,
                                   seconds=round(dt, 3), **{f"err_{k}": v for k, v in err.items()})
                        rows.append(row)
                        print(f"  {case} edge {e:<5} grading {g:<5} far {ef:<5.3f} {'corr ' if corr else 'plain'} "
                              f"faces {res.n_faces:6d} {dt:6.2f} s  area {err['area']:+.2e}  dp {err['dp']:+.2e}  "
                              f"Fn {err['Fn']:+.2e}  Fp {err['Fp']:+.2e}", flush=True)
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
