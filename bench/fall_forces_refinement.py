"""The default fall's forces against finer meshes, pose by pose.

The default object (Config(): the flat lam = 10 cube on the tube's axis) falls straight down by
symmetry, so its fall visits the poses of the prescribed descent z0 = 6.2 -> 2.5; this script
tracks that descent at the default edge and at finer ones (one mesh family, below) and
compares the film's vertical force F_z = Fn_z + Fp_z at every pose where all are attached.

    PYTHONPATH=python python bench/fall_forces_refinement.py [--edges 0.08,0.06,0.04] [--dz 0.05]
        [--lam 10] [--correction off|on] [--grading 0.267] [--far-factor 5] [--curvature-angle 0]

The meshes are one family: the grading length is the same at every edge, edge_far is
min(0.5, far-factor edge) (Config's rule at the default 5), and a curvature angle given for the
first edge listed is scaled with the edge at the others, so that every length of the sizing field
shrinks with the edge (edge_far only below its cap of 0.5).

Printed: faces per pose at each edge, how far the chord-midpoint force rule would move F_z, and for each coarser edge against the finest and against
the next finer one, the largest |ΔF_z| relative to |F_z| at that pose (over the poses where |F_z|
exceeds 10 % of its maximum: F_z crosses zero at z0 = h/2), and relative to max |F_z| over the
descent, with the z0 where each occurs. docs/validation.md sections 3.7 and 3.9 quote it.
"""

import argparse
import time

import numpy as np

import sqfilm
from sqfilm import reference as ref
from sqfilm.engine.probe import descent_poses
from sqfilm.engine.tracker import FilmTracker


def track(cfg, dz):
    """z0, F_z, faces per pose, and F_z with the network force by the chord-midpoint rule
    (reference twin on the same loop), NaN where the film is free."""
    tracker, z, Fz, faces, Fz_mid = FilmTracker(cfg), [], [], [], []
    tension = 2.0 * cfg.gamma
    for c, R in descent_poses(cfg, 6.2, 2.5, dz):
        res = tracker.step(c, R)
        z.append(c[2])
        Fz.append(res.forces.force[2] if res.attached else np.nan)
        faces.append(tracker.film.n_faces if res.attached else 0)
        if res.attached:
            loop = tracker.film.vertices[tracker.film.object_loop]
            Fn_mid, _ = ref.network_force_midpoint(cfg.lam, cfg.r_s, c, R, loop)
            Fz_mid.append(tension * Fn_mid[2] + res.forces.Fp[2])
        else:
            Fz_mid.append(np.nan)
    return np.array(z), np.array(Fz), np.array(faces), np.array(Fz_mid)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edges", default="0.08,0.06,0.04")
    ap.add_argument("--dz", type=float, default=0.05)
    ap.add_argument("--lam", type=int, default=10)
    ap.add_argument("--correction", default="off", choices=("off", "on"))
    ap.add_argument("--grading", type=float, default=sqfilm.Config().grading)
    ap.add_argument("--far-factor", type=float, default=5.0)
    ap.add_argument("--curvature-angle", type=float, default=0.0)
    args = ap.parse_args()
    edges = [float(e) for e in args.edges.split(",")]
    runs = {}
    for e in edges:
        t = time.perf_counter()
        cfg = sqfilm.Config(lam=args.lam, edge=e, correction=args.correction == "on", grading=args.grading,
                            edge_far=min(0.5, args.far_factor * e),
                            curvature_angle=args.curvature_angle * e / edges[0])
        z, Fz, faces, Fz_mid = track(cfg, args.dz)
        runs[e] = (z, Fz, faces)
        att = faces > 0
        rule = np.abs(Fz_mid - Fz)[att] / np.abs(Fz[att]).max()
        print(f"edge {e}: {time.perf_counter() - t:.0f} s, attached poses {att.sum()}, faces per pose "
              f"median {np.median(faces[att]):.0f}, range {faces[att].min()}-{faces[att].max()}; the chord-midpoint "
              f"rule's F_z differs by max {rule.max():.2e}, median {np.median(rule):.2e} of max |F_z|", flush=True)
    for i, e in enumerate(edges[:-1]):
        for ref in sorted({edges[i + 1], edges[-1]}):
            z, F, _ = runs[e]
            _, G, _ = runs[ref]
            both = np.isfinite(F) & np.isfinite(G)
            d = np.abs(F - G)[both]
            scale = np.abs(G[both]).max()
            big = np.abs(G[both]) > 0.1 * scale  # away from the zero crossing of F_z at z0 = h/2
            rel = d[big] / np.abs(G[both][big])
            zb = z[both]
            k, j = int(np.argmax(rel)), int(np.argmax(d))
            print(f"edge {e} vs {ref}: {both.sum()} poses, {big.sum()} with |F_z| > 10 % of its max; there "
                  f"max |dF_z| / |F_z| {rel.max():.2e} (z0 = {zb[big][k]:.2f}), median {np.median(rel):.2e}, "
                  f"{(rel > 1e-3).sum()} above 0.1 % (z0 = {', '.join(f'{x:.2f}' for x in zb[big][rel > 1e-3])}); "
                  f"max |dF_z| / max |F_z| {d.max() / scale:.2e} (z0 = {zb[j]:.2f}, max |F_z| = {scale:.4f})")

if __name__ == "__main__":
    main()
