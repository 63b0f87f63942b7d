"""The piecewise-linear film's leading error (interpolation_excess) and the a posteriori
consistency correction built on it (sqfilm.core.equilibria.corrected_state, C++ consistency.hpp).

Kernel: C++ against the numpy twin on random and hand-made meshes; against an independent
quadrature for a shallow quadratic; against the closed-form sphere.  Correction: against the
exact axisymmetric film, against virtual work from fully re-solved films, and by convergence for
the off-centre sphere.
"""
import math

import numpy as np
import pytest

import sqfilm
from sqfilm import _core as C
from sqfilm import reference as ref
from sqfilm.reference import interpolation_error as ie
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric


def _grid(n, h, jitter, seed):
    """Equilateral grid of (n+1)^2 points, spacing h, jittered by jitter*h, and its triangles."""
    rng = np.random.default_rng(seed)
    P, idx = [], {}
    for j in range(n + 1):
        for i in range(n + 1):
            idx[i, j] = len(P)
            P.append((i * h + 0.5 * j * h, j * h * math.sqrt(3) / 2))
    P = np.array(P) + jitter * h * rng.uniform(-1, 1, (len(P), 2))
    F = []
    for j in range(n):
        for i in range(n):
            F.append((idx[i, j], idx[i + 1, j], idx[i, j + 1]))
            F.append((idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]))
    return P - P.mean(axis=0), np.array(F, dtype=np.int32)


def _sphere_mesh(n):
    X, F = ref.triangulate_superquadric(2, 1.0, np.zeros(3), np.eye(3), n)
    return np.ascontiguousarray(X), np.ascontiguousarray(F, dtype=np.int32)


# ------------------------------------------------------------------------------- the kernel
@pytest.mark.parametrize("seed", [1, 2])
def test_opposite_vertices_and_excess_match_the_twin(seed):
    """Random meshes (a perturbed disk with random heights; a jittered grid on a bumpy surface)
    and a hand-made one (the closed cube-sphere): same opposite table, and the excess per face
    equal to 1e-12 relative (the same maths in different code: closed-form Cramer and barycentric
    gradients in C++, numpy solve and inverse in the twin)."""
    rng = np.random.default_rng(seed)
    X, F, _ = ref.perturbed_disk_mesh(4.0, seed, n_rings=6, dz=0.2, dr=0.03, dang=0.02)
    P, G = _grid(12, 0.1, 0.2, seed)
    bump = np.c_[P, 0.3 * np.sin(2 * P[:, 0]) * np.cos(3 * P[:, 1]) + 0.01 * rng.standard_normal(len(P))]
    for X, F in ((np.ascontiguousarray(X), np.ascontiguousarray(F, dtype=np.int32)), (bump, G), _sphere_mesh(5)):
        opp = C.face_opposite_vertices(F, len(X))
        assert np.array_equal(opp, ie.face_opposite_vertices(F))
        total, per = C.interpolation_excess(X, F, opp)
        t_total, t_per = ie.interpolation_excess(X, F, opp)
        assert np.abs(per - t_per).max() <= 1e-12 * np.abs(t_per).max()
        assert abs(total - t_total) <= 1e-12 * t_total
        # boundary faces contribute nothing; interior faces of a curved mesh something
        assert np.all(per[(opp < 0).any(axis=1)] == 0) and np.all(per[(opp >= 0).all(axis=1)] >= 0)


@pytest.mark.parametrize("K", [[[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, -1.0]], [[0.3, 0.8], [0.8, -0.5]]])
def test_excess_of_a_shallow_quadratic_is_the_planar_integral(K):
    """On z = eps q(x, y), q = 1/2 x^T K x, the 6-point fit recovers q exactly up to the tilt of
    each face (relative O(eps^2)), so each interior face's excess / eps^2 equals
    1/2 int_T |grad(q - Iq)|^2 over the face's projection, computed by an independent midpoint
    rule (error ~1/n^2 = 2.5e-4): 1e-3 relative, sphere, saddle and a rotated indefinite K."""
    K = np.array(K)
    P, F = _grid(6, 0.2, 0.15, 3)
    eps = 1e-3
    X = np.c_[P, eps * 0.5 * np.einsum("ij,jk,ik->i", P, K, P)]
    opp = C.face_opposite_vertices(F, len(X))
    _, per = C.interpolation_excess(X, F, opp)
    interior = np.nonzero((opp >= 0).all(axis=1))[0]
    assert len(interior) > 20
    for k in interior:
        exact = ie.quadratic_excess_exact(P[F[k]], K)
        assert per[k] / eps ** 2 == pytest.approx(exact, rel=1e-3)


def test_excess_is_the_lagrangian_error_of_the_inscribed_sphere():
    """Closed cube-sphere meshes inscribed in the unit sphere: the Lagrangian error
    (A_h - 4 pi) - mu (V_h - 4 pi / 3) with mu = dA/dV = 2 (closed forms) equals the excess to
    leading order: the ratio tends to 1 at second order (measured 1.114, 1.029, 1.007 for
    n = 6, 12, 24)."""
    ratios = []
    for n in (6, 12, 24):
        X, F = _sphere_mesh(n)
        a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
        A = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
        V = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
        lagrangian = (A - 4 * math.pi) - 2 * (V - 4 * math.pi / 3)
        ratios.append(C.interpolation_excess(X, F, C.face_opposite_vertices(F, len(X)))[0] / lagrangian)
    assert abs(ratios[-1] - 1) < 0.01
    assert abs(ratios[0] - 1) / abs(ratios[1] - 1) > 3.5 and abs(ratios[1] - 1) / abs(ratios[2] - 1) > 3.5


def test_an_ill_conditioned_fit_is_faded_out_not_amplified():
    """A face and the three vertices opposite its edges, from the curvature-refined film of a
    tilted cube's rounded edge (coordinates rounded to 1e-5), where the quadratic through the six
    points is nearly undetermined: rho = |det A| / (product of A's row sums) = 7e-4, against a
    median of 0.15 over equilibrated films. The fit amplifies the heights' departure from a
    quadratic as 1/rho: unfaded, the face's excess per unit area is 8.9, 2.6e4 times its film's
    median (3.4e-4), and that one face made the film's force correction 6 times the force. The
    kernel fades such a term out (weight 1 / (1 + (0.02/rho)^8)). Moving one opposite vertex by up
    to 0.0085 (0.17-0.28 of the face's edges) each way through the configuration (121 points),
    the unfaded term peaks at 305 per unit area; the faded one stays below 1e-2 (measured 6.7e-3:
    the fade lets through what a fit at rho ~ 0.02 still amplifies, ~20 times the median), is
    below 1e-9 of the unfaded one at the pose itself, changes between neighbouring points by at
    most a fifth of its peak (smooth: a cut would jump by the whole term), and C++ equals the twin
    to 1e-12 relative (2.3e-13 measured)."""
    P = np.array([[0.0064, 0.01947, -0.003], [-0.0197, 0.00591, -0.00973], [0.0133, -0.02538, 0.01273],
                  [-0.06015, -0.01775, -0.01679], [0.03844, 0.04003, 0.00475], [-0.01787, 0.04964, -0.02286]])
    F = np.array([(0, 1, 2), (2, 1, 3), (0, 2, 4), (1, 0, 5)], dtype=np.int32)
    opp = C.face_opposite_vertices(F, len(P))
    assert np.array_equal(opp[0], [3, 4, 5]) and (opp[1:] < 0).any(axis=1).all()
    area = 0.5 * np.linalg.norm(np.cross(P[1] - P[0], P[2] - P[0]))
    _, faded = C.interpolation_excess(P, F, opp)
    _, unfaded = ie.interpolation_excess(P, F, opp, fade=0.0)
    assert unfaded[0] / area > 1.0 and faded[0] <= 1e-9 * unfaded[0]
    peak_faded = peak_unfaded = 0.0
    faded_along = []
    for s in np.linspace(-0.006, 0.006, 121):
        Q = P.copy()
        Q[3] += s * np.array([1.0, 1.0, 0.0])
        _, per = C.interpolation_excess(Q, F, opp)
        _, twin = ie.interpolation_excess(Q, F, opp)
        assert abs(per[0] - twin[0]) <= 1e-12 * abs(twin[0])
        peak_faded = max(peak_faded, per[0] / area)
        faded_along.append(per[0] / area)
        peak_unfaded = max(peak_unfaded, ie.interpolation_excess(Q, F, opp, fade=0.0)[1][0] / area)
    assert peak_unfaded > 100.0 and peak_faded < 1e-2
    assert np.abs(np.diff(faded_along)).max() <= 0.2 * peak_faded


def test_opposite_vertices_rejects_bad_indices():
    with pytest.raises(RuntimeError, match="out of range"):
        C.face_opposite_vertices(np.array([[0, 1, 5]], dtype=np.int32), 3)


# ------------------------------------------------------------------------------- the correction
def _sphere(edge, z0=4.5, correction=True, **kw):
    cfg = sqfilm.Config(lam=2, edge=edge, correction=correction, **kw)
    return sqfilm.equilibrium(cfg, centre=[0, 0, z0])


@pytest.mark.parametrize("z0", [4.5, 5.6])
def test_correction_against_the_exact_axisymmetric_film(z0):
    """Centred sphere at edge 0.08 (default sizing, ~1.9k faces): against the exact film, the
    corrected area, dp and F_z = Fn_z + Fp_z err by at most 1/10 of the plain film's errors
    (measured 1/25 to 1/130) and by at most 5e-5, 3e-6 and 2e-4 in absolute terms (measured
    <= 2.6e-5, 1.8e-6, 1.5e-4, all at z0 = 5.6)."""
    truth = solve_axisymmetric(SphereMeridian(1.0, z0))
    plain, corr = _sphere(0.08, z0, correction=False), _sphere(0.08, z0)
    assert plain.correction is None and corr.correction is not None
    for name, exact, bound in (("area", truth.area, 5e-5), ("dp", truth.dp, 3e-6)):
        e_plain, e_corr = getattr(plain, name) - exact, getattr(corr, name) - exact
        print(f"z0 = {z0} {name}: plain {e_plain:+.2e}, corrected {e_corr:+.2e}")
        assert abs(e_corr) <= min(bound, abs(e_plain) / 10)
    e_plain = plain.Fn[2] + plain.Fp[2] - truth.F_z
    e_corr = corr.Fn[2] + corr.Fp[2] - truth.F_z
    print(f"z0 = {z0} F_z: plain {e_plain:+.2e}, corrected {e_corr:+.2e}")
    assert abs(e_corr) <= min(2e-4, abs(e_plain) / 10)
    # the correction is the plain film plus the amounts it reports
    assert corr.area == pytest.approx(plain.area + corr.correction["area"], abs=1e-12)


def test_corrected_network_force_reaches_2e_4_with_few_faces():
    """Sphere at z0 = 4.5: the corrected |Fn_z error| against the exact film is <= 2e-4 already at
    edge 0.12 (about 1,000 faces; measured -1.2e-4 at 1,000 faces);
    the plain film's error at 9,615 faces (edge 0.04, edge_far 0.16) is 6.7e-4, and it needs about
    20,000 faces for 2e-4 (docs/validation.md section 3.3)."""
    truth = solve_axisymmetric(SphereMeridian(1.0, 4.5))
    res = _sphere(0.12)
    print(f"edge 0.12: {res.n_faces} faces, Fn_z error {res.Fn[2] - truth.Fn_z:+.2e}")
    assert res.n_faces <= 10000 and abs(res.Fn[2] - truth.Fn_z) <= 2e-4


def test_correction_of_forces_and_torques_is_the_virtual_work_of_the_excess():
    """The correction's force and torque come from linear responses of the equilibrium (one
    Newton step per rigid motion); virtual work differentiates the excess of fully re-solved
    films instead (sqfilm.virtual_work with and without the correction: the difference of the
    two estimates is -d(-excess)/dpose, the difference of the two direct values is the
    correction).  Off-centre sphere (x0 = 1) and tilted cube (phi0 = 0.2 pi) at z0 = 4.5, edge
    0.16: the two agree to 5 % of the largest correction component plus 1e-6 (measured 1 %)."""
    for kw, centre in ((dict(lam=2), [1.0, 0.0, 4.5]), (dict(lam=10, phi0=0.2 * math.pi), [0.0, 0.0, 4.5])):
        vw = {c: sqfilm.virtual_work(sqfilm.Config(edge=0.16, correction=c, **kw), centre=centre, attached=True)
              for c in (False, True)}
        by_response = np.r_[vw[True].direct_force - vw[False].direct_force,
                            vw[True].direct_torque - vw[False].direct_torque]
        by_resolve = np.r_[vw[True].force - vw[False].force, vw[True].torque - vw[False].torque]
        scale = np.abs(by_resolve).max()
        print(kw, centre, "correction by response", np.round(by_response, 7), "by re-solves", np.round(by_resolve, 7))
        assert np.abs(by_response - by_resolve).max() <= 0.05 * scale + 1e-6


def test_off_centre_sphere_corrected_forces_converge_faster():
    """x0 = 1, z0 = 4.5 (no exact solution): the corrected F at edges 0.16 and 0.08 differ from
    the corrected F at 0.04 by at most 1/3 of what the plain ones differ from the plain F at 0.04
    (measured 1/4 for the small lateral force at edge 0.16, 1/10 to 1/25 otherwise)."""
    res = {(e, c): sqfilm.equilibrium(sqfilm.Config(lam=2, edge=e, correction=c), centre=[1.0, 0.0, 4.5])
           for e in (0.16, 0.08, 0.04) for c in (False, True)}
    for e in (0.16, 0.08):
        for k in (0, 2):
            dp = abs((res[e, False].Fn + res[e, False].Fp)[k] - (res[0.04, False].Fn + res[0.04, False].Fp)[k])
            dc = abs((res[e, True].Fn + res[e, True].Fp)[k] - (res[0.04, True].Fn + res[0.04, True].Fp)[k])
            print(f"edge {e} F[{k}]: plain {dp:.2e}, corrected {dc:.2e}")
            assert dc <= dp / 3


def test_a_correction_is_the_same_after_corrections_of_other_meshes():
    """The correction keeps the last mesh's opposite-vertex table (a fall corrects pose after pose
    on one connectivity): a film corrected, then a film of another mesh (another object and edge),
    then the first again gives the first film's correction to the last bit, and the second film's
    equals its own correction on a fresh thread's first call (no table left from another mesh).
    So does the first film rebuilt with each face's corners rotated: the same counts of vertices
    and faces, another face array (the case of an upkeep that only flips edges), whose correction
    is the first film's up to round-off (1e-9 of the largest component)."""
    import threading
    from sqfilm.core import equilibria

    def equilibrated(cfg, centre):
        film, _ = equilibria.build_film(cfg, equilibria.make_object(cfg, np.array(centre), np.eye(3)), True)
        assert equilibria.solve(cfg, film).converged
        return film

    film_a = equilibrated(sqfilm.Config(lam=10, edge=0.16), [0.0, 0.0, 4.2])
    film_b = equilibrated(sqfilm.Config(lam=2, edge=0.12), [0.5, 0.0, 4.5])
    assert film_a.n_faces != film_b.n_faces

    def values(c):
        return [*c.force, *c.torque, c.dp, c.excess]

    def on_a_new_thread(film):
        out = []
        thread = threading.Thread(target=lambda: out.append(values(C.consistency_correction(film))))
        thread.start()
        thread.join()
        return out[0]

    first = values(C.consistency_correction(film_a))
    other = values(C.consistency_correction(film_b))
    assert values(C.consistency_correction(film_a)) == first
    assert on_a_new_thread(film_b) == other
    cfg_a = sqfilm.Config(lam=10, edge=0.16)
    rotated = C.Film.from_arrays(C.Cylinder(cfg_a.r_c, cfg_a.h), film_a.object, film_a.vertices,
                                 np.ascontiguousarray(film_a.faces[:, [1, 2, 0]]), film_a.tags,
                                 film_a.target_volume, equilibria.sizing(cfg_a), film_a.object_below, film_a.dp,
                                 film_a.cone_reference)
    assert (rotated.n_vertices, rotated.n_faces) == (film_a.n_vertices, film_a.n_faces)
    assert not np.array_equal(rotated.faces, film_a.faces)
    turned = values(C.consistency_correction(rotated))
    assert turned == on_a_new_thread(rotated)
    assert np.abs(np.subtract(turned, first)).max() <= 1e-9 * np.abs(first).max()


def test_the_accurate_preset_corrects_and_says_so(capsys):
    """`sqfilm equilibrium --preset accurate` equilibrates on the preset's mesh (other faces than
    the default mesh's) and corrects: its JSON carries the amounts, its text shows area, dp and F
    of them on a line of their own, and the corrected force is the plain one on the same mesh plus
    the correction (to 1e-9: the same film, solved twice); the plain run has neither."""
    import json

    from sqfilm import cli
    base = ["equilibrium", "--lam", "2", "--edge", "0.16", "--z0", "4.5", "--attached"]
    assert cli.main([*base, "--preset", "accurate", "--json"]) == 0
    corrected = json.loads(capsys.readouterr().out)
    assert cli.main([*base, "--preset", "accurate", "--correction", "off", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert "correction" not in plain and corrected["n_faces"] == plain["n_faces"]
    total = np.add(corrected["Fn"], corrected["Fp"])
    assert np.abs(total - np.add(plain["Fn"], plain["Fp"]) - corrected["correction"]["force"]).max() <= 1e-9
    assert cli.main([*base, "--preset", "accurate"]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if x.strip().startswith("correction")]
    amounts = corrected["correction"]
    assert len(line) == 1 and f"area {amounts['area']:+.2e}, dp {amounts['dp']:+.2e}, F (" in line[0]
    assert ", ".join(f"{x:+.6f}" for x in amounts["force"]) in line[0]
    assert cli.main([*base, "--json"]) == 0
    default = json.loads(capsys.readouterr().out)
    assert "correction" not in default and default["n_faces"] != corrected["n_faces"]


def test_free_film_is_not_corrected():
    """The free film is flat: no correction (and nothing to correct)."""
    res = sqfilm.equilibrium(sqfilm.Config(lam=2, edge=0.16, correction=True), centre=[0, 0, 6.5])
    assert not res.attached and res.correction is None


def test_correction_does_not_depend_on_the_films_cone_volume_history():
    """The correction rebases the film's cone-volume reference at its loop and carries it into the
    perturbed films, whose strips are then as narrow as their moves; the reference's own value
    (which a film's history sets: a fan made poses ago and strips chained onto it) enters every
    response alike and drops out of the differences. The lam = 10 cube at z0 = 4.2 after a warm
    descent, corrected with the reference its descent left and again from a new fan at its loop:
    the same correction to 1e-7 of its force and pressure term (measured 1.3e-10 and 3e-9), and
    one Newton step per response against two moves it by under 1e-3 of itself (measured 3.4e-5
    here, 4.3e-4 at most along the whole descent)."""
    from sqfilm.engine.probe import descent_poses
    from sqfilm.engine.tracker import FilmTracker
    cfg = sqfilm.Config(lam=10)
    tr = FilmTracker(cfg)
    for c, R in descent_poses(cfg, 6.2, 4.2, 0.05):
        assert tr.step(c, R).converged
    film = tr.film
    kept = C.consistency_correction(film)
    film.reset_cone_reference()
    fresh = C.consistency_correction(film)
    two = C.consistency_correction(film, response_steps=2)
    scale = np.linalg.norm(fresh.force)
    assert scale > 1e-3
    assert np.linalg.norm(np.subtract(kept.force, fresh.force)) <= 1e-7 * scale
    assert abs(kept.dp - fresh.dp) <= 1e-7 * abs(fresh.dp)
    assert np.linalg.norm(np.subtract(two.force, fresh.force)) <= 1e-3 * scale
    # a response takes at least its one Newton step
    with pytest.raises(RuntimeError, match="response_steps must be >= 1"):
        C.consistency_correction(film, response_steps=0)


@pytest.mark.parametrize("z0", [3.5, 3.6])
def test_corrected_force_on_a_rounded_edge_needs_the_curvature_sizing(z0):
    """At z0 = 3.5 and 3.6 the flat lam = 10 cube holds the film on its rounded top edge, whose
    radius of curvature across the contact line (0.15 r_s at its tightest) is under two default
    edges: there the discrete force depends on how the mesh next to the contact line happens to
    lie (docs/validation.md section 3.9) and the correction, which leaves out the faces on the
    loop, overshoots. Refining where the film turns (curvature_angle 0.15) with a faster grading
    (0.2) and a coarser far field (0.5) puts the corrected F_z within 3e-4 of the corrected film
    at edge 0.04 (8.6k faces, itself within ~1.2e-4 of the same from a warm descent), with no more
    faces than the default mesh (measured -2.7e-4 / -1.3e-4 at 1633 / 1600 faces, where the
    default mesh's corrected force errs by -1.1e-3 / -1.4e-3 at 2187 / 2203 faces, and the faster
    grading and coarser far field without the curvature sizing by -1.2e-3 / -1.8e-3). From
    scratch the continuation reaches the pose on the mesh without the curvature sizing and one
    upkeep refines it there, as a warm pose's would."""
    ref = sqfilm.equilibrium(sqfilm.Config(lam=10, edge=0.04, correction=True), centre=[0, 0, z0], attached=True)
    F0 = (ref.Fn + ref.Fp)[2]
    default = sqfilm.equilibrium(sqfilm.Config(lam=10, correction=True), centre=[0, 0, z0], attached=True)
    coarser = sqfilm.equilibrium(sqfilm.Config(lam=10, correction=True, grading=0.2, edge_far=0.5),
                                 centre=[0, 0, z0], attached=True)
    refined = sqfilm.equilibrium(sqfilm.Config(lam=10, correction=True, grading=0.2, edge_far=0.5,
                                               curvature_angle=0.15), centre=[0, 0, z0], attached=True)
    err = {k: ((r.Fn + r.Fp)[2] - F0) / abs(F0)
           for k, r in (("default", default), ("coarser", coarser), ("refined", refined))}
    print(f"z0 = {z0}: corrected F_z error default {err['default']:+.2e} ({default.n_faces} faces), "
          f"faster grading alone {err['coarser']:+.2e} ({coarser.n_faces} faces), "
          f"curvature-refined {err['refined']:+.2e} ({refined.n_faces} faces)")
    assert abs(err["refined"]) <= 3e-4 and abs(err["refined"]) <= abs(err["default"]) / 3
    assert refined.n_faces <= default.n_faces
    # the curvature sizing is what does it: the same grading and far field without it err as the
    # default mesh does (measured -1.2e-3 and -1.8e-3)
    assert abs(err["coarser"]) > 3e-4
