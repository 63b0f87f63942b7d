"""Falls with the consistency correction on the default mesh and on the curvature-refined mesh.

The refined mesh (grading 0.2, edge_far 0.5, curvature_angle 0.15; docs/validation.md section
3.9) puts the corrected forces of the default fall within 0.1 % of the next finer mesh, also where
the film holds on a rounded edge of the object, and remeshes often while it does.
Here the two meshes are compared on other falls by how they end. This prints, for
each case and both meshes, how the fall ends and what it costs: wall time, steps, the detachment
height, the largest upward force, and where the object ends (x0 and the R_33 of its rotation).

    PYTHONPATH=python python bench/refined_mesh_falls.py [--cases sphere,lam4,flat10,tilted,offcentre]

One process, one core, the fall in memory (no run file). Wall times depend on the machine's load:
compare the two meshes of one case, run one after the other.
"""

import argparse
import math
import time

import sqfilm

try:
    from sqfilm.core.config import ACCURATE_MESH as REFINED
except ImportError:  # pragma: no cover - cores before the accurate preset, for old/new comparisons
    REFINED = dict(grading=0.2, edge_far=0.5, curvature_angle=0.15)
CASES = {
    "sphere": dict(lam=2),
    "lam4": dict(lam=4),
    "flat10": dict(lam=10),
    # from the default z0 = 6.2 the tilted cube's lowest point would lie below the film (4.895 < 4.924)
    "tilted": dict(lam=10, phi0=0.2 * math.pi, z0=6.4),
    "offcentre": dict(lam=10, x0=1.0),
}


def fall(kw):
    t = time.perf_counter()
    trajectory = sqfilm.simulate(sqfilm.Config(correction=True, **kw), progress=False)
    seconds = time.perf_counter() - t
    df = trajectory.to_pandas()
    detach = [step for event, step in trajectory.events if event == "detach"]
    return dict(status=trajectory.status, seconds=seconds, steps=len(df),
                detach_z0=float(df.loc[detach[0], "centre_z"]) if detach else float("nan"),
                max_Fz=float((df["Fn_z"] + df["Fp_z"]).max()),
                x0=float(df["centre_x"].iloc[-1]), R33=float(df["R_33"].iloc[-1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES))
    args = ap.parse_args()
    print(f"{'case':>10} {'mesh':>8} {'status':>9} {'s':>6} {'steps':>6} {'detach z0':>10} {'max F_z':>8} "
          f"{'end x0':>8} {'end R33':>9}")
    for name in args.cases.split(","):
        rows = {mesh: fall(dict(CASES[name], **extra)) for mesh, extra in (("default", {}), ("refined", REFINED))}
        for mesh, r in rows.items():
            print(f"{name:>10} {mesh:>8} {str(r['status']):>9} {r['seconds']:6.1f} {r['steps']:6d} "
                  f"{r['detach_z0']:10.4f} {r['max_Fz']:8.4f} {r['x0']:+8.4f} {r['R33']:9.6f}", flush=True)
        print(f"{'':>10} refined / default time: {rows['refined']['seconds'] / rows['default']['seconds']:.2f}")


if __name__ == "__main__":
    main()
