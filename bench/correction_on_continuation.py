"""The consistency correction on the mesher's film and on the continuation's, against the exact film.

    PYTHONPATH=python python bench/correction_on_continuation.py [--z0 4.5,5.6] [--edges 0.16,0.12,0.08,0.06]

The centred sphere (its exact film: sqfilm.reference.axisymmetric) at each height and edge, two
ways to the same pose: the mesher's attached film built at the pose and equilibrated there
(`Film.make_attached` + `equilibrate`), and the from-scratch path every run takes (the
continuation from the centred pose, `equilibria.build_film`). For each: faces, contact vertices,
and the plain and corrected (`consistency_correction`) errors of the area and of F_z = Fn_z + Fp_z.
With --ghosts, also the area corrected with an excess that counts the faces on the contact loop,
each given the mirror image of its third vertex through the object's tangent plane as its missing
opposite vertex (the numpy twin of the estimate; an experiment, not the core's rule).
docs/validation.md section 3.6a quotes the output.
"""

import argparse

import numpy as np

import sqfilm
from sqfilm.core import equilibria
from sqfilm.reference import interpolation_error as ie
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric


def excess_with_ghosts(film) -> float:
    """The estimated excess with a mirror ghost across every contact-loop edge (see the module)."""
    X = np.asarray(film.vertices)
    F = np.asarray(film.faces)
    tags = np.asarray(film.tags)
    opp = ie.face_opposite_vertices(F)
    ghosts = []
    for k, j in zip(*np.nonzero(opp < 0)):
        a, b = F[k, (j + 1) % 3], F[k, (j + 2) % 3]
        if tags[a] != 2:  # the wall's faces keep the core's rule
            continue
        p = np.asarray(film.object.project((0.5 * (X[a] + X[b]))[None]))[0]
        n = np.asarray(film.object.normal(p[None]))[0]
        x = X[F[k, j]]
        opp[k, j] = len(X) + len(ghosts)
        ghosts.append(x - 2.0 * ((x - p) @ n) * n)
    return ie.interpolation_excess(np.vstack([X, np.array(ghosts).reshape(-1, 3)]), F, opp)[0]


def row(name, cfg, film, truth, ghosts: bool) -> None:
    C = equilibria.native()
    rep = film.equilibrate(equilibria.solver_options(cfg))
    corr = C.consistency_correction(film)
    fixed, plain = C.corrected_forces(film, corr), film.forces()
    dA = rep.area - truth.area
    text = (f"{name:13s} {len(np.asarray(film.faces)):6d} {len(film.object_loop):5d} {dA:+10.2e} "
            f"{dA + corr.area:+10.2e} {plain.Fn[2] + plain.Fp[2] - truth.F_z:+10.2e} "
            f"{fixed.Fn[2] + fixed.Fp[2] - truth.F_z:+10.2e}")
    if ghosts:
        text += f" {dA - excess_with_ghosts(film):+10.2e}"
    print(text, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--z0", default="4.5,5.6")
    ap.add_argument("--edges", default="0.16,0.12,0.08,0.06")
    ap.add_argument("--ghosts", action="store_true", help="also the area with mirror ghosts on the contact loop")
    args = ap.parse_args()
    C = equilibria.native()
    for z0 in [float(z) for z in args.z0.split(",")]:
        truth = solve_axisymmetric(SphereMeridian(1.0, z0))
        print(f"\nz0 = {z0}: {'film':13s} {'faces':>6s} {'loop':>5s} {'area':>10s} {'corrected':>10s} "
              f"{'F_z':>10s} {'corrected':>10s}" + (f" {'ghosts':>10s}" if args.ghosts else ""))
        for edge in [float(e) for e in args.edges.split(",")]:
            cfg = sqfilm.Config(lam=2, edge=edge, z0=z0)
            obj = equilibria.make_object(cfg, cfg.initial_centre(), np.eye(3))
            spec = equilibria.film_spec(cfg, None, obj)
            direct = C.Film.make_attached(C.Cylinder(cfg.r_c, cfg.h), obj, spec.rest_height, spec.target_volume,
                                          equilibria.sizing(cfg))
            row(f"{edge:.3f} mesher", cfg, direct, truth, args.ghosts)
            continued, _ = equilibria.build_film(cfg, obj, True)
            row(f"{edge:.3f} contin.", cfg, continued, truth, args.ghosts)


if __name__ == "__main__":
    main()
