"""Bamboo foams of several films: the volume bookkeeping of each film, films far apart that act as
one-film tubes, two films holding the object at once (virtual work), and the per-film record of a
run file, its resumption and the foam study's outcomes.

Runs at edge 0.2 (the coarsest mesh with clear answers, as in tests/test_fall_physics.py) or
coarser; the numbers quoted were measured at that edge.
"""

import math

import numpy as np
import pytest

import sqfilm
from sqfilm.core.equilibria import films_virtual_work
from sqfilm.core.foam import FILM_STATE_CODES, film_specs
from sqfilm.engine.fall import resume, simulate
from sqfilm.engine.foam import FoamTracker
from sqfilm.engine.probe import descent_poses, probe
from sqfilm.io.h5io import load, load_checkpoint

ABOVE, ATTACHED, BELOW = (FILM_STATE_CODES[k] for k in ("above", "attached", "below"))


# ---------------------------------------------------------------------- the films' volumes
@pytest.mark.parametrize("lam, r_c, h", [(2, 4.0, 10.0), (10, 4.0, 10.0), (6, 3.0, 8.0), (20, 5.5, 13.0)])
def test_one_film_is_the_papers_model_to_the_last_bit(lam, r_c, h):
    """For one film the foam's bubbles are the paper's: both hold ½ (π r_c² h − V_obj), the film
    rests at h/2 and is flat at h/2 ∓ V_obj/(2π r_c²); computed the same way to the last bit (so that
    the one-film path of the code gives exactly what it gave before foams)."""
    cfg = sqfilm.Config(lam=lam, r_c=r_c, h=h)
    (spec,) = cfg.film_specs
    V = cfg.object_volume
    assert spec.target_volume == 0.5 * (math.pi * r_c**2 * h - V)
    assert spec.rest_height == 0.5 * h
    assert spec.flat_above == h / 2.0 - V / (2.0 * math.pi * r_c**2)
    assert spec.flat_below == h / 2.0 + V / (2.0 * math.pi * r_c**2)


@pytest.mark.parametrize("films", [2, 3, 6])
def test_bubbles_fill_the_tube_and_flat_films_hold_their_gas(films):
    """N + 1 bubbles of equal gas fill the tube with the object: their gas sums to π r_c² h − V_obj.
    A flat film with the object above it has the gas below it in the column under it, π r_c² z =
    m V_b; with the object below, π r_c² z = m V_b + V_obj (relative 1e-14: round-off). Films rest
    at (N − k) h/(N + 1), top first."""
    h, r_c, V = 5.0 * (films + 1), 4.0, 3.7
    specs = film_specs(films, h, r_c, V)
    bubble = (math.pi * r_c**2 * h - V) / (films + 1)
    assert [s.index for s in specs] == list(range(films))
    assert (films + 1) * bubble == pytest.approx(math.pi * r_c**2 * h - V, rel=1e-14)
    for s in specs:
        below = films - s.index
        assert s.rest_height == pytest.approx(below * h / (films + 1), rel=1e-14)
        assert s.target_volume == pytest.approx(below * bubble, rel=1e-14)
        assert math.pi * r_c**2 * s.flat_above == pytest.approx(s.target_volume, rel=1e-14)
        assert math.pi * r_c**2 * s.flat_below == pytest.approx(s.target_volume + V, rel=1e-14)


def test_config_of_a_foam():
    """films and bubble_length: h = (films + 1) bubble_length (refused otherwise, one line naming h);
    from a table (TOML, the command line) h follows from bubble_length and z0 from the top film
    (1.2 above its rest plane, lower where the top bubble is short); the paper's tube unchanged."""
    cfg = sqfilm.Config(films=3, bubble_length=4.0, h=16.0, z0=13.2)
    assert cfg.bubble_length_value == 4.0 and [s.rest_height for s in cfg.film_specs] == [12.0, 8.0, 4.0]
    with pytest.raises(ValueError, match=r"^h must be \(films \+ 1\) bubble_length = 16.0"):
        sqfilm.Config(films=3, bubble_length=4.0)
    with pytest.raises(ValueError, match="bubble_length"):
        sqfilm.Config(films=3, bubble_length=1.5, h=6.0, z0=5.0)
    with pytest.raises(ValueError, match="films"):
        sqfilm.Config(films=0)
    table = sqfilm.Config.from_dict({"films": 3, "bubble_length": 4.0})
    assert (table.h, table.z0) == (16.0, 13.2)
    assert sqfilm.Config.from_dict({}) == sqfilm.Config()
    assert sqfilm.Config.from_dict({"h": 10.0}).z0 == 6.2
    short = sqfilm.Config.from_dict({"films": 4, "bubble_length": 2.5})
    assert short.z0 == pytest.approx(12.5 - short.object_reach - 1e-3)
    with pytest.raises(ValueError, match="z0"):  # a start across a film
        sqfilm.Config(films=3, bubble_length=4.0, h=16.0, z0=12.0).check_fall_start()


# ---------------------------------------------------------------------- films far apart
@pytest.fixture(scope="module")
def far_apart():
    """A flat lam = 10 cube, off-centre (x0 = 0.3, so the forces have all three components),
    lowered through three films spaced by 4 (it leaves each ~2.1 below its rest plane, long before
    the next), at edge 0.2, in steps of 0.04, down to z0 = 1.6 (the lowest height a path may
    reach: the object's reach over all orientations, 1.55, above the base): the probe and its poses."""
    cfg = sqfilm.Config.from_dict(dict(lam=10, edge=0.2, films=3, bubble_length=4.0, x0=0.3))
    poses = descent_poses(cfg, cfg.z0, 1.6, 0.04)
    return cfg, poses, probe(cfg, poses)


def test_films_far_apart_each_act_as_a_one_film_tube(far_apart):
    """For each film of the foam, the film's forces along the pass equal those of a one-film tube
    holding the same gas below its film (h' = (2 m V_b + V_obj)/(π r_c²), so the film is flat at the
    same height), along the same poses from the same entry pose: the same attach and detach poses,
    and forces within 0.5 % of max |F| (measured 0.13 % and 0.09 % for films 0 and 2; they start
    from cuts by different rest planes, so their meshes differ at the discretisation's level). The
    middle film rests at 8 in both tubes: there the forces are equal to the last bit, so the other
    films of the foam change nothing."""
    cfg, poses, traj = far_apart
    assert traj.status.text == "detached"
    assert [e for e, _ in traj.events] == ["attach", "detach"] * 3 and traj.event_films == [0, 0, 1, 1, 2, 2]
    state = np.array([r["film_state"] for r in traj.rows])
    film_force = np.array([r["film_Fn"] + r["film_Fp"] for r in traj.rows])
    V = cfg.object_volume
    for spec in cfg.film_specs:
        k = spec.index
        h1 = (2 * spec.target_volume + V) / (math.pi * cfg.r_c**2)
        single = cfg.replace(films=1, bubble_length=None, h=h1, z0=h1 / 2 + 1.0)
        assert single.target_volume == pytest.approx(spec.target_volume, rel=1e-14)
        touched = np.flatnonzero(state[:, k] != ABOVE)
        first, last = touched[0] - 2, np.flatnonzero(state[:, k] == ATTACHED)[-1] + 2
        one = probe(single, poses[first:last])
        attached = np.array([r["attached"] for r in one.rows])
        assert np.array_equal(attached, state[first:last, k] == ATTACHED), f"film {k}: not the same pass"
        f1 = np.array([r["Fn"] + r["Fp"] for r in one.rows])
        err = np.abs(f1 - film_force[first:last, k]).max() / np.abs(f1).max()
        print(f"film {k}: one-film tube h = {h1:.4f}, {attached.sum()} attached poses, max |dF| / max |F| = {err:.2e}")
        if spec.rest_height == single.film_specs[0].rest_height:
            assert err == 0.0
        assert err < 5e-3


def test_free_films_follow_the_volume_bookkeeping(far_apart):
    """Every film not attached is flat at the height its gas gives (object above or below it) to
    1e-9 (measured 2e-12: a film re-equilibrated after its detachment is flat to the solver's
    tolerance), and every film keeps the gas below it to 1e-9 relative (measured 3e-11, the
    solver's tolerance on the volume of an attached film; 2e-15 for the free ones)."""
    cfg, _, traj = far_apart
    state = np.array([r["film_state"] for r in traj.rows])
    height = np.array([r["film_height"] for r in traj.rows])
    volume = np.array([r["film_volume"] for r in traj.rows])
    for s in cfg.film_specs:
        k = s.index
        assert np.abs(height[state[:, k] == ABOVE, k] - s.flat_above).max() < 1e-9
        assert np.abs(height[state[:, k] == BELOW, k] - s.flat_below).max() < 1e-9
        assert np.abs(volume[:, k] / s.target_volume - 1).max() < 1e-9
    # the film forces add up to the object's
    rows = traj.rows
    assert np.allclose([r["Fn"] for r in rows], [r["film_Fn"].sum(axis=0) for r in rows], rtol=0, atol=1e-12)


def test_a_settled_free_film_is_not_solved_again(far_apart):
    """Along the same descent, a free film is solved only when something can change it: at the
    first pose, at its attach and detach and until its closed film has converged. The object's
    pose does not enter a free film's equilibrium (flat at its gas's height): the poses where a film
    is left alone record the results of its last solve, forces exactly 0, and the solves of a
    free film give the same area to 1e-12 (measured 2e-13)."""
    cfg, poses, _ = far_apart
    foam = FoamTracker(cfg)
    foam.start(poses[0][0], poses[0][1])
    solved_free, areas = np.zeros(cfg.films, int), [[] for _ in range(cfg.films)]
    for c, R in poses:
        step = foam.step(c, R)
        assert step.converged
        for rec in step.films:
            if rec.state.value == "attached":
                continue
            r = rec.result
            assert np.all(r.forces.Fn == 0.0) and np.all(r.forces.Fp == 0.0)
            areas[rec.index].append(r.area)
            solved_free[rec.index] += rec.solved
    print("free-film solves per film:", solved_free.tolist(), "of", len(poses), "poses")
    # the first pose; the detach and the few poses of the closed film settling; no others
    assert np.all(solved_free <= 8), solved_free
    for k in range(cfg.films):
        assert np.ptp(areas[k]) < 1e-12 * max(areas[k])


# ---------------------------------------------------------------------- two films at once
SHORT = dict(lam=10, films=2, bubble_length=2.8, phi0=0.3, x0=0.4)


def test_short_bubbles_bring_two_films_onto_the_object():
    """Bubbles of length 2.8: the tilted (phi0 = 0.3), off-centre (x0 = 0.4) lam = 10 cube meets the
    lower film while the upper one still holds it (edge 0.3, steps of 0.05): both films attached
    over a range of heights that holds z0 = 3.8 (measured 3.98 to 3.5 at edge 0.2), and the object
    feels the sum of the two films' forces."""
    from sqfilm.studies.catalogue import start_above_film

    cfg = start_above_film(sqfilm.Config.from_dict(dict(SHORT, edge=0.3)))
    traj = probe(cfg, descent_poses(cfg, cfg.z0, 3.0, 0.05))
    state = np.array([r["film_state"] for r in traj.rows])
    z = np.array([r["centre"][2] for r in traj.rows])
    both = np.flatnonzero((state == ATTACHED).all(axis=1))
    print(f"two films attached from z0 = {z[both[0]]:.2f} to {z[both[-1]]:.2f}")
    assert z[both[0]] > 3.8 > z[both[-1]]
    for i in both:
        row = traj.rows[i]
        assert np.allclose(row["Fn"] + row["Fp"], (row["film_Fn"] + row["film_Fp"]).sum(axis=0), atol=1e-12)


def test_two_films_attached_at_once_obey_virtual_work():
    """At z0 = 3.8 both films hold the cube of the previous test (each reached by continuation from
    a deep cut by its rest plane, as the fall reaches it). The summed film force and torque equal
    -2γ d(A_0 + A_1)/dpose at fixed volumes (each film its own gas; central differences on each
    film's mesh): |ΔF| / |F| and |Δτ| / |τ| below 1 %, measured 0.42 % and 0.25 % at the edge 0.1
    used here (0.8 % and 0.3 % at 0.12, 2.2 % and 1.0 % at 0.2: second order; the upper film,
    stretched over the top edges, carries most of it, and the two films' vertical forces, +5.3 and
    -2.5, partly cancel)."""
    from sqfilm.core import equilibria

    cfg = sqfilm.Config.from_dict(dict(SHORT, edge=0.1))
    c, R = np.array([cfg.x0, 0.0, 3.8]), cfg.initial_rotation()
    obj = equilibria.make_object(cfg, c, R)
    films = []
    for spec in cfg.film_specs:
        film, _ = equilibria.build_film(cfg, obj, attached=True, film=spec)
        report = equilibria.solve(cfg, film)
        assert report.converged and film.attached, f"film {spec.index}: {report.reason}"
        films.append(film)
    vw = films_virtual_work(cfg, films, c, R)
    df = np.linalg.norm(vw.force_difference) / np.linalg.norm(vw.direct_force)
    dt = np.linalg.norm(vw.torque_difference) / np.linalg.norm(vw.direct_torque)
    print(f"two films at z0 = 3.8: F = {vw.direct_force}, tau = {vw.direct_torque}; "
          f"|dF|/|F| = {df:.2e}, |dtau|/|tau| = {dt:.2e}")
    assert np.linalg.norm(vw.direct_torque) > 0.5  # a torque worth checking (measured 2.2)
    assert df < 0.01 and dt < 0.01


# ---------------------------------------------------------------------- run files
def test_a_foam_run_records_its_films_and_resumes(tmp_path):
    """A fall through two films spaced by 4 (flat lam = 10 cube, edge 0.3, four times the paper's step
    factor, to keep it short): the run file holds one column per
    film (state, height, area, Δp, gas, contact length, forces), the events carry their film, the
    checkpoint every film; cut after the first film and resumed, the run repeats the uninterrupted
    one to round-off (positions to 1e-9)."""
    cfg = sqfilm.Config.from_dict(dict(lam=10, edge=0.3, epsilon=0.005, films=2, bubble_length=4.0, max_steps=600))
    whole = simulate(cfg, out=tmp_path / "whole.h5", progress=False)
    assert whole.status.text == "detached"
    data = load(tmp_path / "whole.h5")
    t = data["trajectory"]
    assert t["film_state"].shape == (len(t["step"]), 2) and t["film_Fn"].shape == (len(t["step"]), 2, 3)
    assert [e for e, _ in data["events"]] == ["attach", "detach", "attach", "detach"]
    assert data["event_films"] == [0, 0, 1, 1]
    assert np.allclose(t["area"], t["film_area"].sum(axis=1), rtol=1e-14)
    assert len(load_checkpoint(tmp_path / "whole.h5")["films"]) == 2
    cut = data["events"][1][1] + 5  # between the films
    part = cfg.replace(max_steps=cut)
    simulate(part, out=tmp_path / "part.h5", progress=False)
    resumed = resume(tmp_path / "part.h5", progress=False, max_steps=600)
    assert resumed.status.text == "detached" and len(resumed.rows) == len(whole.rows)
    a = np.array([r["centre"] for r in whole.rows])
    b = np.array([r["centre"] for r in resumed.rows])
    print(f"resumed after step {cut}: max |dc| = {np.abs(a - b).max():.1e}")
    assert np.abs(a - b).max() < 1e-9
