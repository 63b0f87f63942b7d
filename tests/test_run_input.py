"""``sqfilm run`` with bad input: for every Config field that has an option of ``run``, a value of the
wrong type and out-of-range values are refused with exit code 2 and one line on stderr naming the
option or the field, before any output file is written. The cases run in-process through
``sqfilm.cli.main`` (fast); one runs through the real entry point in a subprocess."""

import argparse
import re
import subprocess
import sys

import pytest

from sqfilm import cli
from sqfilm.core.config import Config

WRONG_TYPE = "abc"

#: Out-of-range (or otherwise refused) values of each field, as typed on the command line. Every
#: field is also tried with WRONG_TYPE. Defaults elsewhere: lam 10, r_s 1, r_c 4, h 10, edge 0.08.
OUT_OF_RANGE = {
    "lam": ["3", "0", "42", "2.5"],           # odd, too small, too large, not an integer
    "r_s": ["0", "-1", "2"],                  # r_s must be < r_c/2
    "axes": ["1,1", "0,1,1", "1,x,1", "2.5,1,1", "1,1,0.1"],  # three, positive, numbers, < r_c/2, >= 2 edge
    "lam_h": ["1.5", "41", "nan"],
    "lam_v": ["1.9", "inf"],
    "r_c": ["0", "1.9"],                      # r_c must be > 2 r_s
    "h": ["0", "4"],                          # h must be > 4 r_s
    "films": ["0", "51", "1.5"],              # 1..50 films
    "bubble_length": ["1.5", "-2", "0"],      # at least 2 r_s
    "bond": ["0", "-1.95", "nan"],
    "gamma": ["0", "-0.5", "inf"],
    "epsilon": ["0", "-1e-3", "nan"],
    "d_c": ["0", "1"],                        # d_c must be < r_s
    "phi0": ["inf", "1+"],
    "theta0": ["nan", "pi*"],
    "psi0": ["-inf", "2pie"],
    "contact_angle": ["0", "180deg", "3.5", "60degrees"],  # outside 1deg..179deg, not an angle
    "x0": ["3.5", "nan"],                     # outside the cylinder
    "y0": ["-3.5"],
    "z0": ["20", "1.2", "5.0"],               # above the lid, through the base, through the film
    "edge": ["0.004", "0.6", "0"],
    "edge_far": ["0.05", "5"],                # below edge, above r_c/4
    "grading": ["0", "20"],
    "correction": ["maybe", "1"],
    "curvature_angle": ["-0.1", "2"],
    "tol": ["0", "1e-2", "1e-15"],
    "grad_tol": ["0", "-1e-7"],
    "seed": ["-1", "1.5", str(2**63)],
    "max_steps": ["0", "-5"],
    "max_solver_iterations": ["0", "2.5"],
    "jiggle": ["-0.1", "inf"],
    "method": ["bfgs", "Newton"],
    "snapshot_every": ["-1", "1.5"],
}

def _run_parser() -> argparse.ArgumentParser:
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices["run"]


def run_flags() -> dict:
    """Config field -> its option of ``sqfilm run`` (``dest="cfg_<field>"``, see sqfilm.cli.options.add_option)."""
    return {action.dest[4:]: action.option_strings[0] for action in _run_parser()._actions
            if action.dest.startswith("cfg_")}


FLAGS = run_flags()
CASES = []
for _field, _flag in FLAGS.items():
    for _value in [WRONG_TYPE] + OUT_OF_RANGE.get(_field, []):
        CASES.append(pytest.param(_field, _flag, _value, id=f"{_flag}={_value}"))


def names(line: str, field: str, flag: str) -> bool:
    """Whether the error line names the option (``--r-s``) or the field (``r_s``) as a word."""
    return any(re.search(rf"(?<![\w-]){re.escape(word)}(?![\w-])", line) for word in (flag, field))


@pytest.fixture
def one_step_runs(monkeypatch):
    """A guard: should bad input get through to the fall, it stops after one step (one equilibrium)
    instead of running a whole fall; the test then fails on the exit code and the file written."""
    from sqfilm.engine import fall as module

    real = module.simulate

    def simulate(cfg, *args, **kwargs):
        return real(cfg.replace(max_steps=1), *args, **kwargs)

    monkeypatch.setattr(module, "simulate", simulate)


@pytest.mark.parametrize("field, flag, value", CASES)
def test_bad_value_is_one_line_exit_2_and_writes_nothing(tmp_path, monkeypatch, capsys, one_step_runs,
                                                         field, flag, value):
    """`sqfilm run <flag> <bad value> --out run.h5`: exit 2, nothing on stdout, exactly one line
    'sqfilm: error: ...' on stderr naming the option or the field, and no run.h5 (nor run.png)."""
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", flag, value, "--out", "run.h5", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("sqfilm: error: ")
    assert names(lines[0], field, flag), lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_every_config_field_is_an_option_of_run():
    """README: every Config field is an option of `sqfilm run` (a new field needs one)."""
    assert set(FLAGS) == set(Config.field_names())


def test_every_run_option_has_bad_values():
    """Each Config field with an option of `run` has out-of-range cases here (WRONG_TYPE is tried for
    all), and the table names no field that Config does not have."""
    assert set(FLAGS) <= set(OUT_OF_RANGE), sorted(set(FLAGS) - set(OUT_OF_RANGE))
    assert set(OUT_OF_RANGE) <= set(Config.field_names()), sorted(set(OUT_OF_RANGE) - set(Config.field_names()))
    assert all(OUT_OF_RANGE[field] for field in FLAGS)


def test_bad_value_in_config_file_is_one_line_exit_2(tmp_path, monkeypatch, capsys, one_step_runs):
    """A bad value from --config FILE.toml: exit 2, one line naming the file and the field, no run.h5."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.toml").write_text("[sqfilm]\nlam = 7\n")
    code = cli.main(["run", "--config", "bad.toml", "--out", "run.h5", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.splitlines() == ["sqfilm: error: bad.toml: lam must be an even integer between 2 and 40, got 7"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_real_entry_point_behaves_the_same(tmp_path, assert_one_line_error):
    """`python -m sqfilm run --lam 3 --out run.h5` (a real process): exit 2, one line naming lam,
    nothing on stdout, no run.h5."""
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "run", "--lam", "3", "--out", "run.h5"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert_one_line_error(proc, "lam")
    assert proc.stdout == ""
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------- the start height of a tilted object
def _run(tmp_path, *args):
    return subprocess.run([sys.executable, "-m", "sqfilm", "run", *args, "--edge", "0.25", "--max-steps", "2",
                           "--quiet"], capture_output=True, text=True, cwd=tmp_path, timeout=300)


def test_a_tilted_object_without_z0_starts_above_the_film(tmp_path):
    """`sqfilm run --lam 10 --phi0 0.2pi` (no --z0): the default 6.2 would put the tilted cube's
    lowest point below the free film (4.8949 < 4.9237), so z0 is raised until that point is 0.1
    above the film (to the 1e-6 the stored z0 is rounded to), a note on stderr says so, and the
    run starts (exit 0); the stored config has the raised z0."""
    from sqfilm.io.h5io import load

    proc = _run(tmp_path, "--lam", "10", "--phi0", "0.2pi", "--out", "tilted.h5")
    assert proc.returncode == 0, proc.stderr
    assert "note: z0 = 6.32874 (the default 6.2 raised" in proc.stderr
    cfg = Config.from_dict(load(tmp_path / "tilted.h5")["config"])
    z_min, _ = cfg.initial_z_extent()
    assert z_min - cfg.flat_height_above == pytest.approx(0.1, abs=1e-6)
    assert "from z0 = 6.32874" in proc.stdout


def test_a_flat_object_keeps_the_default_start(tmp_path):
    """The flat cube already starts 0.18 above the film: z0 stays 6.2 and nothing is said."""
    from sqfilm.io.h5io import load

    proc = _run(tmp_path, "--lam", "10", "--out", "flat.h5")
    assert proc.returncode == 0, proc.stderr
    assert "note" not in proc.stderr
    assert load(tmp_path / "flat.h5")["config"]["z0"] == 6.2


def test_a_tilted_object_that_fits_in_no_bubble_is_told_so(tmp_path, assert_one_line_error):
    """Three films in the default tube: bubbles 2.5 long between the films' planes (2.46-2.61
    between their flat sides), and the cube tilted by (0.928, 0.034, -0.284) is 2.654 tall, so no
    z0 starts it clear of every film. The one line says so (naming z0 and the object's height),
    exit 2, no note that a default was raised (the foam's default start is already the highest the
    tube allows), no file. The same tilt by 0.3 about x alone (2.37 tall) fits below the top film:
    the line gives that range."""
    proc = _run(tmp_path, "--lam", "10", "--films", "3", "--phi0", "0.928", "--theta0", "0.034", "--psi0",
                "-0.284", "--out", "t.h5")
    assert_one_line_error(proc, "z0 cannot be chosen for the object to start clear of film 0")
    assert "the object, 2.654 tall in this orientation, fits in neither bubble next to film 0" in proc.stderr
    assert "note" not in proc.stderr
    assert not (tmp_path / "t.h5").exists()
    proc = _run(tmp_path, "--lam", "10", "--films", "3", "--phi0", "0.3", "--z0", "8.447", "--out", "t.h5")
    assert_one_line_error(proc, "z0 must be between 6.10956 and 6.35227 for the object to start clear of film 0")
    assert not (tmp_path / "t.h5").exists()


@pytest.mark.parametrize("given", ["option", "config file"])
def test_a_given_z0_is_never_raised(tmp_path, given, assert_one_line_error):
    """z0 = 6.2 given (as --z0 or in --config) for the tilted cube is kept, and refused as too low."""
    args = ["--z0", "6.2"] if given == "option" else ["--config", "c.toml"]
    (tmp_path / "c.toml").write_text("z0 = 6.2\n")
    proc = _run(tmp_path, "--lam", "10", "--phi0", "0.2pi", *args, "--out", "t.h5")
    assert_one_line_error(proc, "z0 must be > 6.22874")
    assert not (tmp_path / "t.h5").exists()
