"""Where the discretisation error of the default mesh comes from: one number per cause.

    PYTHONPATH=python python bench/error_budget.py

Sphere on the tube's axis at z0 = 4.5 (exact answer: sqfilm.reference.axisymmetric) and the flat
lam = 10 cube at z0 = 4.0 (contact line on its rounded top edges), default mesh (edge 0.08,
edge_far 0.4, grading 0.267), 2 gamma = 1. Each cause is isolated on the same mesh:

* the P1 interpolation excess: the exact film sampled on our vertices (closest points of the
  exact meridian) has a discrete Lagrangian A_h - dp V_h above the exact one by the excess that
  interpolation_excess estimates; the consistency correction's force is its pose derivative,
  and what is left after subtracting it is the rest of the error;
* its volume part: V_h - V_t of the sampled film against -(dp / 48) sum_T |T| sum_e l_e^2, and
  the force change of a re-solve on the same mesh with V_h as the target;
* the tangential distribution of the contact vertices: moved along the loop by a random fraction
  of their spacing, projected back, re-solved without upkeep;
* the solver: a re-solve of the solution itself without upkeep, and of the sampled exact film;
* the contact-line force rule (cube): F_z by the chords' projections onto the object and by the
  chord-midpoint normals, both against virtual work -dA/dz0 on the same mesh.

docs/validation.md section 3.2 quotes the output.
"""

import numpy as np

import sqfilm
import sqfilm._core as C
from sqfilm import reference as ref
from sqfilm.core import equilibria
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric


def solved(cfg, centre):
    obj = equilibria.make_object(cfg, centre, np.eye(3))
    film, _ = equilibria.build_film(cfg, obj, attached=True)
    report = equilibria.solve(cfg, film)
    assert report.status == C.SolveStatus.converged, report.reason
    return film, report


def fixed_mesh(cfg, film):
    """Re-solve film in place on its own mesh (no upkeep); returns its F_z."""
    report = equilibria.solve(cfg.replace(grad_tol=1e-10), film, upkeep=False)
    assert report.status == C.SolveStatus.converged, report.reason
    f = film.forces()
    return report, f.Fn[2] + f.Fp[2]


def sphere_budget() -> None:
    cfg = sqfilm.Config(lam=2)
    truth = solve_axisymmetric(SphereMeridian(1.0, 4.5))
    film, report = solved(cfg, [0, 0, 4.5])
    f = film.forces()
    Fz = f.Fn[2] + f.Fp[2]
    err = Fz - truth.F_z
    print(f"sphere z0 = 4.5, default mesh: {film.n_faces} faces")
    print(f"  plain errors: area {report.area - truth.area:+.3e}, dp {film.dp - truth.dp:+.3e}, "
          f"Fn_z {f.Fn[2] - truth.Fn_z:+.3e}, F_z {err:+.3e}")

    # The exact film sampled on our vertices.
    X = film.vertices
    r = np.hypot(X[:, 0], X[:, 1])
    pr, pz, _, _, _ = truth.closest_points(r, X[:, 2])
    Xs = np.column_stack([pr * X[:, 0] / r, pr * X[:, 1] / r, pz])
    g = film.copy()
    g.set_vertices(np.ascontiguousarray(Xs))
    g.project_boundary()
    Xs = g.vertices
    area_h, vol_h, _, _ = g.evaluate()
    lagrangian_excess = (area_h - truth.area) - truth.dp * (vol_h - truth.volume_lower)
    opp = C.face_opposite_vertices(g.faces, g.n_vertices)
    estimate = C.interpolation_excess(Xs, g.faces, opp)[0]
    print(f"  exact film sampled on the mesh: A_h - dp V_h exceeds the exact by {lagrangian_excess:.4e}; "
          f"interpolation_excess {estimate:.4e} (ratio {estimate / lagrangian_excess:.3f})")
    c = C.consistency_correction(film)
    print(f"  P1 excess through the pose: -de/dz0 = {-c.force[2]:+.3e} of the F_z error {err:+.3e} "
          f"({-c.force[2] / err:.0%}); left after subtracting it {err + c.force[2]:+.2e}")

    F = g.faces
    tri = Xs[F]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    l2 = sum(np.sum((tri[:, (k + 1) % 3] - tri[:, k]) ** 2, axis=1) for k in range(3))
    predicted = -(truth.dp / 48.0) * np.sum(areas * l2)
    print(f"  volume part: V_h - V_t of the sampled film {vol_h - truth.volume_lower:+.3e}, "
          f"predicted -(dp/48) sum |T| sum l^2 = {predicted:+.3e}")
    shifted = C.Film.from_arrays(film.wall, film.object, film.vertices, film.faces, film.tags,
                                 film.target_volume + (vol_h - truth.volume_lower), film.sizing,
                                 film.object_below, film.dp)
    _, Fz_shift = fixed_mesh(cfg, shifted)
    base = film.copy()
    _, Fz_base = fixed_mesh(cfg, base)
    print(f"  re-solve with V_h as the target: F_z changes by {Fz_shift - Fz_base:+.3e} "
          f"({(Fz_shift - Fz_base) / err:.0%} of the error)")

    print(f"  solver: the solution re-solved without upkeep moves F_z by {Fz_base - Fz:+.1e}")
    _, Fz_from_exact = fixed_mesh(cfg, g)
    print(f"          the sampled exact film re-solved on the same mesh ends {Fz_from_exact - Fz_base:+.1e} "
          f"from our equilibrium")

    loop = film.object_loop
    rng = np.random.default_rng(3)
    for frac in (0.10, 0.25):
        X = film.vertices
        P = X[loop]
        t = 0.5 * (np.roll(P, -1, axis=0) - np.roll(P, 1, axis=0))
        X[loop] = P + frac * rng.uniform(-1.0, 1.0, len(loop))[:, None] * t
        h = film.copy()
        h.set_vertices(np.ascontiguousarray(X))
        h.project_boundary()
        _, Fz_moved = fixed_mesh(cfg, h)
        print(f"  contact vertices moved along the loop by up to {frac:.0%} of their spacing: F_z changes by "
              f"{Fz_moved - Fz_base:+.1e} ({abs(Fz_moved - Fz_base) / abs(err):.1%} of the error)")


def cube_force_rule() -> None:
    cfg = sqfilm.Config(lam=10)
    centre = [0.0, 0.0, 4.0]
    vw = sqfilm.virtual_work(cfg, centre=centre, R=np.eye(3), attached=True)
    film, _ = solved(cfg, centre)
    f = film.forces()
    loop = film.vertices[film.object_loop]
    Fn_mid, _ = ref.network_force_midpoint(cfg.lam, cfg.r_s, np.asarray(centre), np.eye(3), loop)
    projected = f.Fn[2] + f.Fp[2]
    midpoint = Fn_mid[2] + f.Fp[2]
    print(f"cube lam = 10, z0 = 4.0, default mesh ({film.n_faces} faces): F_z by virtual work {vw.force[2]:.5f}; "
          f"chords' projections {projected:.5f} ({projected - vw.force[2]:+.1e}), chord midpoints "
          f"{midpoint:.5f} ({midpoint - vw.force[2]:+.1e})")


if __name__ == "__main__":
    sphere_budget()
    cube_force_rule()
