"""Prescribed motion through the film: attach, slide, detach, for shapes, orientations
and off-centre positions; mesh validity at every pose; area continuity by virtual work along the
path; warm films against from-scratch equilibria; the HDF5 record of a probe."""

import math

import numpy as np
import pytest

import sqfilm
from sqfilm.core import equilibria
from sqfilm.core.config import ACCURATE_MESH
from sqfilm.core.native import native
from sqfilm.io.h5io import load
from sqfilm.engine.probe import descent_poses, probe
from sqfilm.engine.tracker import FilmState, FilmTracker

MIN_ANGLE_DEG = 15.0  # the stated bound on every triangle angle, at every pose

DESCENTS = {
    "sphere": dict(lam=2),
    "lam4": dict(lam=4),
    "lam10": dict(lam=10),
    "lam20": dict(lam=20),
    "diagonal": dict(lam=10, phi0=math.pi / 4),
    "rotated": dict(lam=10, phi0=math.pi / 4, theta0=-math.atan(1 / math.sqrt(2))),
    "tilted": dict(lam=10, phi0=0.2 * math.pi, theta0=0.3 * math.pi),
    "sphere_x1": dict(lam=2, x0=1.0),
    "sphere_x2": dict(lam=2, x0=2.0),
    "lam10_x1": dict(lam=10, x0=1.0),
    "lam10_x2": dict(lam=10, x0=2.0),
}


def start_height(cfg):
    """6.2 (the default start), or higher where the object reaches further below its centre
    (diagonal, rotated, tilted cubes): the path must start with the object clear of the film."""
    obj = equilibria.make_object(cfg, [cfg.x0, cfg.y0, 6.2], cfg.initial_rotation())
    return max(6.2, cfg.flat_height_above + (6.2 - obj.z_min()) + 2 * cfg.d_c)


def _descend(cfg, dz=0.01, check_every=1, z_to=2.5):
    tracker = FilmTracker(cfg)
    rows, events, min_angle = [], [], 180.0
    for k, (c, R) in enumerate(descent_poses(cfg, start_height(cfg), z_to, dz)):
        res = tracker.step(c, R)
        assert res.converged, f"pose {k} (z0 = {c[2]:.3f}): {res.reason}"
        film = tracker.film
        film.validate(1e-12)  # manifold, tags, boundary vertices on their surfaces to 1e-12
        min_angle = min(min_angle, film.quality().min_angle_deg)
        if k % check_every == 0 or res.event:
            assert not film.self_intersects(), f"pose {k}: the film intersects itself"
        if res.event:
            events.append((res.event, k))
        rows.append((c[2], res.area, res.forces.force[2], res.attached))
    return tracker, np.array(rows), events, min_angle


@pytest.mark.parametrize("name", list(DESCENTS))
def test_descent_attaches_once_detaches_once_and_ends_flat(name):
    """z0 = 6.2 (higher for the tipped cubes, see start_height) -> 2.5 in steps of 0.01: every pose
    converges and passes the validity check (connectivity, boundary on its surfaces to 1e-12, no
    self-intersection (CGAL)), the minimum angle stays above 15 degrees, exactly one attach then one detach, and the film after
    detachment is flat at h/2 + V_obj/(2 pi r_c^2) within 1e-5."""
    cfg = sqfilm.Config(**DESCENTS[name])
    tracker, rows, events, min_angle = _descend(cfg)
    print(f"{name}: events {events}, min angle {min_angle:.1f}")
    assert [e for e, _ in events] == ["attach", "detach"]
    assert min_angle > MIN_ANGLE_DEG
    z = tracker.film.vertices[:, 2]
    assert np.abs(z - cfg.flat_height_below).max() < 1e-5


def test_fine_steps_give_the_same_events():
    """The sphere with dz = 0.002: one attach, one detach, within 0.01 of the dz = 0.01 heights
    (6.00 and 3.42), and the final film flat."""
    cfg = sqfilm.Config(lam=2)
    tracker, rows, events, _ = _descend(cfg, dz=0.002, check_every=100)
    heights = {e: rows[k, 0] for e, k in events}
    print("dz = 0.002 events", events, heights)
    assert [e for e, _ in events] == ["attach", "detach"]
    assert abs(heights["attach"] - 6.00) <= 0.01 and abs(heights["detach"] - 3.42) <= 0.01
    assert np.abs(tracker.film.vertices[:, 2] - cfg.flat_height_below).max() < 1e-5


def test_area_is_continuous_along_the_path_by_virtual_work():
    """Between events, the film area changes as the virtual-work law says: A(z_k+1) - A(z_k) =
    -(z_k+1 - z_k) * mean(F_z) with F_z = Fn_z + Fp_z (trapezoid, error O(dz^3)); the remeshing
    along the way adds jumps of the discretisation's size only: below 2 % of a step's area change
    |F| dz (measured 2.5e-4 against |F| dz = 3.3e-2, under the 6e-4 area discretisation error at
    this edge; its rms halves with the edge: docs/validation.md section 6)."""
    cfg = sqfilm.Config(lam=2)
    _, rows, events, _ = _descend(cfg, check_every=1000)
    z, A, Fz, att = rows.T
    worst = 0.0
    for k in range(len(z) - 1):
        if not (att[k] and att[k + 1]):
            continue
        predicted = -(z[k + 1] - z[k]) * 0.5 * (Fz[k] + Fz[k + 1])
        worst = max(worst, abs(A[k + 1] - A[k] - predicted))
    scale = np.abs(Fz).max() * 0.01
    print(f"largest departure from the virtual-work law per step: {worst:.2e} (scale {scale:.2e})")
    assert worst < 0.02 * scale


def test_warm_started_films_match_from_scratch_equilibria():
    """Path independence: at sampled poses of the lam = 10 descent, the warm film's area equals a
    from-scratch equilibrium's (continuation from a piercing pose on a fresh mesh) to the
    discretisation difference between two meshes of the same edge: measured 9e-9 to 3e-8 at
    z0 = 5.8, 5.0, 4.2 and 2.2e-5 at 3.4, where the film is stretched over the top edges (bound
    1e-4); a film dragged onto another branch would differ by 1e-2 or more.

    On its own mesh the warm film is the minimum the solver returns to: jiggled along the normals
    by 0.1 of the local edge and re-solved without remeshing, it comes back to its area within
    1e-6 relative (measured 1e-9 to 3.1e-7).  Not to the solver's 1e-9: the solver moves vertices
    along normals only, so it returns to the same surface with a slightly different tangential
    distribution of vertices, whose discrete area differs at that level (docs/validation.md
    section 6)."""
    cfg = sqfilm.Config(lam=10)
    tracker = FilmTracker(cfg)
    samples = {5.8: None, 5.0: None, 4.2: None, 3.4: None}
    for c, R in descent_poses(cfg, 6.2, 3.4, 0.01):
        res = tracker.step(c, R)
        for zs in samples:
            if abs(c[2] - zs) < 1e-9:
                samples[zs] = res.area
                rep = tracker.film.copy().equilibrate(tracker.fixed_mesh_options(jiggle=0.1, seed=7))
                print(f"z0 = {zs}: jiggled and re-solved on the same mesh: {abs(rep.area - res.area) / res.area:.1e}")
                assert rep.converged and rep.area == pytest.approx(res.area, rel=1e-6)
    for zs, warm in samples.items():
        cold = sqfilm.equilibrium(cfg, centre=[0, 0, zs], attached=True).area
        print(f"z0 = {zs}: warm {warm:.8f}, from scratch {cold:.8f}")
        assert warm == pytest.approx(cold, rel=1e-4)


def test_a_solve_depends_only_on_its_input_film():
    """A lam = 10 film carries a cone-volume reference from one evaluation to the next
    (docs/validation.md section 9); every solve and every new pose start a new one, so the
    film and a copy rebuilt from its arrays (as a resumed run rebuilds it from its checkpoint)
    re-solve to the same vertices: at the same pose (from the same jiggle) and at the next pose,
    each from the same pair of starting films, to 1e-14 (measured 9e-16: the rebuilt mesh's
    halfedge order; without the reset at the start of a solve the same-pose solves differ by
    1.3e-13).  (Chaining the two solves is not compared: the round-off of the first can
    move the second's last Newton step, which is only converged to the solver's tolerance.)"""
    cfg = sqfilm.Config(lam=10)
    tracker = FilmTracker(cfg)
    for c, R in descent_poses(cfg, 6.2, 5.0, 0.02):
        tracker.step(c, R)
    C = equilibria.native()
    jiggled = tracker.solver_options(warm=True)
    jiggled.jiggle, jiggled.seed = 0.05, 3

    def same_pose(f):
        return f.equilibrate(jiggled)

    def next_pose(f):
        f.set_object_pose(np.array([0.0, 0.0, 4.99]), np.eye(3))
        return f.equilibrate(tracker.solver_options(warm=True))

    for solve in (same_pose, next_pose):
        film = tracker.film.copy()  # carries the reference of the tracker's last evaluation
        rebuilt = C.Film.from_arrays(film.wall, film.object, film.vertices, film.faces, np.asarray(film.tags),
                                     film.target_volume, film.sizing, film.object_below, film.dp)
        reports = [solve(f) for f in (film, rebuilt)]
        assert all(r.converged for r in reports) and reports[0].iterations == reports[1].iterations
        assert np.asarray(film.vertices).shape == np.asarray(rebuilt.vertices).shape
        assert np.abs(np.asarray(film.vertices) - np.asarray(rebuilt.vertices)).max() < 1e-14, solve.__name__
        assert film.area() == pytest.approx(rebuilt.area(), rel=1e-14)


def test_probe_writes_the_run_layout(tmp_path):
    """sqfilm.probe writes every pose to HDF5 (the run-file layout) with the attach event."""
    cfg = sqfilm.Config(lam=2, edge=0.16)
    out = tmp_path / "probe.h5"
    traj = probe(cfg, descent_poses(cfg, 6.1, 5.5, 0.05), out=out)
    data = load(out)
    assert data["status"] == traj.status.text == "completed"
    t = data["trajectory"]
    assert len(t["step"]) == len(traj.rows) == 13
    assert t["attached"].sum() > 0 and data["events"][0][0] == "attach"
    assert np.allclose(t["area"], [r["area"] for r in traj.rows])


def _tracker(cfg, set_options):
    """A FilmTracker whose solver options (its steps' and its attachment's) set_options changes in
    place."""

    class Tracker(FilmTracker):
        def solver_options(self, **kw):
            o = super().solver_options(**kw)
            set_options(o)
            return o

    return Tracker(cfg)


def _descent(cfg, second_order, z_from, z_to, dz=0.01):
    """Attached warm poses of a prescribed descent: (area, dp, Fn, Fp, Newton iterations) each,
    with or without the predictor's path term."""
    tracker = _tracker(cfg, lambda o: setattr(o.predictor, "second_order", second_order))
    rows = []
    for c, R in descent_poses(cfg, z_from, z_to, dz):
        r = tracker.step(c, R)
        if r.attached and r.event is None:
            rows.append((r.area, r.dp, *r.forces.Fn, *r.forces.Fp, r.iterations))
    return tracker, np.array(rows)


def test_the_path_term_changes_the_work_not_the_equilibria():
    """The predictor's second-order path term (the last pose's correction, rescaled to this move)
    changes only where Newton starts. Along the lam = 10 descent at the default edge, dz = 0.01,
    every attached pose's area, dp and network and pressure forces agree with those of the
    first-order predictor alone to the solver's tolerance: both stop at a curvature residual
    below 1e-7 of the same discrete equilibrium, so the films differ by ~1e-8 (measured: area
    2.9e-9, forces 9.8e-8); bounds 1e-7 on the area (2e-9 of it) and 5e-7 on the forces (2e-7 of
    |F|). The Newton iterations per pose drop from 1.41 to 1.03 on this stretch; asserted: by at
    least 0.2."""
    cfg = sqfilm.Config(lam=10)
    _, with_term = _descent(cfg, True, 6.2, 4.9)
    _, without = _descent(cfg, False, 6.2, 4.9)
    assert with_term.shape == without.shape and len(with_term) > 80
    assert np.abs(with_term[:, 0] - without[:, 0]).max() <= 1e-7
    assert np.abs(with_term[:, 2:8] - without[:, 2:8]).max() <= 5e-7
    assert np.abs(with_term[:, 1] - without[:, 1]).max() <= 5e-7
    assert with_term[:, 8].mean() <= without[:, 8].mean() - 0.2


def test_the_path_term_follows_the_mesh():
    """The path term is one correction per vertex of the film's mesh: a copy of the film carries
    it, a film rebuilt from its arrays takes it back (as a resumed run does), a term of another
    length is refused, and a remeshing carries it onto the new mesh: a vertex keeps its row and a
    new vertex gets its neighbours' mean, so every new row lies within the range of the old rows
    (the term is a smooth field; remeshing moves where it is sampled)."""
    cfg = sqfilm.Config(lam=10)
    tracker, _ = _descent(cfg, True, 6.2, 5.5)
    film = tracker.film
    term = film.path_term
    assert term is not None and np.asarray(term[0]).shape == (film.n_vertices, 3)
    assert np.array_equal(np.asarray(film.copy().path_term[0]), np.asarray(term[0]))
    C = equilibria.native()
    args = (film.wall, film.object, film.vertices, film.faces, np.asarray(film.tags), film.target_volume,
            film.sizing, film.object_below, film.dp, film.cone_reference)
    rebuilt = C.Film.from_arrays(*args, term)
    assert np.array_equal(np.asarray(rebuilt.path_term[0]), np.asarray(term[0]))
    with pytest.raises(RuntimeError, match="one row per vertex"):
        C.Film.from_arrays(*args, (np.asarray(term[0])[:-1], *term[1:]))
    # A finer sizing: the upkeep splits (and does not collapse) before the prediction.
    finer = film.copy()
    s = finer.sizing
    s.edge_near, s.edge_far = 0.5 * s.edge_near, 0.5 * s.edge_far
    finer.sizing = s
    upkept = finer.copy()
    upkept.upkeep(tracker.solver_options(warm=True).upkeep_options)
    carried = np.asarray(upkept.path_term[0])
    old = np.asarray(term[0])
    n = film.n_vertices
    assert upkept.n_vertices > n and carried.shape == (upkept.n_vertices, 3)
    assert np.array_equal(carried[:n], old)  # splits append vertices: the old ones keep their rows
    assert np.all(carried[n:] >= old.min(axis=0)) and np.all(carried[n:] <= old.max(axis=0))
    # A pose that remeshes passes on the term it was given, on the new mesh.
    c = np.array(film.object.centre) - np.array([0.0, 0.0, 0.01])
    rep = finer.equilibrate_at(c, np.asarray(film.object.R), tracker.solver_options(warm=True))
    assert rep.converged and rep.upkeeps > 0 and finer.n_vertices > film.n_vertices
    assert np.asarray(finer.path_term[0]).shape == (finer.n_vertices, 3)


def test_a_rebuilt_linearisation_predicts_the_same_pose():
    """The warm predictor solves with the factorisation the last pose ended with
    (Film.linearisation: where it was made). A film rebuilt from its arrays, as a resumed run's
    is, no longer has that factorisation at hand and rebuilds it from the saved point, at the cost
    of one factorisation (counted as a Newton iteration). The next pose is then the same as the
    original film's: the same Hessian assembled at the same point (measured: area, forces and
    vertices equal to the last bit; bound 1e-10, allowing for round-off through the cone-volume
    reference, which the next pose rebases before the rebuild, and far below the solver's own
    tolerance, ~1e-8 on the forces)."""
    cfg = sqfilm.Config(lam=10)
    tracker, _ = _descent(cfg, True, 6.2, 4.5)
    film = tracker.film
    lin = film.linearisation
    assert lin is not None and np.asarray(lin[0]).shape == (film.n_vertices, 3) and lin[2] >= 0
    C = equilibria.native()
    rebuilt = C.Film.from_arrays(film.wall, film.object, film.vertices, film.faces, np.asarray(film.tags),
                                 film.target_volume, film.sizing, film.object_below, film.dp, film.cone_reference,
                                 film.path_term, lin)
    with pytest.raises(RuntimeError, match="one row per vertex"):
        C.Film.from_arrays(film.wall, film.object, film.vertices, film.faces, np.asarray(film.tags),
                           film.target_volume, film.sizing, film.object_below, film.dp, film.cone_reference,
                           film.path_term, (np.asarray(lin[0])[:-1], lin[1], lin[2]))
    c = np.array(film.object.centre) - np.array([0.0, 0.0, 0.01])
    R = np.asarray(film.object.R)
    o = tracker.solver_options(warm=True)
    a = film.equilibrate_at(c, R, o)  # the factorisation is still held: no new one to predict
    b = rebuilt.equilibrate_at(c, R, o)
    assert a.converged and b.converged and a.upkeeps == b.upkeeps == 0
    assert b.factorisations == a.factorisations + 1 and b.iterations == a.iterations + 1
    assert abs(a.area - b.area) <= 1e-10
    fa, fb = film.forces(), rebuilt.forces()
    assert np.abs(np.asarray(fa.Fn) - np.asarray(fb.Fn)).max() <= 1e-10
    assert np.abs(np.asarray(fa.Fp) - np.asarray(fb.Fp)).max() <= 1e-10


def test_remeshing_the_prediction_saves_a_factorisation():
    """A warm pose whose move makes the mesh ask for upkeep (the contact loop sliding over the
    first ring) is remeshed at its prediction, before the corrector factorises
    (UpkeepPolicy.on_prediction), instead of after converging on the old mesh. The prediction is
    within ~1e-6 r_s of the equilibrium, so both remeshings make the same mesh and end at the
    same discrete equilibrium (measured: area and F_z within 2e-12; bounds 1e-9, the solver's
    own tolerance on the forces being ~1e-8), with one factorisation and one Newton iteration
    fewer. The sphere at edge 0.04, stepped down by 0.005 from z0 = 4.5: the first such pose
    comes within 10 steps."""
    cfg = sqfilm.Config(lam=2, edge=0.04, z0=4.5)
    film, _ = equilibria.build_film(cfg, equilibria.make_object(cfg, cfg.initial_centre(), np.eye(3)), True)
    assert equilibria.solve(cfg, film).converged
    seen = 0
    for _ in range(40):
        c = np.array(film.object.centre) - np.array([0.0, 0.0, 0.005])
        on, off = film.copy(), film.copy()
        o_on, o_off = equilibria.solver_options(cfg), equilibria.solver_options(cfg)
        o_off.upkeep_policy.on_prediction = False
        r_on, r_off = on.equilibrate_at(c, np.eye(3), o_on), off.equilibrate_at(c, np.eye(3), o_off)
        assert r_on.converged and r_off.converged
        assert r_on.upkeeps == r_off.upkeeps
        if r_on.upkeeps:
            seen += 1
            assert on.n_vertices == off.n_vertices and np.array_equal(on.faces, off.faces)
            assert abs(r_on.area - r_off.area) <= 1e-9
            assert np.abs(np.asarray(on.forces().Fn) - np.asarray(off.forces().Fn)).max() <= 1e-9
            assert r_on.factorisations == r_off.factorisations - 1
            assert r_on.iterations == r_off.iterations - 1
        film = on
    assert seen >= 3


def test_a_tracker_subclass_options_reach_the_continuation_that_attaches_the_film():
    """FilmTracker.solver_options is where every solve of a tracker takes its options from, the
    continuation that attaches the film included. The λ = 10 descent attaches at z0 = 5.97, whose
    continuation takes 33 Newton iterations; a subclass that caps the solver at 3
    (SolverOptions.max_iterations) gets no attached film there: the step says it did not
    converge and why, and records no attachment. With the tracker's own options the same pose
    attaches."""
    cfg = sqfilm.Config(lam=10)

    def first_contact(set_options):
        tracker = _tracker(cfg, set_options)
        for c, R in descent_poses(cfg, 6.2, 5.0, 0.01):
            r = tracker.step(c, R)
            if r.event == "attach" or not r.converged:
                return c[2], r, tracker.state
        raise AssertionError("the descent never reached the film")

    z_default, r_default, _ = first_contact(lambda o: None)
    z_capped, r_capped, state = first_contact(lambda o: setattr(o, "max_iterations", 3))
    assert r_default.converged and r_default.event == "attach" and r_default.iterations > 3
    assert z_capped == z_default
    assert not r_capped.converged and r_capped.event is None and not r_capped.attached
    assert "iteration cap" in r_capped.reason and state is FilmState.ABOVE


# The corrected runs' mesh of docs/validation.md section 3.9 (the accurate preset's): graded fast
# away from the object and refined where the film turns.
REFINED_MESH = ACCURATE_MESH


def _refined_descent(set_options):
    """The λ = 10 descent z0 6.2 -> 3.0 in steps of 0.01 on the refined mesh, with the tracker's
    solver options (its steps' and its attachment's) changed by set_options: Newton iterations
    per attached pose, the smallest angle after convergence, and F_z at each attached pose."""
    cfg = sqfilm.Config(lam=10, **REFINED_MESH)
    tracker, iterations, min_angle, Fz = _tracker(cfg, set_options), 0, 180.0, []
    for c, R in descent_poses(cfg, 6.2, 3.0, 0.01):
        r = tracker.step(c, R)
        assert r.converged, f"z0 = {c[2]:.3f}: {r.reason}"
        if r.attached and r.event is None:
            iterations += r.iterations
            Fz.append(r.forces.force[2])
            min_angle = min(min_angle, tracker.film.quality().min_angle_deg)
    return iterations / len(Fz), min_angle, np.array(Fz)


def test_a_needle_on_the_contact_line_is_collapsed_not_asked_about_at_every_pose():
    """On the refined mesh the λ = 10 descent leaves tall triangles on contact-line chords shorter
    than the rest: an apex angle below the solver's 20° bound (UpkeepPolicy.min_angle_deg) with
    every edge within its split and collapse lengths, which no split removes. Without the needle
    collapse (needle_angle_deg = 0) the upkeep cannot lift it, so the mesh keeps asking and the
    poses pay upkeeps and their extra Newton steps; measured (297 attached poses): smallest angle
    16.8°, 2.53 Newton iterations per attached pose. With it (the default, the same 20°): 20.02°
    and 1.75. Bounds, between the two: the smallest angle at least 19° with it (a needle made by
    a pose's own collapses is left to the next upkeep) and below 18° without; the iterations at
    most 0.9 times those without (0.69 measured). Two descents, ~5 s.
    """

    def needle(angle):
        return lambda o: setattr(o.upkeep_options, "needle_angle_deg", angle)

    assert native().UpkeepOptions().needle_angle_deg == 20.0
    it_on, angle_on, _ = _refined_descent(needle(20.0))
    it_off, angle_off, _ = _refined_descent(needle(0.0))
    assert angle_on >= 19.0 and angle_off < 18.0, (angle_on, angle_off)
    assert it_on <= 0.9 * it_off, (it_on, it_off)


def test_a_remeshed_film_does_not_ask_again_for_its_curvature_targets_at_once():
    """Where the curvature sets the target edge, the mesh asks for upkeep at 1.3 times the length
    it asks at elsewhere (UpkeepPolicy.curvature_slack): the curvature estimate (the turn between
    neighbouring faces over their spacing, the largest over a vertex's edges) moves by 10-20 % as
    the solve after an upkeep settles the new triangles, and asked at the split length of it a
    remeshed film asks again at once, for another edge, up to four times in one pose. On the
    refined mesh's descent (297 attached poses) that costs 2.12 Newton iterations per attached pose
    against 1.75 with the slack; bound: at most 0.9 times (0.82 measured). The two descents'
    films are the same until the first such request and differ after it only by where they were
    remeshed: F_z within 4.4e-4 of max |F_z| (measured), bound 1e-3, half the plain film's
    difference from the next finer edge (2.1e-3, docs/validation.md section 3.7). Two descents,
    ~5 s."""

    def slack(value):
        return lambda o: setattr(o.upkeep_policy, "curvature_slack", value)

    assert native().SolverOptions().upkeep_policy.curvature_slack == 1.3
    it_on, _, Fz_on = _refined_descent(slack(1.3))
    it_off, _, Fz_off = _refined_descent(slack(1.0))
    assert it_on <= 0.9 * it_off, (it_on, it_off)
    assert Fz_on.shape == Fz_off.shape
    assert np.abs(Fz_on - Fz_off).max() <= 1e-3 * np.abs(Fz_off).max()
