"""Fall physics: what the quasi-static fall of a lam = 10 cube does to its
orientation and position, against the paper (section 3.2, "Variation of initial orientation", and
3.3, "Variation of initial position"), and how little the result depends on the step factor eps.

Every run is a full quasi-static fall at edge 0.2, the coarsest mesh that gives clear answers
(the numbers at edge 0.16, and at 0.12 / 0.1 where stated, are in docs/validation.md, "Fall
physics"); the runs are shared between tests through a module-scoped cache. Tipped
cubes start higher than the default z0 = 6.2, just clear of the film (as in tests/test_probe.py).
The whole file takes about 2 min 15 s (13 tests, 12 falls); ``-s`` prints the measured numbers.
"""

import math

import numpy as np
import pytest

import sqfilm
from sqfilm.core import equilibria
from sqfilm.engine.fall import simulate

pytestmark = pytest.mark.slow

EDGE = 0.2
#: These falls run at a coarse edge for speed.  They keep the target edge growing by 0.3 per unit
#: distance from the object (the grading length EDGE / 0.3), the sizing their bounds were measured
#: with; the self-similar default (grading 0.267) grades this coarse mesh faster.
GRADING = EDGE / 0.3
EPS = 1.0 / (400.0 * 1.95)  # the paper's eps = 1/(400 Bo)
DIAGONAL = dict(phi0=math.pi / 4)
ROTATED = dict(phi0=math.pi / 4, theta0=-math.atan(1.0 / math.sqrt(2.0)))
#: the centred flat lam = 10 cube detaches at z0 = 2.935 (edge 0.2 and 0.16); this many steps
#: bring the off-centre cube to z0 = 2.926
OFF_CENTRE_STEPS = 560


def start_height(cfg):
    """6.2 (the default start), or higher where the object reaches further below its centre:
    the fall must start with the object clear of the film (same rule as tests/test_probe.py)."""
    obj = equilibria.make_object(cfg, [cfg.x0, cfg.y0, 6.2], cfg.initial_rotation())
    return max(6.2, cfg.flat_height_above + (6.2 - obj.z_min()) + 2 * cfg.d_c)


class Fall:
    """One finished fall as arrays: heights z, centres, orientation angles alpha, events."""

    def __init__(self, cfg, traj):
        self.cfg, self.traj = cfg, traj
        self.status = traj.status.text
        self.events = dict(traj.events)
        self.centre = np.array([r["centre"] for r in traj.rows])
        self.z = self.centre[:, 2]
        self.alpha = np.array([r["alpha"] for r in traj.rows])
        self.R = np.array([r["R"] for r in traj.rows])
        self.attached = np.array([r["attached"] for r in traj.rows])

    @property
    def z_detach(self):
        return self.z[self.events["detach"]]

    @property
    def fall(self):
        """Distance fallen from the start to detachment."""
        return self.z[0] - self.z_detach

    def drift(self):
        """max over the run of |alpha_k - alpha_k(0)|."""
        return np.abs(self.alpha - self.alpha[0]).max()

    def attached_range(self):
        """Heights (high, low) of the first and last attached poses."""
        k = np.flatnonzero(self.attached)
        return self.z[k[0]], self.z[k[-1]]

    def at(self, zz, values):
        """``values`` (one per row) interpolated at heights ``zz`` (z decreases along a fall)."""
        assert np.all(np.diff(self.z) < 0), "the fall is not monotone in z"
        return np.interp(zz, self.z[::-1], np.asarray(values)[::-1])


@pytest.fixture(scope="module")
def fall():
    """``fall(**config)`` -> Fall, each distinct configuration simulated once per module."""
    cache = {}

    def run(**kw):
        key = tuple(sorted(kw.items()))
        if key not in cache:
            cfg = sqfilm.Config(**{"lam": 10, "edge": EDGE, "grading": GRADING, **kw})
            cfg = cfg.replace(z0=start_height(cfg))
            cache[key] = Fall(cfg, simulate(cfg, progress=False))
        return cache[key]

    return run


def folded_tilt(alpha):
    """Distance of an orientation from the nearest flat one: the angle between the most nearly
    vertical body axis and the z axis, min_k min(alpha_k, pi - alpha_k)."""
    alpha = np.asarray(alpha)
    return np.min(np.minimum(alpha, np.pi - alpha), axis=-1)


# ---------------------------------------------------------------------------------------------
# 1. the symmetric orientations


#: Bound on the orientation drift of a symmetric start (the diagonal and the rotated cube), rad.
#: A symmetric start drifts only through the mesh's asymmetry, which changes with every mesh
#: realisation. Measured max |delta alpha| over edges 0.16, 0.18, 0.19, 0.2, 0.21, 0.22 (each edge
#: a different mesh): rotated 6.2e-4, 4.1e-4, 1.2e-3, 1.5e-3, 7.9e-4, 2.9e-3; diagonal 1.0e-3,
#: 1.7e-3, 1.1e-3, 3.7e-3, 2.1e-3, 1.8e-4 (and 2.6e-3 at edge 0.12). A real loss of the
#: orientation is far larger: a diagonal start 0.001 rad off ends 0.018 rad off, 0.01 rad off ends
#: 0.145 rad off. 6e-3 is 1.6 x the largest mesh drift and 3 x below the 0.001 rad response.
DRIFT_BOUND = 6e-3


def test_diagonal_and_rotated_starts_have_the_papers_angles():
    """phi0 = pi/4 is the diagonal cube, alpha = (pi/2, pi/4, pi/4); phi0 = pi/4 with
    theta0 = -atan(1/sqrt 2) is the rotated cube (a body diagonal vertical), all alpha =
    arccos(1/sqrt 3)."""
    R = sqfilm.Config(**DIAGONAL).initial_rotation()
    assert np.allclose(np.arccos(R[2]), [math.pi / 2, math.pi / 4, math.pi / 4], atol=1e-12)
    R = sqfilm.Config(**ROTATED).initial_rotation()
    assert np.allclose(np.arccos(R[2]), [math.acos(1 / math.sqrt(3))] * 3, atol=1e-12)


def test_rotated_cube_keeps_its_orientation(fall):
    """The rotated lam = 10 cube dropped centrally keeps its orientation (the film stays
    three-fold symmetric, so the torques vanish) up to the drift that the mesh's own asymmetry
    seeds: max |delta alpha| <= DRIFT_BOUND over the fall (see DRIFT_BOUND for the measurements)."""
    f = fall(**ROTATED)
    assert f.status == "detached"
    print(f"\nrotated: max |delta alpha| = {f.drift():.2e}, detach z0 = {f.z_detach:.4f}")
    assert f.drift() <= DRIFT_BOUND


def test_diagonal_cube_keeps_its_orientation(fall):
    """The diagonal lam = 10 cube dropped centrally keeps its orientation up to mesh noise that
    the film amplifies: max |delta alpha| <= DRIFT_BOUND.

    The diagonal orientation is an equilibrium by symmetry but unstable over the lower half of
    the fall (static torques at phi = pi/4 +- 0.03, edge 0.12: restoring, -8 per rad, at z0 = 5.0;
    destabilising, +18, +8 and +1.7 per rad at z0 = 4.0, 3.6 and 3.3), so a start 0.001 rad off
    the diagonal ends 0.018 rad off (see the next test). The mesh's asymmetry seeds it at
    ~1e-4 rad, which the film turns into the 2e-4 ... 4e-3 drifts measured (DRIFT_BOUND)."""
    f = fall(**DIAGONAL)
    assert f.status == "detached"
    print(f"\ndiagonal: max |delta alpha| = {f.drift():.2e}, detach z0 = {f.z_detach:.4f}")
    assert f.drift() <= DRIFT_BOUND


def test_diagonal_cube_is_only_metastable(fall):
    """The paper calls the diagonal orientation meta-stable: a cube started 0.01 rad off it
    (phi0 = pi/4 + 0.01) ends far from it, turned towards the flat orientation (phi -> pi/2):
    measured a drift of 0.145 rad at edge 0.2 (0.157 at 0.16, where 0.001 rad off gives 0.018:
    the film amplifies a deviation 15-18 times over the fall). Bounds: drift > 0.05 rad, and the
    folded tilt falls by more than 0.05 rad (measured 0.775 -> 0.631; 0.619 at edge 0.16)."""
    f = fall(phi0=math.pi / 4 + 0.01)
    assert f.status == "detached"
    tilt = folded_tilt(f.alpha)
    print(f"\ndiagonal + 0.01: max |delta alpha| = {f.drift():.3f}, folded tilt {tilt[0]:.3f} -> {tilt[-1]:.3f}")
    assert f.drift() > 0.05
    assert tilt[-1] < tilt[0] - 0.05


# ---------------------------------------------------------------------------------------------
# 2. the single-axis family: R0 = R_x(phi0), alpha = (pi/2, pi/2 - phi0, phi0)

SINGLE_AXIS = (0.1, 0.2, 0.3, 0.4)


@pytest.mark.parametrize("p", SINGLE_AXIS)
def test_single_axis_tilt_turns_towards_flat(fall, p):
    """A lam = 10 cube tilted about x by phi0 = p pi turns towards the flat orientation.

    Measured at edge 0.2 (0.16 within 0.002 rad) the folded tilt goes 0.314 -> 0.063 (p = 0.1,
    0.4) and 0.628 -> 0.096 (p = 0.2, 0.3), i.e. to 0.15-0.20 of the start: bounds final < 0.3 x
    initial and final < 0.12 rad. The history is the paper's: just after attachment the film turns
    the cube slightly towards flat (tilt down by 0.053 / 0.092 above z0 = 5.5; bound 0.03), then
    the other way (here beyond the start: up to 0.534 / 0.688 near z0 = 4.4), then strongly to
    flat while the contact line is on the top edges. The motion stays a rotation about x
    (x-mirror symmetry): |alpha_1 - pi/2| <= 2e-3 (measured 4.6e-4) and |x| <= 5e-3 (1.4e-3).
    And with the flat cube (tests/test_simulate.py, drift 2.1e-4) and the diagonal (above), this
    is the paper's remark that in the single-axis family only 0, pi/4 and pi/2 stay put: every
    other start moves by more than 0.2 rad (measured 0.254 and 0.536)."""
    f = fall(phi0=p * math.pi)
    assert f.status == "detached"
    tilt = folded_tilt(f.alpha)
    k = f.events["attach"]
    early = tilt[k:][f.z[k:] > 5.5]
    print(f"\nphi0 = {p}pi: folded tilt {tilt[0]:.4f} -> {tilt[-1]:.4f} (early min {early.min():.4f}, "
          f"max {tilt.max():.4f}); max |delta alpha| {f.drift():.3f}; detach z0 {f.z_detach:.4f}; "
          f"max |alpha_1 - pi/2| {np.abs(f.alpha[:, 0] - math.pi / 2).max():.1e}, "
          f"max |x| {np.abs(f.centre[:, 0]).max():.1e}, final y {f.centre[-1, 1]:+.4f}")
    assert tilt[0] == pytest.approx(min(p, 0.5 - p) * math.pi, abs=1e-12)
    assert tilt[-1] < 0.3 * tilt[0]
    assert tilt[-1] < 0.12
    assert early.min() < tilt[0] - 0.03
    assert f.drift() > 0.2
    assert np.abs(f.alpha[:, 0] - math.pi / 2).max() <= 2e-3
    assert np.abs(f.centre[:, 0]).max() <= 5e-3


@pytest.mark.parametrize("p", (0.1, 0.2))
def test_single_axis_tilts_mirror_each_other(fall, p):
    """phi0 = p pi and q pi = pi/2 - p pi are the same motion seen through a mirror.

    With M = diag(1, -1, 1) (the tube's mirror y -> -y) and S = R_x(pi/2) (a symmetry of the
    cube: it only relabels the body axes), M R_x(p pi) M S = R_x(-p pi) R_x(pi/2) = R_x(q pi), and
    the fall commutes with both (M R_j(tau) M = R_j(tau') for the mirrored torque
    tau' = (-tau_x, tau_y, -tau_z)). So R_q(t) = M R_p(t) M S and y_q = -y_p: the third row of
    M R M S is (R_20, R_22, R_21), i.e. alpha_1(q) = alpha_1(p), alpha_2(q) = alpha_3(p),
    alpha_3(q) = alpha_2(p) (= pi/2 - alpha_3(p) since the motion is about x).

    Compared at 400 equal heights over the attached phase, measured at edge 0.2 (0.16): max
    |alpha_2(q) - alpha_3(p)| = 2.1e-4 (5.8e-4) for p = 0.1 and 1.1e-3 (4.0e-4) for p = 0.2, the
    same for alpha_3(q) - alpha_2(p); |alpha_1(q) - alpha_1(p)| <= 4.6e-4; |y_q + y_p| <= 1.3e-3
    while y itself reaches 0.06-0.075; the detachment heights differ by 6e-4 (a step there is
    ~0.003). Bounds: 5e-3 rad for the angles and 5e-3 for y (mesh asymmetry, against a signal of
    0.25-0.54 rad and 0.06 in y), 0.005 for the detachment heights."""
    q = round(0.5 - p, 10)
    a, b = fall(phi0=p * math.pi), fall(phi0=q * math.pi)
    assert a.status == b.status == "detached"
    (ha, la), (hb, lb) = a.attached_range(), b.attached_range()
    zz = np.linspace(min(ha, hb), max(la, lb), 400)
    res = {
        "alpha_2(q) - alpha_3(p)": b.at(zz, b.alpha[:, 1]) - a.at(zz, a.alpha[:, 2]),
        "alpha_3(q) - alpha_2(p)": b.at(zz, b.alpha[:, 2]) - a.at(zz, a.alpha[:, 1]),
        "alpha_1(q) - alpha_1(p)": b.at(zz, b.alpha[:, 0]) - a.at(zz, a.alpha[:, 0]),
    }
    dy = b.at(zz, b.centre[:, 1]) + a.at(zz, a.centre[:, 1])
    print(f"\n{p}pi vs {q}pi: " + ", ".join(f"max |{k}| = {np.abs(v).max():.1e}" for k, v in res.items())
          + f", max |y_q + y_p| = {np.abs(dy).max():.1e} (max |y| {np.abs(a.centre[:, 1]).max():.3f}), "
          f"detach z0 {a.z_detach:.4f} / {b.z_detach:.4f}")
    for name, v in res.items():
        assert np.abs(v).max() <= 5e-3, name
    assert np.abs(dy).max() <= 5e-3
    assert np.abs(a.centre[:, 1]).max() > 0.03  # the identity is not trivially met by y = 0
    assert abs(a.z_detach - b.z_detach) <= 0.005


# ---------------------------------------------------------------------------------------------
# 3. off-centre


def test_off_centre_flat_cube_drifts_towards_the_nearer_wall(fall):
    """A flat lam = 10 cube started at x0 = 1 (r_xy/r_c = 0.25, as in the paper) is pulled
    towards the nearer wall (+x) and tipped towards it.

    Measured r_xy at z0 = 5.0, 4.0, 3.5, 2.935: 1.0006, 1.0020, 1.039, 1.307 (edge 0.2; 0.16 and
    0.1 agree to 1e-3), never below 1 (bound 1 - 1e-3); at the end of this run (560 steps, z0 =
    2.926, where the centred cube detaches) r_xy = 1.31 (bound > 1.15, i.e. a drift of at least
    half the measured 0.31); the top face's normal leans towards the wall, R[0, 2] = +0.16
    (bound > 0.08). y stays 0 by the y-mirror symmetry: measured max |y| = 9e-4 (bound 5e-3, 2 %
    of the x drift).

    The run is cut at 560 steps because, unlike the paper's cubes, this one does not detach there:
    left to fall it keeps being pulled and tipped towards the wall (r_xy = 2.29, tilt 0.35 rad at
    z0 = 2.0) -- the same path at edges 0.2, 0.16 and 0.1 -- until it meets the wall (gap d_c at
    z0 = 1.71, edge 0.2), slides down it and detaches at z0 = 1.66 (tests/test_contact.py). Both
    ends (still attached, or detached before 560 steps) are accepted here."""
    f = fall(x0=1.0, max_steps=OFF_CENTRE_STEPS)
    assert f.status in ("completed", "detached"), f.status
    assert f.events.get("attach") is not None
    k = np.flatnonzero(f.attached)
    r = np.hypot(f.centre[:, 0], f.centre[:, 1])
    print("\noff-centre: r_xy at z0 = 5.0, 4.0, 3.5: "
          + ", ".join(f"{f.at(zq, r):.4f}" for zq in (5.0, 4.0, 3.5))
          + f"; last attached pose z0 = {f.z[k[-1]]:.4f}, r_xy = {r[k[-1]]:.4f}, R[0,2] = {f.R[k[-1], 0, 2]:+.4f}; "
          f"max |y| = {np.abs(f.centre[:, 1]).max():.1e}; status {f.status}")
    assert r[k].min() >= 1.0 - 1e-3
    assert r[k[-1]] > 1.15
    assert f.R[k[-1], 0, 2] > 0.08
    assert np.abs(f.centre[:, 1]).max() <= 5e-3


# ---------------------------------------------------------------------------------------------
# 4. the step factor


@pytest.mark.parametrize("case", ["sphere", "tilted cube"])
def test_halving_epsilon_changes_little(fall, case):
    """The paper chose eps = 1/(400 Bo) because smaller steps do not change the results: halving
    it moves the detachment height by less than 1 % of the fall and the final orientation by less
    than 0.01 rad.

    Cases: the sphere (lam = 2, flat start; its orientation cannot change) and the lam = 10 cube
    tilted by phi0 = 0.2 pi (its final alpha is the outcome of a 0.5 rad turn). Measured at edge
    0.2: sphere detaches at 3.4189 / 3.4183 (0.02 % of the 2.78 fall); tilted cube at 2.9880 /
    2.9883 (0.01 % of 3.34) with final alpha_3 0.0965 / 0.0961 (4e-4 rad). The flat lam = 10 cube,
    not run here, gives 2.9350 / 2.9348. (At edge 0.16 the tilted cube with eps/2 detaches at
    2.9878 since b727ce0; before it, the run failed at the detachment step, see
    docs/validation.md.)"""
    kw = dict(lam=2) if case == "sphere" else dict(phi0=0.2 * math.pi)
    a, b = fall(**kw), fall(epsilon=EPS / 2, **kw)
    assert a.cfg.epsilon_value == pytest.approx(EPS) and b.cfg.epsilon_value == pytest.approx(EPS / 2)
    assert a.status == b.status == "detached"
    dz = abs(a.z_detach - b.z_detach)
    da = np.abs(a.alpha[-1] - b.alpha[-1]).max()
    print(f"\n{case}: detach z0 {a.z_detach:.4f} (eps) / {b.z_detach:.4f} (eps/2), |dz| = {dz:.1e} = "
          f"{100 * dz / a.fall:.3f} % of the fall {a.fall:.3f}; final alpha {np.round(a.alpha[-1], 4)} / "
          f"{np.round(b.alpha[-1], 4)}, max |d alpha| = {da:.1e}")
    assert dz < 0.01 * a.fall
    assert da < 0.01


# ---------------------------------------------------------------------------------------------
# 4. a light object


def test_a_light_object_ends_held_by_the_film(tmp_path):
    """The flat lam = 10 cube at Bond 0.3 weighs 1.15 gamma r_s, less than the film's largest
    pull on it (~6 along the default descent, docs/validation.md section 3.7): the film holds it.
    The fall ends as soon as the step after a row would move it less than 1e-3 epsilon W (status
    `held`, in the file too), long before max_steps (5000; measured: 342 steps; the old rule ran
    all 5000), attached, off the base and the wall. A step is epsilon times the total force, so the
    criterion means the film's vertical force equals the weight to 1e-3 of it (asserted as what the
    status means, not as an independent check). A finished run: nothing to resume."""
    from sqfilm.core.status import RunStatus, Status
    from sqfilm.engine.fall import resume
    from sqfilm.io.h5io import load

    cfg = sqfilm.Config(lam=10, bond=0.3)
    traj = simulate(cfg, out=tmp_path / "light.h5", progress=False)
    assert traj.status.kind is Status.HELD and load(tmp_path / "light.h5")["status"] == "held"
    assert RunStatus.parse("held").finished
    assert len(traj.rows) < 1000
    last = traj.rows[-1]
    assert last["attached"] and last["base_reaction"] == 0.0 and last["wall_reaction"] == 0.0
    Fz = float(last["Fn"][2] + last["Fp"][2])
    assert abs(Fz - cfg.weight) <= 1e-3 * cfg.weight
    with pytest.raises(ValueError, match="finished"):
        resume(tmp_path / "light.h5", progress=False)
