"""Angle parsing and the validated Config."""

import dataclasses
import json
import math

import numpy as np
import pytest

from sqfilm.core.angles import parse_angle
from sqfilm.core.config import Config

PI = math.pi


# ---------------------------------------------------------------------- angles
@pytest.mark.parametrize(
    "text, value",
    [
        ("0.3", 0.3),
        ("-1e-2", -0.01),
        ("0", 0.0),
        (".5", 0.5),
        ("pi", PI),
        ("-pi", -PI),
        ("0.3pi", 0.3 * PI),
        ("-0.25pi", -0.25 * PI),
        ("pi/4", PI / 4),
        ("3pi/4", 3 * PI / 4),
        ("0.5*pi", 0.5 * PI),
        ("3*pi/4", 3 * PI / 4),
        ("2pi/3", 2 * PI / 3),
        (" pi / 2 ", PI / 2),
        (0.7, 0.7),
        (2, 2.0),
        ("60deg", PI / 3),
        ("-30 deg", -PI / 6),
        ("90°", PI / 2),
        ("1.5e2deg", 5 * PI / 6),
    ],
)
def test_parse_angle_accepts_radians_and_multiples_of_pi(text, value):
    assert parse_angle(text) == pytest.approx(value, rel=1e-15, abs=0)
    assert isinstance(parse_angle(text), float)


@pytest.mark.parametrize(
    "text",
    ["1+", "__import__('os')", "", "pi/0", "nan", "inf", "1e999", "pipi", "2 3", "pi/4/2", "2**pi",
     "pi+1", "sin(1)", "0x10", "deg", "60degs", "pi deg", "60deg/2", True, None, float("nan"), float("inf")],
)
def test_parse_angle_rejects_everything_else(text):
    with pytest.raises(ValueError, match=r"is not a number \(radians\), a multiple of pi \(e\.g\. 0\.3pi, pi/4\) or "
                                         r"degrees \(e\.g\. 60deg\)"):
        parse_angle(text)


# ---------------------------------------------------------------------- defaults and derived values
def test_config_defaults_match_the_spec():
    cfg = Config()
    assert (cfg.lam, cfg.r_s, cfg.r_c, cfg.h) == (10, 1.0, 4.0, 10.0)
    assert (cfg.bond, cfg.gamma, cfg.d_c) == (1.95, 0.5, 0.05)
    assert cfg.epsilon is None
    assert cfg.epsilon_value == pytest.approx(1.0 / (400 * 1.95), rel=1e-15)
    assert cfg.edge_far_value == pytest.approx(0.4)
    assert cfg.initial_centre().tolist() == [0.0, 0.0, 6.2]
    assert cfg.method == "newton"


def test_object_volume_is_the_sphere_for_lam_2_and_tends_to_the_cube():
    assert Config(lam=2).object_volume == pytest.approx(4.0 / 3.0 * PI, rel=1e-14)
    assert Config(lam=2, r_s=1.5).object_volume == pytest.approx(4.0 / 3.0 * PI * 1.5**3, rel=1e-14)
    assert 7.5 < Config(lam=40).object_volume < 8.0
    # the paper's form 8/(3 lam^2) Gamma(1/lam)^3 / Gamma(3/lam)
    lam = 10
    paper = 8.0 / (3 * lam**2) * math.gamma(1 / lam) ** 3 / math.gamma(3 / lam)
    assert Config(lam=lam).object_volume == pytest.approx(paper, rel=1e-13)


@pytest.mark.parametrize("lam, above", [(2, 4.9583), (10, 4.9237)])
def test_flat_film_heights_and_target_volume(lam, above):
    cfg = Config(lam=lam)
    assert cfg.flat_height_above == pytest.approx(above, abs=1e-4)
    assert cfg.flat_height_below == pytest.approx(10.0 - above, abs=1e-4)
    assert cfg.target_volume == pytest.approx(0.5 * (PI * 16 * 10 - cfg.object_volume), rel=1e-15)
    # the flat film below the object holds exactly V_t
    assert PI * 16 * cfg.flat_height_above == pytest.approx(cfg.target_volume, rel=1e-14)


def test_epsilon_and_edge_far_when_given():
    cfg = Config(epsilon=0.01, edge=0.02, edge_far=0.3)
    assert cfg.epsilon_value == 0.01
    assert cfg.edge_far_value == 0.3
    assert Config(edge=0.2).edge_far_value == 0.5


def test_initial_rotation_is_rz_ry_rx():
    cfg = Config(phi0=0.3, theta0=-0.7, psi0=1.1)
    R = cfg.initial_rotation()
    assert R.shape == (3, 3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    # single axes, right-hand rule
    np.testing.assert_allclose(Config(phi0=PI / 2).initial_rotation() @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(Config(theta0=PI / 2).initial_rotation() @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(Config(psi0=PI / 2).initial_rotation() @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    # order: Rx applied first, then Ry, then Rz
    Rx = Config(phi0=0.3).initial_rotation()
    Ry = Config(theta0=-0.7).initial_rotation()
    Rz = Config(psi0=1.1).initial_rotation()
    np.testing.assert_allclose(R, Rz @ Ry @ Rx, atol=1e-15)


def test_flat_and_rotated_orientations_give_the_spec_alphas():
    alpha = np.arccos(Config().initial_rotation()[2, :])
    np.testing.assert_allclose(alpha, [PI / 2, PI / 2, 0.0], atol=1e-15)
    # body diagonal vertical: phi0 = pi/4, theta0 = -arctan(1/sqrt 2), any psi0
    cfg = Config(phi0="pi/4", theta0=-math.atan(1 / math.sqrt(2)), psi0=0.9)
    alpha = np.arccos(cfg.initial_rotation()[2, :])
    np.testing.assert_allclose(alpha, [math.acos(1 / math.sqrt(3))] * 3, atol=1e-14)


def test_int_values_are_accepted_for_float_fields_and_stored_as_float():
    cfg = Config(r_c=5, h=12, z0=7, x0=1)
    assert isinstance(cfg.r_c, float) and isinstance(cfg.h, float) and isinstance(cfg.z0, float)
    assert isinstance(cfg.lam, int)


def test_config_is_frozen_and_hashable():
    cfg = Config()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.lam = 4  # type: ignore[misc]
    assert hash(cfg) == hash(Config())
    assert cfg == Config()


# ---------------------------------------------------------------------- rejection of bad values
NAN, INF = float("nan"), float("inf")
BAD_VALUES = [
    ("lam", 3), ("lam", 0), ("lam", -2), ("lam", 42), ("lam", 10.0), ("lam", True), ("lam", "10"),
    ("r_s", 0.0), ("r_s", -1.0), ("r_s", NAN), ("r_s", INF), ("r_s", "1"), ("r_s", True), ("r_s", 2.0),
    ("r_s", 4.0), ("r_s", 5.0),
    ("axes", (1.0, 1.0)), ("axes", (0.0, 1.0, 1.0)), ("axes", (1.0, 1.0, NAN)), ("axes", "1,x,1"), ("axes", 1.0),
    ("axes", (True, 1.0, 1.0)), ("axes", (2.5, 1.0, 1.0)), ("axes", (1.0, 1.0, 0.1)), ("axes", (1.0, 0.06, 1.0)),
    ("lam_h", 1.5), ("lam_h", 41.0), ("lam_h", NAN), ("lam_h", "4"), ("lam_v", 1.9), ("lam_v", INF), ("lam_v", True),
    ("r_c", 0.0), ("r_c", -4.0), ("r_c", NAN), ("r_c", INF), ("r_c", 1.9), ("r_c", None),
    ("h", 0.0), ("h", 4.0), ("h", -10.0), ("h", NAN), ("h", INF),
    ("bond", 0.0), ("bond", -1.95), ("bond", NAN), ("bond", INF), ("bond", "1.95"),
    ("gamma", 0.0), ("gamma", -0.5), ("gamma", NAN),
    ("epsilon", 0.0), ("epsilon", -1e-3), ("epsilon", NAN), ("epsilon", INF), ("epsilon", "small"),
    ("d_c", 0.0), ("d_c", -0.05), ("d_c", 1.0), ("d_c", 2.0), ("d_c", NAN),
    ("contact_angle", 0.0), ("contact_angle", "180deg"), ("contact_angle", math.pi), ("contact_angle", "0.5deg"),
    ("contact_angle", -1.0), ("contact_angle", NAN), ("contact_angle", None), ("contact_angle", "60 degrees"),
    ("phi0", NAN), ("phi0", INF), ("phi0", "1+"), ("phi0", None), ("phi0", "__import__('os')"),
    ("theta0", NAN), ("theta0", "pi*"), ("theta0", True),
    ("psi0", -INF), ("psi0", "2pie"), ("psi0", [0.1]),
    ("x0", NAN), ("x0", INF), ("x0", 3.0), ("x0", -2.5), ("x0", "0"),
    ("y0", NAN), ("y0", 3.0), ("y0", -3.9),
    ("z0", NAN), ("z0", INF), ("z0", 0.5), ("z0", 1.5), ("z0", 9.5), ("z0", -1.0), ("z0", 20.0),
    ("edge", 0.0), ("edge", 0.004), ("edge", 0.6), ("edge", NAN), ("edge", -0.08), ("edge", None),
    ("edge_far", 0.05), ("edge_far", NAN), ("edge_far", 0.0), ("edge_far", 5.0), ("edge_far", "big"),
    ("grading", 0.0), ("grading", 0.01), ("grading", 20.0), ("grading", NAN), ("grading", "1"),
    ("correction", 1), ("correction", "yes"), ("correction", None),
    ("curvature_angle", -0.1), ("curvature_angle", 1.5), ("curvature_angle", NAN), ("curvature_angle", "0.3"),
    ("tol", 0.0), ("tol", 1e-15), ("tol", 1e-2), ("tol", NAN), ("tol", -1e-9),
    ("grad_tol", 0.0), ("grad_tol", -1e-7), ("grad_tol", NAN), ("grad_tol", INF),
    ("seed", -1), ("seed", 1.5), ("seed", True), ("seed", 2**63), ("seed", "0"),
    ("max_steps", 0), ("max_steps", -5), ("max_steps", 10.0), ("max_steps", False),
    ("max_solver_iterations", 0), ("max_solver_iterations", 2.5), ("max_solver_iterations", None),
    ("jiggle", -0.1), ("jiggle", NAN), ("jiggle", INF), ("jiggle", "0"),
    ("method", "bfgs"), ("method", "Newton"), ("method", 1), ("method", None),
    ("snapshot_every", -1), ("snapshot_every", 1.5), ("snapshot_every", True),
    ("films", 0), ("films", 51), ("films", 1.5), ("films", True), ("films", 6),  # 6 films in h = 10: bubbles < 2
    ("bubble_length", 1.0), ("bubble_length", 4.0), ("bubble_length", NAN), ("bubble_length", "5"),
]


@pytest.mark.parametrize("field, value", BAD_VALUES, ids=[f"{f}={v!r}" for f, v in BAD_VALUES])
def test_bad_value_is_rejected_with_one_line_naming_the_field(field, value):
    with pytest.raises(ValueError) as excinfo:
        Config(**{field: value})
    message = str(excinfo.value)
    assert field in message
    assert "\n" not in message


def test_every_field_has_a_bad_value_tested():
    assert {f for f, _ in BAD_VALUES} == set(Config.field_names())


def test_lam_message_states_the_allowed_range():
    with pytest.raises(ValueError, match=r"^lam must be an even integer between 2 and 40, got 3$"):
        Config(lam=3)


def test_object_off_centre_must_fit_in_the_tube():
    # the sphere reaches r_s from its centre, the lam = 10 cube r_s 3^(1/2 - 1/10)
    Config(lam=2, x0=2.9)
    with pytest.raises(ValueError, match=r"the object at \(x0, y0\) = \(2\.9, 0\.0\) does not fit .* r_c = 4\.0"):
        Config(lam=10, x0=2.9)
    with pytest.raises(ValueError, match="x0, y0"):
        Config(lam=2, x0=2.2, y0=2.2)


def test_the_object_must_start_between_base_and_lid():
    Config(lam=2, z0=1.01)
    Config(lam=2, z0=8.99)
    with pytest.raises(ValueError, match="z0"):
        Config(lam=2, z0=0.99)
    with pytest.raises(ValueError, match="z0"):
        Config(lam=20, z0=8.5)


# ---------------------------------------------------------------------- dict / JSON / TOML
def test_from_dict_parses_angle_strings():
    cfg = Config.from_dict({"lam": 4, "phi0": "pi/4", "theta0": "-0.25pi", "psi0": "0.1"})
    assert cfg.phi0 == pytest.approx(PI / 4)
    assert cfg.theta0 == pytest.approx(-PI / 4)
    assert cfg.psi0 == 0.1


def test_from_dict_rejects_unknown_keys_naming_them():
    with pytest.raises(ValueError, match=r"unknown config key\(s\) 'lamda', 'zz'"):
        Config.from_dict({"lamda": 10, "zz": 1, "lam": 4})


def test_to_dict_and_json_round_trip():
    cfg = Config(lam=6, phi0=0.4, epsilon=0.002, seed=7, method="gradient")
    assert Config.from_dict(cfg.to_dict()) == cfg
    assert Config.from_dict(json.loads(cfg.to_json())) == cfg
    assert list(cfg.to_dict()) == list(Config.field_names())


def test_toml_round_trip(tmp_path):
    cfg = Config(lam=12, r_c=4.5, phi0=PI / 5, x0=0.5, y0=-0.25, z0=6.0, tol=1e-11, seed=3,
                 edge_far=0.3, jiggle=1e-4, method="gradient", snapshot_every=10)
    path = tmp_path / "run.toml"
    path.write_text(cfg.to_toml())
    assert Config.from_toml(path) == cfg
    assert Config.from_toml(str(path)) == cfg


def test_toml_with_a_sqfilm_table_and_angle_strings(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text('title = "ignored"\n[sweep]\nworkers = 4\n[sqfilm]\nlam = 4\nphi0 = "pi/10"\nz0 = 6\n')
    cfg = Config.from_toml(path)
    assert (cfg.lam, cfg.z0) == (4, 6.0)
    assert cfg.phi0 == pytest.approx(PI / 10)


def test_toml_unknown_key_is_rejected(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("lam = 4\nradius = 2.0\n")
    with pytest.raises(ValueError, match="'radius'"):
        Config.from_toml(path)


def test_invalid_toml_is_a_value_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("lam = = 4\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        Config.from_toml(path)


def test_replace_validates_and_parses_angles():
    cfg = Config()
    assert cfg.replace(z0=5.0).z0 == 5.0
    assert cfg.replace(psi0="pi/2").psi0 == pytest.approx(PI / 2)
    with pytest.raises(ValueError, match="lam"):
        cfg.replace(lam=5)
    with pytest.raises(ValueError, match="unknown config key"):
        cfg.replace(nope=1)


def test_presets_set_their_fields_and_take_changes():
    """Config.preset: 'default' is Config(); 'accurate' the correction on the refined mesh; changes
    override the preset's fields and are validated (angle strings parsed, bad values refused);
    an unknown name is refused naming the presets."""
    assert Config.preset("default") == Config()
    accurate = Config.preset("accurate")
    assert (accurate.correction, accurate.grading, accurate.edge_far, accurate.curvature_angle) == (True, 0.2, 0.5, 0.15)
    assert accurate == Config(correction=True, grading=0.2, edge_far=0.5, curvature_angle=0.15)
    tilted = Config.preset("accurate", lam=4, phi0="pi/5", correction=False)
    assert (tilted.lam, tilted.correction, tilted.curvature_angle) == (4, False, 0.15)
    assert tilted.phi0 == pytest.approx(PI / 5)
    with pytest.raises(ValueError, match="preset must be one of default, accurate, got 'fast'"):
        Config.preset("fast")
    with pytest.raises(ValueError, match="correction is only for contact_angle"):
        Config.preset("accurate", contact_angle="2pi/3")


def test_the_presets_are_read_only_and_their_help_is_their_values():
    """The presets cannot be changed by a caller (the tests and the bench share their dicts), and
    --preset's help lists the accurate preset's values as the options that give them."""
    import argparse

    from sqfilm.cli.options import add_config_options
    from sqfilm.core.config import ACCURATE_MESH, PRESETS, preset_text
    with pytest.raises(TypeError):
        PRESETS["accurate"]["grading"] = 0.3
    with pytest.raises(TypeError):
        ACCURATE_MESH["edge_far"] = 0.4
    assert preset_text("accurate") == "--correction on --grading 0.2 --edge-far 0.5 --curvature-angle 0.15"
    parser = argparse.ArgumentParser()
    add_config_options(parser)
    (action,) = [a for a in parser._actions if a.dest == "preset"]
    assert preset_text("accurate") in action.help and tuple(action.choices) == tuple(PRESETS)
