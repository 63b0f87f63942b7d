"""The default fall's forces against finer meshes, pose by pose.

The default object (Config(): the flat lam = 10 cube on the tube's axis) falls straight down by
symmetry, so its fall visits the poses of the prescribed descent z0 = 6.2 -> 2.5; this script
tracks that descent at the default edge and at finer ones (edge_far by Config's default rule) and
compares the film's vertical force F_z = Fn_z + Fp_z at every pose where all are attached.

    PYTHONPATH=python python bench/fall_forces_refinement.py [--edges 0.08,0.06,0.04] [--dz 0.05]
        [--lam 10] [--correction off|on]

Printed: faces per pose at each edge, and for each coarser edge against the finest and against
the next finer one, the largest |ΔF_z| relative to |F_z| at that pose, relative to max |F_z| over
the descent, and the z0 where it occurs. docs/validation.md section 3.4 quotes it.
"""

import argparse
import time

import numpy as np

import sqfilm
from sqfilm.engine.probe import descent_poses
from sqfilm.engine.tracker import FilmTracker


def track(cfg, dz):
    tracker, z, Fz, faces = FilmTracker(cfg), [], [], []
    for c, R in descent_poses(cfg, 6.2, 2.5, dz):
        res = tracker.step(c, R)
        z.append(c[2])
        Fz.append(res.forces.force[2] if res.attached else np.nan)
        faces.append(tracker.film.n_faces if res.attached else 0)
    return np.array(z), np.array(Fz), np.array(faces)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edges", default="0.08,0.06,0.04")
    ap.add_argument("--dz", type=float, default=0.05)
    ap.add_argument("--lam", type=int, default=10)
    ap.add_argument("--correction", default="off", choices=("off", "on"))
    args = ap.parse_args()
    edges = [float(e) for e in args.edges.split(",")]
    runs = {}
    for e in edges:
        t = time.perf_counter()
        cfg = sqfilm.Config(lam=args.lam, edge=e, correction=args.correction == "on")
        z, Fz, faces = track(cfg, args.dz)
        runs[e] = (z, Fz, faces)
        att = faces > 0
        print(f"edge {e}: {time.perf_counter() - t:.0f} s, attached poses {att.sum()}, faces per pose "
              f"median {np.median(faces[att]):.0f}, range {faces[att].min()}-{faces[att].max()}", flush=True)
    for i, e in enumerate(edges[:-1]):
        for ref in sorted({edges[i + 1], edges[-1]}):
            z, F, _ = runs[e]
            _, G, _ = runs[ref]
            both = np.isfinite(F) & np.isfinite(G)
            d = np.abs(F - G)[both]
            rel = d / np.abs(G[both])
            scale = np.abs(G[both]).max()
            k = int(np.argmax(rel))
            print(f"edge {e} vs {ref}: {both.sum()} poses; max |dF_z| / |F_z| {rel.max():.2e} (z0 = {z[both][k]:.2f}, "
                  f"F_z = {G[both][k]:+.4f}), median {np.median(rel):.2e}; max |dF_z| / max|F_z| {d.max() / scale:.2e} "
                  f"(max |F_z| = {scale:.4f}); poses above 0.1 %: {(rel > 1e-3).sum()}")


if __name__ == "__main__":
    main()
