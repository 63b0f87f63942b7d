"""Property-based tests (hypothesis) of the command line and of Config: random option sets with
random values (finite, huge, tiny, NaN, inf, text, wrong types), random TOML files and random
Config arguments each end in exit 0 with a valid result or a clean refusal (exit 2 with exactly one
line ``sqfilm: error: ...``; exit 1 only for a computation that failed), within a time bound, never
with a traceback or an internal error, and never with a changed file that is not the command's
own output. After a refusal no file has changed and none has appeared.

Deterministic and bounded for CI: derandomized (examples derived from the test itself, no example
database), a fixed number of examples each. Most examples run the commands in-process with
stand-ins for the expensive solves (the properties are about input handling; the stand-ins write
through the real run-file writer); ``test_random_equilibria_reach_the_real_core`` runs the real
core on coarse meshes."""

import contextlib
import hashlib
import os
import signal
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, event, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from sqfilm import cli  # noqa: E402
from sqfilm.core.config import MAX_FACES, PARAMETERS, Config  # noqa: E402
from sqfilm.core.results import EquilibriumResult  # noqa: E402
from sqfilm.core.status import RunStatus, Status  # noqa: E402
from sqfilm.io.recorder import Trajectory  # noqa: E402

#: Per example: a command that takes longer than this has hung (the stand-ins answer in milliseconds).
TIME_BOUND = 30.0
CLI_EXAMPLES = 100
CONFIG_EXAMPLES = 400

PROFILE = dict(derandomize=True, database=None, deadline=None, print_blob=False,
               suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                      HealthCheck.data_too_large])

# ---------------------------------------------------------------------- values, as typed
FINITE = st.one_of(st.integers(-10, 10**6).map(str),
                   st.floats(-1e3, 1e3, allow_nan=False).map(repr),
                   st.sampled_from(["0.08", "0.2", "0.5", "2", "4", "6.2", "10", "0.3pi", "pi/4", "-0.25pi", "1e-7"]))
HUGE = st.sampled_from(["1e308", "-1e308", "1e300", str(2**31), str(2**63), str(2**64), "9" * 40, "1e4300"])
TINY = st.sampled_from(["5e-324", "1e-300", "-0.0", "0", "1e-15", "-5e-324"])
SPECIAL = st.sampled_from(["nan", "inf", "-inf", "NaN", "+inf", "infinity"])
TEXT = st.one_of(st.sampled_from(["abc", "", " ", "1+", "pi*", "2pie", "1e", "0x10", "１２", "--", "-", "é", "\t",
                                  "__import__('os')", "1,5", "9" * 5000]),
                 st.text(max_size=12))
VALUE = st.one_of(FINITE, HUGE, TINY, SPECIAL, TEXT)

#: Values near each field's default (mostly valid, so that many command lines get through to
#: the command's work and its outputs).
TYPICAL = {
    "lam": st.sampled_from([2, 4, 6, 10, 20, 40]), "r_s": st.floats(0.8, 1.2), "r_c": st.floats(3.0, 8.0),
    "h": st.floats(8.0, 14.0), "bond": st.floats(0.5, 5.0), "gamma": st.floats(0.1, 2.0),
    "epsilon": st.floats(1e-4, 1e-2), "d_c": st.floats(0.01, 0.2), "phi0": st.floats(-3.0, 3.0),
    "theta0": st.floats(-3.0, 3.0), "psi0": st.floats(-3.0, 3.0), "x0": st.floats(-0.5, 0.5),
    "contact_angle": st.floats(0.5, 2.6),
    "y0": st.floats(-0.5, 0.5), "z0": st.floats(4.0, 7.5), "edge": st.floats(0.05, 0.5),
    "edge_far": st.floats(0.1, 0.9), "grading": st.floats(0.1, 2.0), "curvature_angle": st.floats(0.0, 1.0),
    "correction": st.booleans(), "tol": st.floats(1e-12, 1e-4),
    "grad_tol": st.floats(1e-10, 1e-4), "seed": st.integers(0, 2**63 - 1), "max_steps": st.integers(1, 10**4),
    "max_solver_iterations": st.integers(1, 10**4), "jiggle": st.floats(0.0, 0.5),
    "method": st.sampled_from(["newton", "gradient"]), "snapshot_every": st.integers(0, 100),
    "films": st.integers(1, 6), "bubble_length": st.floats(2.0, 8.0),
    "axes": st.tuples(*[st.floats(0.3, 1.5)] * 3).map(lambda t: ",".join(f"{x:.3f}" for x in t)),
    "lam_h": st.floats(2.0, 12.0), "lam_v": st.floats(2.0, 12.0),
}

#: Output paths of every kind: new, existing (someone's data), inside a file, in a missing
#: directory, a directory, a device, a name too long, the config file.
OUT = st.sampled_from(["out.h5", "victim.h5", "notes.txt", "notes.txt/x.h5", "missing/x.h5", "adir", "/dev/null",
                       "n" * 300 + ".h5", "c.toml", "fig.png", "out.vtu", "out.ply", "out.md"])
OUT_DIR = st.sampled_from(["newdir", "adir", "notes.txt", "missing/d", "/dev/null", "n" * 300, "sweeps/shape"])
# half the time a fresh name, so that commands also get as far as writing it
OUT = st.one_of(st.just("out.h5"), OUT)
OUT_DIR = st.one_of(st.just("newdir"), OUT_DIR)


def _options(command: str) -> dict:
    """The command's options: flag -> 'flag' (store_true), 'value', ('field', name) for a Config
    field, or the list of its choices."""
    import argparse

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    options = {}
    for action in sub._actions:
        if not action.option_strings or action.option_strings[0] in ("-h", "--help"):
            continue
        flag = action.option_strings[0]
        if action.nargs == 0:
            options[flag] = "flag"
        elif action.choices is not None:
            options[flag] = list(action.choices)
        elif action.dest.startswith("cfg_"):
            options[flag] = ("field", action.dest[4:])
        else:
            options[flag] = "value"
    return options


COMMANDS = ("equilibrium", "probe", "run", "sweep", "export", "plot", "report")
OPTIONS = {name: _options(name) for name in COMMANDS}
POSITIONAL = {"sweep": st.sampled_from(["shape", "orientation", "position", "random", "shapes"]),
              "export": st.sampled_from(["snap.h5", "victim.h5", "notes.txt", "missing.h5", "adir"]),
              "plot": st.sampled_from(["victim.h5", "sweeps", "notes.txt", "missing.h5"]),
              "report": st.sampled_from(["sweeps", "adir", "notes.txt", "missing"])}


@st.composite
def command_lines(draw):
    command = draw(st.sampled_from(COMMANDS))
    argv = [command]
    if command in POSITIONAL:
        argv.append(draw(POSITIONAL[command]))
    flags = sorted(OPTIONS[command])
    for flag in draw(st.lists(st.sampled_from(flags), max_size=4, unique=True)):
        kind = OPTIONS[command][flag]
        if kind == "flag":
            argv.append(flag)
        elif isinstance(kind, list):
            argv += [flag, draw(st.one_of(st.sampled_from(kind), TEXT))]
        elif isinstance(kind, tuple):
            argv += [flag, draw(st.one_of(TYPICAL[kind[1]].map(str), VALUE))]
        elif flag == "--out":
            argv += [flag, draw(OUT_DIR if command in ("plot", "sweep") else OUT)]
        elif flag in ("--config", "--resume"):
            argv += [flag, draw(st.sampled_from(["c.toml", "bad.toml", "victim.h5", "notes.txt", "missing.toml"]))]
        elif flag == "--select":
            argv += [flag, draw(st.sampled_from(["lam1*", "lam3", "*", "flat"]))]
        elif flag == "--png":
            argv += [flag, draw(OUT)]
        else:
            argv += [flag, draw(VALUE)]
    # most probes and runs need their required options to get past the parser
    if command == "probe" and draw(st.booleans()):
        for flag, default in (("--z-from", "6.2"), ("--z-to", "5.5"), ("--dz", "0.1"), ("--out", "out.h5")):
            if flag not in argv:
                argv += [flag, draw(st.one_of(st.just(default), VALUE))]
    if command == "run" and "--out" not in argv and "--resume" not in argv and draw(st.booleans()):
        argv += ["--out", draw(OUT)]
    if command in ("plot", "sweep") and "--out" not in argv and draw(st.booleans()):
        argv += ["--out", draw(OUT_DIR)]
    if command in ("run", "probe", "sweep"):
        argv.append("--quiet")
    return argv


# ---------------------------------------------------------------------- stand-ins for the solves
def _fake_result(cfg, attached):
    vertices = np.array([[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [0.0, 1.0, 5.0]])
    return EquilibriumResult(area=50.0, dp=0.0, Fn=[0.0, 0.0, 0.1], Fp=[0.0, 0.0, 0.0], taun=[0, 0, 0], taup=[0, 0, 0],
                             volume_lower=cfg.target_volume, contact_length=0.0, n_vertices=3, n_faces=1,
                             iterations=1, seconds=0.0, attached=bool(attached), converged=True, reason="converged",
                             vertices=vertices, faces=np.array([[0, 1, 2]]))


def _row(cfg, i):
    return {"step": i, "centre": cfg.initial_centre(), "R": cfg.initial_rotation(), "alpha": np.zeros(3),
            "Fn": np.zeros(3), "Fp": np.zeros(3), "taun": np.zeros(3), "taup": np.zeros(3), "area": 50.0, "dp": 0.0,
            "volume_lower": cfg.target_volume, "contact_length": 0.0, "seconds": 0.0, "attached": False,
            "n_vertices": 3, "solver_iterations": 1, "Fc": np.zeros(3), "tauc": np.zeros(3), "wall_reaction": 0.0,
            "base_reaction": 0.0, "film_state": np.zeros(cfg.films, np.int8),
            "film_height": np.full(cfg.films, 0.5 * cfg.h), "film_area": np.full(cfg.films, 50.0),
            "film_dp": np.zeros(cfg.films), "film_volume": np.full(cfg.films, cfg.target_volume),
            "film_contact_length": np.zeros(cfg.films), "film_Fn": np.zeros((cfg.films, 3)),
            "film_Fp": np.zeros((cfg.films, 3))}


@pytest.fixture
def stand_ins(monkeypatch):
    """The solves replaced by instant answers; run/probe still write their file through the real
    writer (so existing files, locks and --force behave as in a real run)."""
    from sqfilm.core import equilibria
    from sqfilm.engine import fall, probe
    from sqfilm.io.h5io import TrajectoryWriter
    from sqfilm.studies import sweep

    def write(cfg, out, kind, overwrite):
        traj = Trajectory(status=RunStatus(Status.DETACHED), events=[], rows=[_row(cfg, 0)])
        if out is not None:
            with TrajectoryWriter(out, cfg, kind=kind, overwrite=overwrite) as w:
                w.append(_row(cfg, 0))
                w.close("detached")
        return traj

    def simulate(cfg, out=None, progress=True, tracker=None, overwrite=False):
        Config.check_fall_start(cfg)
        return write(cfg, out, "run", overwrite)

    def resume(path, progress=True, **overrides):
        from sqfilm.engine.fall import RunFileError

        raise RunFileError(f"{path}: resumed by the stand-in")  # refused, untouched: a valid outcome

    def fake_probe(cfg, poses, out=None, progress=False, snapshot_every=0, tracker=None, overwrite=False):
        return write(cfg, out, "probe", overwrite)

    def run_sweep(kind, runs, directory, base=None, workers=None, scheduler=None, progress=False, on_row=None,
                  force=False):
        sweep.check_sweep_directory(directory, kind, force)
        return sweep.SweepResult(Path(directory), [], {})

    monkeypatch.setattr(equilibria, "equilibrium", lambda cfg, centre=None, R=None, attached=None:
                        _fake_result(cfg, attached))
    monkeypatch.setattr(fall, "simulate", simulate)
    monkeypatch.setattr(fall, "resume", resume)
    monkeypatch.setattr(probe, "probe", fake_probe)
    monkeypatch.setattr(sweep, "run_sweep", run_sweep)


# ---------------------------------------------------------------------- the world a command meets
def _world(root: Path) -> None:
    """Someone's files: two run files, a note, a config, a bad config, a directory, two sweeps."""
    from sqfilm.io.h5io import TrajectoryWriter

    cfg = Config()
    with TrajectoryWriter(root / "victim.h5", cfg, kind="run") as w:  # one row: nothing to draw (fast)
        w.append(_row(cfg, 0))
        w.close("stopped")
    with TrajectoryWriter(root / "snap.h5", cfg, kind="probe") as w:  # a snapshot to export
        w.append(_row(cfg, 0))
        w.snapshot(0, [[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [0.0, 1.0, 5.0]], [[0, 1, 2]])
    (root / "notes.txt").write_text("my notes\n")
    (root / "c.toml").write_text("lam = 2\nedge = 0.3\n")
    (root / "bad.toml").write_bytes(b"lam = \xff\xfe\n")
    (root / "adir").mkdir()
    (root / "sweeps" / "shape").mkdir(parents=True)
    (root / "sweeps" / "shape" / "sweep.json").write_text('{"kind": "shape", "base": {}, "runs": []}')


def _files(root: Path) -> dict:
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file():
            st_ = p.stat()
            out[str(p.relative_to(root))] = (hashlib.sha256(p.read_bytes()).hexdigest(), st_.st_mtime_ns)
    return out


def _own_outputs(argv) -> set:
    """The files a command may write when it succeeds (relative names; a directory's whole tree)."""
    own = set()
    for flag in ("--out", "--png"):
        if flag in argv and argv.index(flag) + 1 < len(argv):
            value = argv[argv.index(flag) + 1]
            own.add(value)
            if argv[0] == "run" and flag == "--out":
                own.add(str(Path(value).with_suffix(".png")))
    if argv[0] == "export":
        own.update(f"{Path(argv[1]).stem}_step0.{fmt}" for fmt in ("vtu", "ply", "obj"))
    if argv[0] == "report" and "--out" not in argv:
        own.add("docs/reproduction.md")
    return own


class _Hung(Exception):
    pass


@contextlib.contextmanager
def _time_bound(seconds: float):
    def alarm(signum, frame):
        raise _Hung(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _run_in(root: Path, argv, capsys):
    cwd = os.getcwd()
    os.chdir(root)
    try:
        with _time_bound(TIME_BOUND):
            t0 = time.perf_counter()
            code = cli.main(list(argv))
            elapsed = time.perf_counter() - t0
    finally:
        os.chdir(cwd)
    out, err = capsys.readouterr()
    return code, out, err, elapsed


def _assert_clean_outcome(argv, code, err, before, after):
    assert "Traceback" not in err and "internal error" not in err, (argv, err)
    lines = err.splitlines()
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith("sqfilm: error: "), (argv, err)
        assert after == before, (argv, "a refused command changed files", set(after) ^ set(before))
        return
    assert code in (0, 1), (argv, code, err)
    if code == 1:
        assert lines and lines[-1].startswith("sqfilm: "), (argv, err)
    else:
        assert not any(line.startswith("sqfilm: error") for line in lines), (argv, err)
    # An existing file changes only if it is one of the command's own outputs and --force was given
    # (or it is the run a --resume continues); everything else is as it was.
    own = _own_outputs(argv) if "--force" in argv else set()
    if argv[0] == "run" and "--resume" in argv:
        resumed = argv[argv.index("--resume") + 1]
        own |= {resumed, str(Path(resumed).with_suffix(".png"))}
    for name, print_ in before.items():
        if not any(name == o or name.startswith(o.rstrip("/") + "/") for o in own):
            assert after.get(name) == print_, (argv, name, "changed")


@settings(max_examples=CLI_EXAMPLES, **PROFILE)
@given(argv=command_lines())
def test_random_command_lines_end_cleanly(argv, stand_ins, capsys):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        _world(root)
        before = _files(root)
        code, out, err, elapsed = _run_in(root, argv, capsys)
        event(f"{argv[0]}: exit {code}")  # the mix of outcomes, with --hypothesis-show-statistics
        _assert_clean_outcome(argv, code, err, before, _files(root))
        assert not [p for p in root.rglob("*.part")], argv  # no temporary left behind


TOML_VALUE = st.one_of(st.integers(-2**70, 2**70), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                       st.text(max_size=8), st.lists(st.integers(0, 3), max_size=3),
                       st.dictionaries(st.sampled_from(["a", "b"]), st.integers(0, 3), max_size=2))


def _toml(value) -> str:
    import json
    import math

    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"


@settings(max_examples=CLI_EXAMPLES, **PROFILE)
@given(table=st.dictionaries(st.sampled_from([p.name for p in PARAMETERS] + ["radius", "lambda"]),
                             st.one_of(TOML_VALUE, st.sampled_from([2, 10, 0.08, 0.3, 6.2, "0.3pi", "newton"])),
                             max_size=5),
       sqfilm_table=st.booleans(), command=st.sampled_from(["equilibrium", "run", "probe"]))
def test_random_config_files_end_cleanly(table, sqfilm_table, command, stand_ins, capsys):
    """Random TOML tables (known and unknown keys, values of every TOML type): exit 0, or exit 2
    with one line naming the file."""
    lines = [f"{key} = {_toml(value)}" for key, value in table.items()]
    text = ("[sqfilm]\n" if sqfilm_table else "") + "\n".join(lines) + "\n"
    argv = {"equilibrium": ["equilibrium"], "run": ["run", "--out", "out.h5", "--quiet"],
            "probe": ["probe", "--z-from", "6.2", "--z-to", "5.5", "--dz", "0.1", "--out", "out.h5", "--quiet"]}[command]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        _world(root)
        (root / "random.toml").write_text(text)
        before = _files(root)
        code, out, err, elapsed = _run_in(root, [*argv, "--config", "random.toml"], capsys)
        event(f"exit {code}")
        _assert_clean_outcome(argv, code, err, before, _files(root))


# ---------------------------------------------------------------------- Config
CONFIG_VALUE = st.one_of(st.integers(-2**64, 2**64), st.floats(allow_nan=True, allow_infinity=True),
                         st.floats(-20, 20), st.integers(0, 50), st.booleans(), st.none(), st.text(max_size=6),
                         st.sampled_from(["0.3pi", "pi/4", "newton", "gradient", np.float64(0.1), np.int32(4),
                                          np.int64(2**40), [1.0], {"a": 1}, b"10", 1 + 2j]))


@settings(max_examples=CONFIG_EXAMPLES, **PROFILE)
@given(kwargs=st.dictionaries(st.sampled_from([p.name for p in PARAMETERS]), CONFIG_VALUE, max_size=6),
       typical=st.fixed_dictionaries({}, optional=TYPICAL))
def test_random_configs_are_valid_or_refused_in_one_line(kwargs, typical):
    """Config(**random) is either valid (every field within its range, the mesh within the limit,
    the object inside the tube) or a ValueError/TypeError of one line naming a field or the mesh;
    never another exception, never a value silently changed in kind."""
    t0 = time.perf_counter()
    kwargs = {**typical, **kwargs}
    try:
        cfg = Config(**kwargs)
    except (ValueError, TypeError) as exc:
        event(f"refused ({type(exc).__name__})")
        message = str(exc)
        assert "\n" not in message and message
        assert any(p.name in message for p in PARAMETERS) or "faces" in message or "object" in message, message
        return
    finally:
        assert time.perf_counter() - t0 < 1.0
    event("valid")
    for p in PARAMETERS:
        value = getattr(cfg, p.name)
        if value is None:
            assert p.optional, p.name
        elif p.kind in ("real", "angle"):
            assert isinstance(value, float) and np.isfinite(value), p.name
            if p.kind == "real":
                assert p.low <= value <= p.high, p.name
        elif p.kind in ("int", "even"):
            assert type(value) is int and p.low <= value <= p.high, p.name
        elif p.kind == "switch":
            assert type(value) is bool, p.name
        elif p.kind == "axes":
            assert type(value) is tuple and len(value) == 3, p.name
            assert all(type(x) is float and p.low <= x <= p.high for x in value), p.name
        else:
            assert value in p.choices
    assert cfg.estimated_faces <= MAX_FACES
    assert Config.from_dict(cfg.to_dict()) == cfg  # what a run file stores reads back as the same config


# ---------------------------------------------------------------------- the real core
@settings(max_examples=12, **PROFILE)
@example(lam="2", edge="0.4", z0="4.5", extra=[], must_solve=True)
@example(lam="10", edge="0.5", z0="6.2", extra=[["--free"]], must_solve=True)
@example(lam="4", edge="0.3", z0="5.2", extra=[["--attached"], ["--psi0", "pi/4"]], must_solve=True)
@given(lam=st.sampled_from(["2", "4", "10", "3", "abc"]), edge=st.sampled_from(["0.3", "0.4", "0.5", "0.6", "nan"]),
       z0=st.one_of(st.floats(3.2, 7.0).map(lambda z: f"{z:.3f}"), VALUE),
       extra=st.lists(st.sampled_from([["--free"], ["--attached"], ["--jiggle", "0.1"], ["--seed", "3"],
                                       ["--method", "gradient"], ["--max-solver-iterations", "5"],
                                       ["--x0", "0.5"], ["--psi0", "pi/4"]]), max_size=2),
       must_solve=st.just(False))
def test_random_equilibria_reach_the_real_core(lam, edge, z0, extra, must_solve, capsys):
    """The real solver on coarse meshes (edge 0.3 and up): a valid pose gives exit 0 with a JSON
    result of finite numbers or exit 1 for an equilibrium that did not converge (or an attached
    state that does not exist); anything else is refused in one line; always within the bound.
    The explicit examples (a sphere attached, a free cube, a turned lam = 4 attached) must solve."""
    import json

    pytest.importorskip("sqfilm._core")
    argv = ["equilibrium", "--lam", lam, "--edge", edge, "--z0", z0, "--json", *[t for e in extra for t in e]]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        before = _files(root)
        code, out, err, elapsed = _run_in(root, argv, capsys)
        _assert_clean_outcome(argv, code, err, before, _files(root))
        assert code == 0 or not must_solve, err
        if code == 0:
            result = json.loads(out)
            assert result["converged"] and result["n_faces"] > 0
            assert all(np.isfinite(result[k]).all() for k in ("area", "dp", "Fn", "Fp", "taun", "taup"))
        assert not any(root.iterdir())  # equilibrium without --png writes nothing
