"""The command line: bad input is one line on stderr with exit code 2, before any core import;
good input reaches ``sqfilm.core.equilibria.equilibrium`` (replaced here by a stand-in)."""

import json
import math
import subprocess
import sys
import types

import numpy as np
import pytest

from sqfilm import cli
from sqfilm.core.config import Config
from sqfilm.core.results import EquilibriumResult


SPEC_KEYS = {"area", "dp", "Fn", "Fp", "taun", "taup", "volume_lower", "contact_length",
             "n_vertices", "n_faces", "iterations", "seconds"}


def run_sqfilm(args, cwd):
    # The sqfilm that this interpreter imports (the installed package, or the tree on PYTHONPATH).
    return subprocess.run([sys.executable, "-m", "sqfilm", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=60)


# ---------------------------------------------------------------------- bad input, in a subprocess
BAD_ARGS = {
    "odd lam": (["--lam", "3"], "lam"),
    "lam 0": (["--lam", "0"], "lam"),
    "lam not an integer": (["--lam", "2.5"], "--lam"),
    "r_s >= r_c": (["--r-s", "4", "--r-c", "4"], "r_s"),
    "r_s > r_c": (["--r-s", "5"], "r_s"),
    "NaN edge": (["--edge", "nan"], "edge"),
    "edge not a number": (["--edge", "fine"], "--edge"),
    "z0 above the tube": (["--z0", "20"], "z0"),
    "z0 below the base": (["--z0", "0.2"], "z0"),
    "object outside the tube": (["--x0", "3.5"], "x0"),
    "bad angle": (["--phi0", "1+"], "--phi0"),
    "eval attempt": (["--theta0", "__import__('os').system('true')"], "--theta0"),
    "bad method": (["--method", "bfgs"], "--method"),
    "attached and free": (["--attached", "--free"], "--free"),
    "unknown option": (["--lambda", "4"], "--lambda"),
    "missing config file": (["--config", "no-such-file.toml"], "no-such-file.toml"),
    "unknown preset": (["--preset", "fast"], "--preset"),
    "preset's correction at another angle": (["--preset", "accurate", "--contact-angle", "2pi/3"],
                                             "correction set by --preset accurate"),
    "preset's edge_far in a narrow tube": (["--preset", "accurate", "--r-s", "0.4", "--r-c", "1"],
                                           "edge_far set by --preset accurate"),
}


@pytest.mark.parametrize("args, expected", BAD_ARGS.values(), ids=BAD_ARGS.keys())
def test_bad_input_is_one_line_exit_2(tmp_path, args, expected, assert_one_line_error):
    proc = run_sqfilm(["equilibrium", *args, "--json"], tmp_path)
    assert_one_line_error(proc, expected)
    assert proc.stdout == ""


def test_unknown_key_in_config_file_is_one_line_exit_2(tmp_path):
    (tmp_path / "bad.toml").write_text("lam = 4\nradius = 2.0\n")
    proc = run_sqfilm(["equilibrium", "--config", "bad.toml"], tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("sqfilm: error: ")
    assert "'radius'" in lines[0] and "bad.toml" in lines[0]


def test_invalid_value_in_config_file_is_one_line_exit_2(tmp_path):
    (tmp_path / "bad.toml").write_text('[sqfilm]\nlam = 7\n')
    proc = run_sqfilm(["equilibrium", "--config", "bad.toml"], tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == ["sqfilm: error: bad.toml: lam must be an even integer between 2 and 40, got 7"]


def test_malformed_config_file_is_one_line_exit_2(tmp_path):
    (tmp_path / "bad.toml").write_text("lam = = 4\n")
    proc = run_sqfilm(["equilibrium", "--config", "bad.toml"], tmp_path)
    assert proc.returncode == 2
    assert len(proc.stderr.splitlines()) == 1 and "not valid TOML" in proc.stderr


def test_no_command_is_one_line_exit_2(tmp_path):
    proc = run_sqfilm([], tmp_path)
    assert proc.returncode == 2
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith("sqfilm: error: ")


def test_help_exits_0(tmp_path):
    proc = run_sqfilm(["equilibrium", "--help"], tmp_path)
    assert proc.returncode == 0
    assert "--attached" in proc.stdout and "--z0" in proc.stdout


# ---------------------------------------------------------------------- good input, in-process
def disk_mesh(radius=4.0, rings=4, sectors=16, height=5.0):
    """A flat-ish disk: centre vertex plus rings of vertices, fan + quad-strip triangles."""
    vertices = [(0.0, 0.0, height)]
    for i in range(1, rings + 1):
        r = radius * i / rings
        for j in range(sectors):
            t = 2 * math.pi * j / sectors
            vertices.append((r * math.cos(t), r * math.sin(t), height + 0.1 * r * math.cos(t)))
    faces = []
    for j in range(sectors):
        faces.append((0, 1 + j, 1 + (j + 1) % sectors))
    for i in range(1, rings):
        a, b = 1 + (i - 1) * sectors, 1 + i * sectors
        for j in range(sectors):
            k = (j + 1) % sectors
            faces.append((a + j, b + j, b + k))
            faces.append((a + j, b + k, a + k))
    return np.array(vertices), np.array(faces)


@pytest.fixture
def fake_core(monkeypatch):
    """Replace ``sqfilm.equilibrium`` by a stand-in recording its calls."""
    calls = []
    module = types.ModuleType("sqfilm.core.equilibria")
    behaviour = {"converged": True, "raise": None}

    def equilibrium(cfg, centre=None, R=None, attached=None):
        calls.append({"cfg": cfg, "centre": np.array(centre), "R": np.array(R), "attached": attached})
        if behaviour["raise"] is not None:
            raise behaviour["raise"]
        vertices, faces = disk_mesh()
        return EquilibriumResult(
            area=50.2655, dp=0.0, Fn=[0.0, 0.0, 0.1], Fp=[0.0, 0.0, -0.05], taun=[0, 0, 0],
            taup=np.zeros(3), volume_lower=cfg.target_volume, contact_length=0.0,
            n_vertices=len(vertices), n_faces=len(faces), iterations=3, seconds=0.01,
            attached=bool(attached), converged=behaviour["converged"],
            reason="converged" if behaviour["converged"] else "max iterations",
            vertices=vertices, faces=faces,
        )

    module.equilibrium = equilibrium
    monkeypatch.setitem(sys.modules, "sqfilm.core.equilibria", module)
    return types.SimpleNamespace(calls=calls, behaviour=behaviour)


def test_json_output_has_the_spec_keys(fake_core, capsys):
    code = cli.main(["equilibrium", "--lam", "2", "--z0", "4.5", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(out)
    assert set(data) == SPEC_KEYS | {"attached", "converged", "reason"}
    assert data["Fn"] == [0.0, 0.0, 0.1] and isinstance(data["n_faces"], int)
    assert err == ""


def test_options_build_the_config_and_pose(fake_core, capsys):
    code = cli.main(["equilibrium", "--lam", "6", "--x0", "0.5", "--y0", "-0.5", "--z0", "4.5",
                     "--phi0", "pi/4", "--theta0", "0.1", "--psi0", "-0.25pi", "--edge", "0.05",
                     "--tol", "1e-10", "--seed", "4", "--method", "gradient", "--attached"])
    assert code == 0
    call = fake_core.calls[-1]
    cfg = call["cfg"]
    assert cfg == Config(lam=6, x0=0.5, y0=-0.5, z0=4.5, phi0=math.pi / 4, theta0=0.1, psi0=-math.pi / 4,
                         edge=0.05, tol=1e-10, seed=4, method="gradient")
    np.testing.assert_array_equal(call["centre"], [0.5, -0.5, 4.5])
    np.testing.assert_allclose(call["R"], cfg.initial_rotation())
    assert call["attached"] is True
    assert "area" in capsys.readouterr().out


@pytest.mark.parametrize("flag, attached", [([], None), (["--attached"], True), (["--free"], False)])
def test_attached_and_free_flags(fake_core, capsys, flag, attached):
    assert cli.main(["equilibrium", *flag]) == 0
    assert fake_core.calls[-1]["attached"] is attached


def test_command_line_overrides_the_config_file(fake_core, capsys, tmp_path):
    path = tmp_path / "run.toml"
    path.write_text('[sqfilm]\nlam = 4\nz0 = 7.0\nphi0 = "pi/10"\n')
    assert cli.main(["equilibrium", "--config", str(path), "--z0", "4.5"]) == 0
    cfg = fake_core.calls[-1]["cfg"]
    assert (cfg.lam, cfg.z0) == (4, 4.5)
    assert cfg.phi0 == pytest.approx(math.pi / 10)


def test_a_preset_is_the_base_that_the_config_file_and_the_options_override(fake_core, capsys, tmp_path):
    """--preset accurate gives the preset's fields (correction on the refined mesh); a --config
    file's values override the preset's, and options override both."""
    assert cli.main(["equilibrium", "--preset", "accurate"]) == 0
    assert fake_core.calls[-1]["cfg"] == Config(correction=True, grading=0.2, edge_far=0.5, curvature_angle=0.15)
    path = tmp_path / "run.toml"
    path.write_text("grading = 0.3\ncurvature_angle = 0.2\n")
    assert cli.main(["equilibrium", "--preset", "accurate", "--config", str(path), "--curvature-angle", "0.1",
                     "--correction", "off"]) == 0
    cfg = fake_core.calls[-1]["cfg"]
    assert (cfg.correction, cfg.grading, cfg.edge_far, cfg.curvature_angle) == (False, 0.3, 0.5, 0.1)
    assert cli.main(["equilibrium", "--preset", "default"]) == 0
    assert fake_core.calls[-1]["cfg"] == Config()


def test_an_error_names_the_preset_only_for_the_values_it_set(capsys):
    """A bad combination is blamed on --preset only where the preset supplied the value: with
    --correction on typed, the same error names no preset."""
    assert cli.main(["equilibrium", "--preset", "accurate", "--correction", "on", "--contact-angle", "1.0"]) == 2
    err = capsys.readouterr().err
    assert "correction is only for contact_angle" in err and "--preset" not in err


def test_solver_failure_is_one_line_exit_1(fake_core, capsys):
    fake_core.behaviour["raise"] = RuntimeError("no attached equilibrium:\nthe contact loop collapsed")
    assert cli.main(["equilibrium", "--json"]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == ["sqfilm: error: no attached equilibrium: the contact loop collapsed"]


def test_unconverged_equilibrium_is_reported_with_exit_1(fake_core, capsys):
    fake_core.behaviour["converged"] = False
    assert cli.main(["equilibrium", "--json"]) == 1
    out, err = capsys.readouterr()
    assert json.loads(out)["converged"] is False
    assert len(err.splitlines()) == 1 and "did not converge" in err


def test_png_option_writes_a_picture(fake_core, capsys, tmp_path):
    path = tmp_path / "film.png"
    assert cli.main(["equilibrium", "--z0", "4.5", "--png", str(path)]) == 0
    assert path.stat().st_size > 1000


def test_bad_input_never_reaches_the_core(fake_core, capsys):
    assert cli.main(["equilibrium", "--lam", "3"]) == 2
    assert fake_core.calls == []


def test_negative_values_may_follow_their_option(fake_core, capsys):
    assert cli.main(["equilibrium", "--x0", "-1e-2", "--y0", "-.5", "--phi0", "-pi/4", "--psi0", "-0.25pi"]) == 0
    cfg = fake_core.calls[-1]["cfg"]
    assert (cfg.x0, cfg.y0) == (-0.01, -0.5)
    assert cfg.phi0 == pytest.approx(-math.pi / 4) and cfg.psi0 == pytest.approx(-math.pi / 4)
