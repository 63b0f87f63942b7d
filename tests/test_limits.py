"""Every parameter has a physical range, checked in one place for every source of a value (an option,
a TOML file, ``Config(...)``, the config stored in a run file) and stated in ``--help``, in
Config's docstring and in docs/model.md; the work a command asks for (the film mesh, the poses of
a probe, the runs of a sweep) is estimated and refused before any is done; the library's entry
points refuse arguments of the wrong type or shape with the same messages."""

import hashlib
import math
import os
import time
from pathlib import Path

import numpy as np
import pytest

import sqfilm
from sqfilm import cli
from sqfilm.core.config import MAX_FACES, PARAMETERS, Config, check_field, estimated_faces, parameter_table

ROOT = Path(__file__).resolve().parents[1]


def one_line_exit_2(capsys, code, *words):
    out, err = capsys.readouterr()
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("sqfilm: error: "), err
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0][len("sqfilm: error: "):]


@pytest.fixture
def no_work(monkeypatch):
    from sqfilm.cli import sweep as sweep_command
    from sqfilm.core import equilibria
    from sqfilm.engine import fall, probe
    from sqfilm.studies import sweep

    def work(*args, **kwargs):
        raise AssertionError("work started although the input should have been refused first")

    for module, name in ((equilibria, "equilibrium"), (equilibria, "virtual_work"), (probe, "probe"),
                         (fall, "simulate"), (fall, "resume"), (sweep, "run_sweep")):
        monkeypatch.setattr(module, name, work)
    monkeypatch.setattr(sweep_command, "physical_memory", lambda: 16e9)  # the same verdicts on any machine


# ---------------------------------------------------------------------- the ranges
NUMERIC = [p for p in PARAMETERS if p.kind in ("real", "int", "even")]


@pytest.mark.parametrize("param", NUMERIC, ids=[p.name for p in NUMERIC])
def test_each_bound_holds_at_its_edge(param):
    """The bounds themselves are accepted; the nearest values outside (the next float, or the next
    integer of the kind) are refused with one line naming the field and the whole range."""
    for inside in (param.low, param.high):
        value = int(inside) if param.kind != "real" else float(inside)
        assert check_field(param.name, value) == value
    if param.kind == "real":
        outside = (math.nextafter(float(param.low), -math.inf), math.nextafter(float(param.high), math.inf))
    else:
        step = 2 if param.kind == "even" else 1
        outside = (int(param.low) - step, int(param.high) + step)
    for value in outside + (float("nan"), float("inf"), "1", True, None if not param.optional else "x"):
        with pytest.raises(ValueError) as excinfo:
            check_field(param.name, value)
        message = str(excinfo.value)
        assert message.startswith(f"{param.name} must be {param.bounds_text()}") and "\n" not in message


def test_integer_limits_fit_the_core():
    """The C++ SolverOptions holds max_iterations in an int, multiplied by 20 for the gradient
    method, and the seed in a uint64: the largest values allowed pass into the core and stay
    positive; one more is refused before it (a pybind11 TypeError traceback before)."""
    native = pytest.importorskip("sqfilm._core")
    high = next(p for p in PARAMETERS if p.name == "max_solver_iterations").high
    assert 20 * high < 2**31 - 1
    options = native.SolverOptions()
    options.max_iterations = int(high)
    options.seed = 2**63 - 1
    assert options.max_iterations == high and options.seed == 2**63 - 1
    with pytest.raises(ValueError, match=r"max_solver_iterations must be an integer between 1 and 100000, got 2147483648"):
        Config(max_solver_iterations=2**31)
    with pytest.raises(ValueError, match="seed"):
        Config(seed=2**63)


# ---------------------------------------------------------------------- the work a config asks for
@pytest.mark.parametrize("kw", [dict(), dict(edge=0.16), dict(edge=0.04), dict(r_c=8.0), dict(r_c=16.0, edge=0.2),
                                dict(lam=2, edge=0.5)], ids=str)
def test_the_mesh_estimate_is_within_a_third_of_the_core_mesh(kw):
    """estimated_faces against the free film the core builds for the config (its first film):
    measured 0.92-1.33 over 1000-630000 faces; asserted within [0.85, 1.4]."""
    native = pytest.importorskip("sqfilm._core")
    from sqfilm.core import equilibria

    cfg = Config(**kw)
    obj = equilibria.make_object(cfg, cfg.initial_centre(), cfg.initial_rotation())
    film = native.Film.make_free(native.Cylinder(cfg.r_c, cfg.h), obj, cfg.flat_height_above, cfg.target_volume,
                                 equilibria.sizing(cfg))
    assert 0.85 <= cfg.estimated_faces / film.n_faces <= 1.4, (cfg.estimated_faces, film.n_faces)


def test_a_mesh_too_large_is_refused_before_it_is_built(capsys, no_work):
    """A tube of radius 100 meshed at 0.05 everywhere would be 20 million faces: one line naming
    r_c, edge and edge_far and the limit, at once (it hung before, building the mesh)."""
    assert estimated_faces(100.0, 1.0, 0.05, 0.05) > 10 * MAX_FACES
    t0 = time.perf_counter()
    message = one_line_exit_2(capsys, cli.main(["equilibrium", "--r-c", "100", "--edge", "0.05", "--edge-far", "0.05"]),
                              "faces", "r_c", "edge", "edge_far", str(MAX_FACES))
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(ValueError) as excinfo:
        Config(r_c=100, edge=0.05, edge_far=0.05)
    assert str(excinfo.value) == message  # one validation path: the same words from Python
    assert Config(edge=0.005).estimated_faces < MAX_FACES  # the finest edge at the default tube is allowed


HANGS_AND_TRACEBACKS = {
    # what once hung, overflowed or printed a traceback: now one line naming the parameter, at once
    "r_c 1000 at edge 0.2": (["equilibrium", "--lam", "2", "--edge", "0.2", "--r-c", "1000"], "r_c"),
    "jiggle 1e308": (["equilibrium", "--jiggle", "1e308"], "jiggle"),
    "h 1e308": (["equilibrium", "--h", "1e308"], "h must be"),
    "grad_tol 1e308": (["equilibrium", "--grad-tol", "1e308"], "grad_tol"),
    "epsilon 1e308": (["run", "--epsilon", "1e308", "--out", "r.h5"], "epsilon"),
    "bond 1e308": (["equilibrium", "--bond", "1e308"], "bond"),
    "r_c 1e300": (["equilibrium", "--r-c", "1e300"], "r_c"),
    "dz 5e-324": (["probe", "--z-from", "6.2", "--z-to", "3", "--dz", "5e-324", "--out", "p.h5"], "--dz"),
    "10^9 random runs": (["sweep", "random", "--n", "1000000000", "--out", "sw"], "--n"),
    "2^31 iterations": (["run", "--max-solver-iterations", "2147483648", "--out", "r.h5"], "max_solver_iterations"),
    "2^31 iterations in TOML": (["run", "--config", "big.toml", "--out", "r.h5"], "big.toml"),
    "workers beyond memory": (["sweep", "random", "--n", "64", "--workers", "64", "--edge", "0.005", "--out", "sw"],
                              "--workers"),
}


@pytest.mark.parametrize("argv, word", HANGS_AND_TRACEBACKS.values(), ids=HANGS_AND_TRACEBACKS.keys())
def test_unbounded_values_are_refused_at_once(tmp_path, monkeypatch, capsys, no_work, argv, word):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "big.toml").write_text("max_solver_iterations = 2147483648\n")
    t0 = time.perf_counter()
    one_line_exit_2(capsys, cli.main(argv), word)
    assert time.perf_counter() - t0 < 5.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.toml"]


def test_resume_refuses_an_override_out_of_range_and_leaves_the_file(tmp_path, monkeypatch, capsys, no_work):
    """`run --resume RUN.h5 --max-solver-iterations 2147483648`: exit 2, the file's bytes and mtime
    unchanged (before: a TypeError traceback after its status had been rewritten)."""
    from sqfilm.io.h5io import TrajectoryWriter

    monkeypatch.chdir(tmp_path)
    w = TrajectoryWriter(tmp_path / "run.h5", Config(), kind="run")
    w.close("stopped")
    before = (hashlib.sha256((tmp_path / "run.h5").read_bytes()).hexdigest(), (tmp_path / "run.h5").stat().st_mtime_ns)
    one_line_exit_2(capsys, cli.main(["run", "--resume", "run.h5", "--max-solver-iterations", "2147483648"]),
                    "max_solver_iterations")
    after = (hashlib.sha256((tmp_path / "run.h5").read_bytes()).hexdigest(), (tmp_path / "run.h5").stat().st_mtime_ns)
    assert after == before


# ---------------------------------------------------------------------- where the ranges are stated
def _run_parser():
    import argparse

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices["run"]


def test_help_states_every_range_and_unit():
    """Each Config option's help of `sqfilm run` holds its allowed range and its unit, from the one
    table (PARAMETERS)."""
    helps = {a.dest[4:]: a.help for a in _run_parser()._actions if a.dest.startswith("cfg_")}
    assert set(helps) == {p.name for p in PARAMETERS}
    for p in PARAMETERS:
        assert p.bounds_text() in helps[p.name], p.name
        if p.unit:
            assert f"[{p.unit}]" in helps[p.name], p.name
        assert f"default {p.default_text()}" in helps[p.name], p.name
    text = _run_parser().format_help()
    assert "between 2 and 40" in " ".join(text.split()) and "--force" in text


def test_the_docs_and_the_docstring_hold_the_same_table():
    """docs/model.md holds parameter_table() verbatim (regenerate it from there when a range
    changes), and Config's docstring every field's range."""
    model = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    assert parameter_table() in model
    for p in PARAMETERS:
        assert p.range_text() in Config.__doc__, p.name


# ---------------------------------------------------------------------- config files
@pytest.mark.parametrize("text, argv, words", [
    ("z0 = inf\n", ["probe", "--z-from", "6.2", "--z-to", "5", "--dz", "0.1", "--out", "p.h5"], ("c.toml", "z0")),
    ("lam = 3\n", ["equilibrium", "--lam", "4"], ("c.toml", "lam must be")),
    ('lam = "10"\n', ["equilibrium"], ("c.toml", "lam")),
    ("edge = [0.1]\n", ["equilibrium"], ("c.toml", "edge")),
    ("[sqfilm]\njiggle = 1e308\n", ["equilibrium", "--jiggle", "0"], ("c.toml", "jiggle")),
], ids=["inf overridden by --z-from", "overridden by --lam", "a string", "a list", "overridden by --jiggle"])
def test_every_value_of_a_config_file_is_checked(tmp_path, monkeypatch, capsys, no_work, text, argv, words):
    """Even a value an option overrides is checked (a bad file is a bad file), and the line names it."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "c.toml").write_text(text)
    one_line_exit_2(capsys, cli.main([*argv, "--config", "c.toml"]), *words)


@pytest.mark.parametrize("make, words", [
    (lambda p: p.write_bytes(bytes(range(256)) * 4), ("c.toml", "not UTF-8")),
    (lambda p: p.mkdir(), ("c.toml", "directory")),
    (lambda p: os.mkfifo(p), ("c.toml", "not a regular file")),
    (lambda p: p.write_bytes(b"# " + b"x" * (1 << 21)), ("c.toml", "bytes")),
    (lambda p: p.symlink_to("/dev/zero"), ("c.toml", "not a regular file")),
], ids=["binary", "directory", "named pipe", "2 MB", "/dev/zero"])
def test_a_config_that_is_not_a_config_file_is_named_at_once(tmp_path, monkeypatch, capsys, no_work, make, words):
    """Binary, a directory, a pipe (which would block a reader), a huge file, an endless device:
    one line naming the file, within seconds."""
    monkeypatch.chdir(tmp_path)
    make(tmp_path / "c.toml")
    t0 = time.perf_counter()
    one_line_exit_2(capsys, cli.main(["equilibrium", "--config", "c.toml"]), *words)
    assert time.perf_counter() - t0 < 5.0


# ---------------------------------------------------------------------- the Python API
def test_python_entry_points_refuse_bad_arguments_with_the_cli_messages():
    """Config, equilibrium, virtual_work, simulate, probe and descent_poses refuse a wrong type or
    shape at the boundary (before any core call): the same message as the command line for a
    value, a TypeError naming what to pass for a config that is not one."""
    with pytest.raises(ValueError) as excinfo:
        Config(max_solver_iterations=2**31)
    assert str(excinfo.value) == "max_solver_iterations must be an integer between 1 and 100000, got 2147483648"
    cfg = Config(z0=4.5)
    calls = {
        "equilibrium": lambda **kw: sqfilm.equilibrium(**{"cfg": cfg, **kw}),
        "virtual_work": lambda **kw: sqfilm.virtual_work(**{"cfg": cfg, **kw}),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match="attached must be None"):
            call(attached="yes")
        with pytest.raises(ValueError, match=r"R must be a 3x3 rotation matrix, got shape \(9,\)"):
            call(R=np.eye(3).ravel())
        with pytest.raises(ValueError, match=r"centre must be 3 finite numbers .*shape \(1, 3\)"):
            call(centre=[[0.0, 0.0, 4.5]])
        with pytest.raises(ValueError, match="centre must be 3 finite numbers"):
            call(centre=[0.0, float("nan"), 4.5])
        for bad in ({"lam": 10}, None, "lam = 10"):
            with pytest.raises(TypeError, match="cfg must be a sqfilm.Config"):
                call(cfg=bad)
    for bad in ({"lam": 10}, None):
        with pytest.raises(TypeError, match="cfg must be a sqfilm.Config"):
            sqfilm.simulate(bad, progress=False)
        with pytest.raises(TypeError, match="cfg must be a sqfilm.Config"):
            sqfilm.probe(bad, [])
    with pytest.raises(ValueError, match="poses must be"):
        sqfilm.probe(cfg, [(np.zeros(3), np.eye(3).ravel())])
    with pytest.raises(ValueError, match="dz must be a number between"):
        sqfilm.descent_poses(Config(), 6.2, 5.0, 5e-324)
    with pytest.raises(ValueError, match="poses"):
        sqfilm.descent_poses(Config(), 6.2, 1.8, 1e-5)
