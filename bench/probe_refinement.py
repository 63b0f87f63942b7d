"""How the prescribed descent's two path properties behave under mesh refinement:

* area continuity: the per-step departure of A(z_k+1) - A(z_k) from the virtual-work law
  -(z_k+1 - z_k) mean(F_z), over attached steps, split into steps where the upkeep changed the
  face count and steps where it did not;
* path independence: the warm film's area against a from-scratch equilibrium at sampled poses,
  and against itself re-solved on its own mesh (no remeshing) from a jiggle of --jiggle local
  edges along the normals.

    PYTHONPATH=python python bench/probe_refinement.py [--lam 10] [--edges 0.16,0.08,0.04] [--jiggle 0.1]

edge_far follows Config's default (5 edge, at most 0.5), so the whole mesh refines. The numbers
are in docs/validation.md section 6.
"""

import argparse
import time

import numpy as np

import sqfilm
from sqfilm.engine.probe import descent_poses
from sqfilm.engine.tracker import FilmTracker


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lam", type=int, default=10)
    ap.add_argument("--edges", default="0.16,0.08,0.04")
    ap.add_argument("--jiggle", type=float, default=0.1)
    args = ap.parse_args()
    samples = [5.8, 5.0, 4.2, 3.4] if args.lam > 2 else [5.8, 5.0, 4.2, 3.6]
    for edge in (float(e) for e in args.edges.split(",")):
        cfg = sqfilm.Config(lam=args.lam, edge=edge)
        tracker, rows, warm = FilmTracker(cfg), [], {}
        t0 = time.perf_counter()
        for c, R in descent_poses(cfg, 6.2, 2.5, 0.01):
            faces_before = tracker.film.n_faces if tracker.film is not None else -1
            res = tracker.step(c, R)
            Fz = res.forces.force[2]
            rows.append((c[2], res.area, Fz, res.attached, tracker.film.n_faces != faces_before))
            for zs in samples:
                if abs(c[2] - zs) < 1e-9:
                    rep = tracker.film.copy().equilibrate(tracker.fixed_mesh_options(jiggle=args.jiggle, seed=7))
                    warm[zs] = (res.area, rep.area if rep.converged else float("nan"))
        z, A, Fz, att, remeshed = map(np.array, zip(*rows))
        both = att[:-1] & att[1:]
        residual = np.abs(np.diff(A) + np.diff(z) * 0.5 * (Fz[:-1] + Fz[1:]))[both]
        changed = remeshed[1:][both]
        print(f"lam {args.lam}, edge {edge} ({time.perf_counter() - t0:.0f} s): virtual-work residual per step "
              f"max {residual.max():.2e}, rms {np.sqrt(np.mean(residual ** 2)):.2e}; "
              f"{changed.sum()} steps with a face-count change (max {residual[changed].max():.2e}), "
              f"{(~changed).sum()} without (max {residual[~changed].max():.2e}, median {np.median(residual[~changed]):.2e})")
        for zs, (a, same_mesh) in warm.items():
            cold = sqfilm.equilibrium(cfg, centre=[0, 0, zs], attached=True).area
            print(f"    z0 = {zs}: warm {a:.9f}, from scratch {cold:.9f}, relative difference {abs(a - cold) / cold:.2e}; "
                  f"re-solved on its own mesh from a jiggle of {args.jiggle}: {abs(same_mesh - a) / a:.2e}")


if __name__ == "__main__":
    main()
