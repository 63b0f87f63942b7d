"""Whole falls beyond the paper's study: random objects, tubes, contact angles, foams and weights,
from random orientations and off-centre starts, each run to its end; how each ended.

Cases in turn, drawn with a fixed seed (case k from the generator seeded (seed, k)): (a) the
paper's object with lam in {24, 30, 40}; (b) super-ellipsoids, semi-axes uniform in [0.5, 1.4],
lam_h and lam_v uniform in [2, 12]; (c) lam in {2, 4, 10} with the contact angle uniform in
[0.3 pi, 0.7 pi]; (d) lam in {2, 6, 10} in a tube of radius uniform in [2.6, 6]; (e) lam in
{2, 10} through a foam of 2 or 3 films; (f) lam in {4, 10, 20} with the Bond number uniform in
[0.3, 8]. Euler angles phi0, psi0 uniform in [-pi, pi], theta0 in [-pi/2, pi/2]; (x0, y0) uniform
on the disk of radius r_c - 1.2 reach - 0.1; z0 as `sqfilm run` starts it (a foam's default start
above its top film; raised, if tilted, until the object is 0.1 above the free film). Each fall
runs in memory to its end (detached, rested on the base, held off it by a film, completed at
max_steps, failed; "error" for one that cannot start, with the reason); printed: every run as it
ends, then the count of each end.

    PYTHONPATH=python python bench/falls_beyond.py [--cases 48] [--seed 11] [--workers 2]

A run that fails is a result here; its reason is printed with the pose it failed at.
"""

import argparse
import collections
import math
import time
from multiprocessing import Pool

import numpy as np

KINDS = ("lam 24-40", "super-ellipsoid", "contact angle", "tube radius", "foam", "weight")


def case_config(k: int, seed: int) -> dict:
    rng = np.random.default_rng([seed, k])
    kind = k % len(KINDS)
    if kind == 0:
        kw = dict(lam=int(rng.choice([24, 30, 40])))
    elif kind == 1:
        kw = dict(axes=tuple(float(a) for a in rng.uniform(0.5, 1.4, 3)), lam_h=float(rng.uniform(2, 12)),
                  lam_v=float(rng.uniform(2, 12)))
    elif kind == 2:
        kw = dict(lam=int(rng.choice([2, 4, 10])), contact_angle=float(rng.uniform(0.3, 0.7) * math.pi))
    elif kind == 3:
        kw = dict(lam=int(rng.choice([2, 6, 10])), r_c=float(rng.uniform(2.6, 6.0)))
    elif kind == 4:
        kw = dict(lam=int(rng.choice([2, 10])), films=int(rng.choice([2, 3])))
    else:
        kw = dict(lam=int(rng.choice([4, 10, 20])), bond=float(rng.uniform(0.3, 8.0)))
    angles = rng.uniform(-math.pi, math.pi, 3)
    kw.update(phi0=float(angles[0]), theta0=float(angles[1] / 2), psi0=float(angles[2]))
    return kw, rng


def run_case(args):
    k, seed = args
    import sqfilm
    from sqfilm.studies.catalogue import start_above_film

    kw, rng = case_config(k, seed)
    base = sqfilm.Config(**kw)
    r_max = max(0.0, base.r_c - 1.2 * base.object_reach - 0.1)
    r, phi = r_max * math.sqrt(rng.random()), 2 * math.pi * rng.random()
    # as `sqfilm run` builds it: a foam's default start above its top film, then raised if tilted
    cfg = start_above_film(sqfilm.Config.from_dict(dict(kw, x0=r * math.cos(phi), y0=r * math.sin(phi))))
    t0 = time.perf_counter()
    try:
        traj = sqfilm.simulate(cfg, progress=False)
        end, steps = str(traj.status), len(traj.rows)
        kinds = [kind for kind, _ in traj.events]
    except Exception as exc:  # an error is a result here
        end, steps, kinds = f"error: {type(exc).__name__}: {exc}", 0, []
    return k, KINDS[k % len(KINDS)], kw, (cfg.x0, cfg.y0, cfg.z0), end, steps, time.perf_counter() - t0, kinds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=48)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    ends = collections.Counter()
    with Pool(args.workers) as pool:
        for k, kind, kw, start, end, steps, seconds, kinds in pool.imap_unordered(
                run_case, [(k, args.seed) for k in range(args.cases)]):
            shown = {n: (round(v, 3) if isinstance(v, float) else v) for n, v in kw.items()}
            print(f"case {k} ({kind}) {shown} from ({start[0]:.3f}, {start[1]:.3f}, {start[2]:.3f}): {end}, "
                  f"{steps} steps, {seconds:.1f} s; events {' '.join(dict.fromkeys(kinds))}", flush=True)
            ends[end.split(":")[0] if not end.startswith("error") else "error"] += 1
    print("\nends:", ", ".join(f"{n} {c}" for n, c in ends.most_common()))


if __name__ == "__main__":
    main()
