"""The ``sqfilm`` command line: a thin shell over :mod:`sqfilm` (SPEC section 3).

Exit codes: 0 success, 1 solver failure (or an unconverged equilibrium), 2 bad input
(always one line ``sqfilm: error: ...`` on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from .angles import parse_angle
from .config import Config, read_toml

__all__ = ["main", "build_parser", "add_config_options", "add_pose_options", "add_fall_options",
           "config_from_args"]

PROG = "sqfilm"


class InputError(Exception):
    """Bad command-line input (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised to :func:`main` (no usage dump)."""

    def error(self, message: str):  # type: ignore[override]
        raise InputError(message)


def _angle(text: str) -> float:
    try:
        return parse_angle(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None


def _on_off(text: str) -> bool:
    if text in ("on", "off"):
        return text == "on"
    raise argparse.ArgumentTypeError(f"'{text}' is not on or off")


def _option(group, flag: str, field: str, kind: Callable, help: str, **kwargs) -> None:
    # default=None: only options given on the command line override the config file
    if "choices" not in kwargs:
        kwargs.setdefault("metavar", field.upper())
    group.add_argument(flag, dest=f"cfg_{field}", type=kind, default=None, help=help, **kwargs)


def add_config_options(parser: argparse.ArgumentParser) -> None:
    """The model, mesh and solver parameters of :class:`~sqfilm.Config`, and ``--config``."""
    parser.add_argument("--config", metavar="FILE.toml", default=None,
                        help="read parameters from a TOML file (options given here override it)")
    model = parser.add_argument_group("model")
    _option(model, "--lam", "lam", _int, "shape exponent λ, even, 2..40 (default 10)")
    _option(model, "--r-s", "r_s", _float, "object radius (default 1)")
    _option(model, "--r-c", "r_c", _float, "tube radius (default 4)")
    _option(model, "--h", "h", _float, "tube height (default 10)")
    _option(model, "--bond", "bond", _float, "Bond number (default 1.95)")
    _option(model, "--gamma", "gamma", _float, "surface tension (default 0.5)")
    _option(model, "--d-c", "d_c", _float, "critical separation for attachment (default 0.05)")
    mesh = parser.add_argument_group("mesh and solver")
    _option(mesh, "--edge", "edge", _float, "target edge length near the object (default 0.08)")
    _option(mesh, "--edge-far", "edge_far", _float, "target edge length far from it (default min(0.5, 5 edge))")
    _option(mesh, "--grading", "grading", _float,
            "distance from the object over which the target edge grows by one edge (default 0.267; "
            "a length, so that the mesh refines self-similarly with --edge)")
    _option(mesh, "--correction", "correction", _on_off,
            "correct area, dp, forces and torques of attached films for the leading error of the "
            "piecewise-linear film (on/off, default off)", metavar="on|off")
    _option(mesh, "--curvature-angle", "curvature_angle", _float,
            "refine where the film is strongly curved: largest turning across one edge, radians (default 0 = off)")
    _option(mesh, "--tol", "tol", _float, "relative area change for convergence (default 1e-9)")
    _option(mesh, "--grad-tol", "grad_tol", _float, "projected-gradient tolerance (default 1e-7)")
    _option(mesh, "--max-solver-iterations", "max_solver_iterations", _int,
            "solver iteration limit per equilibrium (default 200)")
    _option(mesh, "--jiggle", "jiggle", _float, "random vertex jiggle amplitude (default 0)")
    _option(mesh, "--seed", "seed", _int, "random seed (default 0)")
    _option(mesh, "--method", "method", str, "minimiser (default newton)", choices=("newton", "gradient"))


def add_pose_options(parser: argparse.ArgumentParser) -> None:
    """The object's (initial) pose: centre and the angles of ``R = Rz(psi0) Ry(theta0) Rx(phi0)``."""
    pose = parser.add_argument_group("pose (angles in radians or as 0.3pi, pi/4)")
    _option(pose, "--x0", "x0", _float, "centre x (default 0)")
    _option(pose, "--y0", "y0", _float, "centre y (default 0)")
    _option(pose, "--z0", "z0", _float, "centre z (default 6.2)")
    _option(pose, "--phi0", "phi0", _angle, "rotation about x (default 0)", metavar="ANGLE")
    _option(pose, "--theta0", "theta0", _angle, "rotation about y (default 0)", metavar="ANGLE")
    _option(pose, "--psi0", "psi0", _angle, "rotation about z (default 0)", metavar="ANGLE")


def add_fall_options(parser: argparse.ArgumentParser, title: str) -> None:
    """The parameters of the quasi-static fall itself (``run`` and ``sweep``)."""
    fall = parser.add_argument_group(title)
    _option(fall, "--epsilon", "epsilon", _float, "step factor: c <- c + epsilon F (default 1/(400 bond))")
    _option(fall, "--max-steps", "max_steps", _int, "stop a run after this many steps (default 5000)", metavar="N")
    _option(fall, "--snapshot-every", "snapshot_every", _int,
            "store the film mesh every N steps (default 0 = never)", metavar="N")


def config_from_args(args: argparse.Namespace) -> Config:
    """The Config of the parsed options: the ``--config`` file, overridden by given options."""
    values: dict = {}
    if getattr(args, "config", None) is not None:
        try:
            values.update(read_toml(args.config))
        except OSError as exc:
            raise InputError(f"cannot read config file {args.config}: {exc.strerror or exc}") from None
        except ValueError as exc:
            raise InputError(str(exc)) from None
    for key, value in vars(args).items():
        if key.startswith("cfg_") and value is not None:
            values[key[4:]] = value
    try:
        return Config.from_dict(values)
    except ValueError as exc:
        prefix = f"{args.config}: " if getattr(args, "config", None) is not None else ""
        raise InputError(prefix + str(exc)) from None


# ---------------------------------------------------------------------- sqfilm equilibrium
def _summary(result, cfg: Config) -> str:
    def vec(v) -> str:
        return "(" + ", ".join(f"{x:+.6f}" for x in v) + ")"

    state = "attached" if result.attached else "free"
    status = "converged" if result.converged else f"NOT converged ({result.reason})"
    return "\n".join([
        f"equilibrium at centre ({cfg.x0:g}, {cfg.y0:g}, {cfg.z0:g}), lam = {cfg.lam}: {state} film, {status}",
        f"  area           {result.area:.8f}",
        f"  dp             {result.dp:+.8f}",
        f"  volume_lower   {result.volume_lower:.8f}  (target {cfg.target_volume:.8f})",
        f"  contact_length {result.contact_length:.8f}",
        f"  Fn             {vec(result.Fn)}",
        f"  Fp             {vec(result.Fp)}",
        f"  taun           {vec(result.taun)}",
        f"  taup           {vec(result.taup)}",
        f"  mesh           {result.n_vertices} vertices, {result.n_faces} faces",
        f"  solver         {result.iterations} iterations, {result.seconds:.3f} s",
    ])


def _cmd_equilibrium(args: argparse.Namespace) -> int:
    cfg = config_from_args(args)
    try:  # lazy: the C++ core is needed only from here on
        from .equilibria import equilibrium
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None

    result = equilibrium(cfg, centre=cfg.initial_centre(), R=cfg.initial_rotation(), attached=args.attached)
    check = None
    if args.check_virtual_work:
        from .equilibria import virtual_work

        vw = virtual_work(cfg, centre=cfg.initial_centre(), R=cfg.initial_rotation(), attached=args.attached)
        scale = float(np.linalg.norm(vw.direct_force)) or 1.0
        check = {
            "force": vw.force.tolist(), "torque": vw.torque.tolist(),
            "force_difference": vw.force_difference.tolist(),
            "torque_difference": vw.torque_difference.tolist(),
            "relative_difference": float(max(np.linalg.norm(vw.force_difference),
                                             np.linalg.norm(vw.torque_difference)) / scale),
            "step": vw.step,
        }
    extrapolated = None
    if args.richardson is not None:
        from .equilibria import richardson

        try:
            extrapolated = richardson(cfg, centre=cfg.initial_centre(), R=cfg.initial_rotation(),
                                      attached=args.attached, levels=args.richardson, ratio=args.richardson_ratio)
        except ValueError as exc:
            raise InputError(str(exc)) from None
    if args.json:
        out = result.to_json_dict()
        if check is not None:
            out["virtual_work"] = check
        if extrapolated is not None:
            out["richardson"] = extrapolated.to_json_dict()
        print(json.dumps(out))
    else:
        print(_summary(result, cfg))
        if extrapolated is not None:
            x = extrapolated
            print(f"  richardson     edges {', '.join(f'{e:g}' for e in x.edges)} "
                  f"({', '.join(str(r.n_faces) for r in x.results)} faces), order {x.order:g}")
            for k in ("area", "dp"):
                print(f"    {k:<12} {x.values[k]:.8f} +- {x.errors[k]:.1e}")
            for k in ("Fn", "Fp", "taun", "taup"):
                v, e = x.values[k], x.errors[k]
                print(f"    {k:<12} ({', '.join(f'{a:+.6f}' for a in v)}) +- ({', '.join(f'{b:.1e}' for b in e)})")
        if check is not None:
            print(f"  virtual work   F = {np.round(check['force'], 6).tolist()}, "
                  f"tau = {np.round(check['torque'], 6).tolist()}, "
                  f"relative difference {check['relative_difference']:.2e}")
    if args.png is not None:
        from .plotting import plot_film, superquadric_outline

        outline = superquadric_outline(cfg.lam, cfg.r_s, cfg.initial_centre(), cfg.initial_rotation())
        title = f"lam = {cfg.lam}, z0 = {cfg.z0:g}, area = {result.area:.5f}"
        try:
            plot_film(result.vertices, result.faces, args.png, title=title, object_outline=outline)
        except OSError as exc:
            raise InputError(f"cannot write {args.png}: {exc.strerror or exc}") from None
    if not result.converged:
        print(f"{PROG}: warning: the equilibrium did not converge: {result.reason}", file=sys.stderr)
        return 1
    return 0


def _add_equilibrium(subparsers) -> None:
    p = subparsers.add_parser(
        "equilibrium",
        help="equilibrate the film for one fixed pose of the object",
        description="Equilibrate the film for one fixed pose of the object and report area, "
                    "pressure jump, forces and torques.",
    )
    add_config_options(p)
    add_pose_options(p)
    state = p.add_mutually_exclusive_group()
    state.add_argument("--attached", dest="attached", action="store_const", const=True, default=None,
                       help="the attached film, also where it is only metastable")
    state.add_argument("--free", dest="attached", action="store_const", const=False,
                       help="the free film")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--png", metavar="PATH", default=None, help="save a picture of the film")
    p.add_argument("--richardson", nargs="?", type=_int, const=2, default=None, metavar="LEVELS",
                   help="also solve at LEVELS (2, default, or 3) edges edge * ratio^k and print the Richardson "
                        "extrapolation at order 2 with an error estimate (key 'richardson' in --json; needs "
                        "--correction off)")
    p.add_argument("--richardson-ratio", type=_float, default=2.0, metavar="RATIO",
                   help="edge ratio between Richardson levels (default 2)")
    p.add_argument("--check-virtual-work", action="store_true",
                   help="also estimate force and torque as -dA/dpose at fixed volumes and report "
                        "the difference (key 'virtual_work' in --json)")
    p.set_defaults(handler=_cmd_equilibrium)


# ---------------------------------------------------------------------- sqfilm probe
#: The most poses one probe may visit.
MAX_PROBE_POSES = 100_000


def _probe_pose_count(z_from: float, z_to: float, dz: float) -> int:
    """The number of poses of the path ``z_from -> z_to`` in steps of ``dz`` (both ends included)."""
    span = abs(z_to - z_from)
    return int(math.ceil(span / dz - 1e-9)) + 1


def _probe_config(args: argparse.Namespace) -> Config:
    """The Config of a probe: the options, with ``z0 = z_from`` (so the start pose is checked);
    the end pose ``z_to`` is checked the same way."""
    args.cfg_z0 = args.z_from
    try:
        cfg = config_from_args(args)
    except InputError as exc:
        text = str(exc)
        if text.startswith("z0 "):  # the start pose is the one given by --z-from
            raise InputError("--z-from" + text[2:]) from None
        raise
    try:
        cfg.replace(z0=args.z_to)
    except ValueError as exc:
        text = str(exc)
        raise InputError("--z-to" + text[2:] if text.startswith("z0 ") else f"--z-to: {text}") from None
    return cfg


def _check_probe_args(args: argparse.Namespace) -> None:
    if args.cfg_z0 is not None:
        raise InputError("--z0 is not used by probe: the path starts at --z-from")
    for flag, value in (("--z-from", args.z_from), ("--z-to", args.z_to), ("--dz", args.dz)):
        if not math.isfinite(value):
            raise InputError(f"{flag} must be a finite number, got {value!r}")
    if not args.dz > 0.0:
        raise InputError(f"--dz must be a positive number (the path goes from --z-from to --z-to), got {args.dz!r}")
    if args.z_from == args.z_to:
        raise InputError(f"--z-from and --z-to must differ, both are {args.z_from!r}")
    count = _probe_pose_count(args.z_from, args.z_to, args.dz)
    if count > MAX_PROBE_POSES:
        raise InputError(f"the path from z = {args.z_from!r} to {args.z_to!r} in steps of --dz {args.dz!r} "
                         f"has {count} poses, more than {MAX_PROBE_POSES}; use a larger --dz")
    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"--out {args.out} is a directory, not a file")
    if not out.resolve().parent.is_dir():
        raise InputError(f"--out {args.out}: the directory {out.resolve().parent} does not exist")


def _steps_text(events, kind: str) -> str:
    steps = [str(step) for name, step in events if name == kind]
    return ", ".join(steps) if steps else "never"


def _cmd_probe(args: argparse.Namespace) -> int:
    _check_probe_args(args)
    cfg = _probe_config(args)
    try:  # lazy: the C++ core is needed only from here on
        from .probe import descent_poses, probe
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None

    poses = descent_poses(cfg, args.z_from, args.z_to, args.dz)
    traj = probe(cfg, poses, out=args.out, progress=not args.quiet, snapshot_every=cfg.snapshot_every)
    events = list(traj.events)
    print(f"probe of lam = {cfg.lam} from z = {args.z_from:g} to {args.z_to:g} in steps of {args.dz:g}: "
          f"{len(poses)} poses, {len(traj.rows)} recorded; attached at step {_steps_text(events, 'attach')}, "
          f"detached at step {_steps_text(events, 'detach')}; status {traj.status}; written to {args.out}")
    return 0 if traj.status in ("completed", "detached") else 1


# ---------------------------------------------------------------------- sqfilm run
#: What a resumed run may change: how long it goes on and how hard the solver tries (a failed run
#: is retried from its last good step with a larger iteration limit).
_RESUME_OVERRIDES = ("max_steps", "max_solver_iterations")


def _cmd_run(args: argparse.Namespace) -> int:
    if args.resume is not None:
        given = sorted(k[4:] for k, v in vars(args).items() if k.startswith("cfg_") and v is not None
                       and k[4:] not in _RESUME_OVERRIDES)
        if given or args.config is not None or args.out is not None:
            what = ", ".join(["--" + g.replace("_", "-") for g in given]
                             + (["--config"] if args.config is not None else [])
                             + (["--out"] if args.out is not None else []))
            raise InputError(f"--resume continues the run with the config stored in its file; only "
                             f"--max-steps, --max-solver-iterations and --quiet may be given with it (got {what})")
        out = Path(args.resume)
        if not out.is_file():
            raise InputError(f"--resume: no such file: {args.resume}")
        overrides = {name: getattr(args, "cfg_" + name) for name in _RESUME_OVERRIDES
                     if getattr(args, "cfg_" + name) is not None}
    else:
        if args.out is None:
            raise InputError("the following arguments are required: --out (or --resume RUN.h5)")
        cfg = config_from_args(args)
        out = Path(args.out)
        if out.is_dir() or not out.parent.exists():
            raise InputError(f"--out must be a file in an existing directory, got {args.out}")
    try:  # lazy: the C++ core is needed only from here on
        from .simulate import resume, simulate
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None
    try:
        if args.resume is not None:
            try:
                traj = resume(out, progress=not args.quiet, **overrides)
            except (OSError, KeyError) as exc:
                raise InputError(f"--resume: cannot continue {args.resume}: {exc}") from None
            cfg = Config.from_dict(_stored_config(out))
        else:
            traj = simulate(cfg, out=out, progress=not args.quiet)
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"{out} keeps every finished step (status stopped); "
                                f"continue with: sqfilm run --resume {out}") from None
    figure = out.with_suffix(".png")
    if len(traj.rows) >= 2:
        from .h5io import load
        from .plotting import plot_trajectory

        plot_trajectory(load(out)["trajectory"], figure, title=f"lam = {cfg.lam}: fall from z0 = {cfg.z0:g}")
    events = list(traj.events)
    print(f"fall of lam = {cfg.lam} from z0 = {cfg.z0:g}: {len(traj.rows)} steps; attached at step "
          f"{_steps_text(events, 'attach')}, detached at step {_steps_text(events, 'detach')}; status "
          f"{traj.status}; written to {out}" + (f" and {figure}" if len(traj.rows) >= 2 else ""))
    return 0 if traj.status in ("detached", "completed") else 1


def _stored_config(path: Path) -> dict:
    from .h5io import load

    return load(path)["config"]


def _add_run(subparsers) -> None:
    p = subparsers.add_parser(
        "run",
        help="drop the object through the film (the quasi-static fall) and record it",
        description="The quasi-static fall: equilibrate, move by epsilon F, turn by epsilon tau, until "
                    "the film has detached. Writes the HDF5 trajectory and a figure next to it. "
                    "Ctrl-C keeps every finished step; --resume continues from there.",
    )
    add_config_options(p)
    add_pose_options(p)
    add_fall_options(p, "the fall")
    p.add_argument("--out", metavar="FILE.h5", default=None, help="the HDF5 trajectory to write")
    p.add_argument("--resume", metavar="RUN.h5", default=None,
                   help="continue an interrupted run after its last finished step (same config)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_cmd_run)


def _add_probe(subparsers) -> None:
    p = subparsers.add_parser(
        "probe",
        help="move the object along a prescribed vertical path and record the film",
        description="Move the object along a prescribed vertical path (no dynamics), from --z-from "
                    "to --z-to in steps of --dz, and record the equilibrated film at each pose.",
    )
    add_config_options(p)
    add_pose_options(p)
    path = p.add_argument_group("path")
    path.add_argument("--z-from", dest="z_from", type=_float, required=True, metavar="Z",
                      help="centre height of the first pose")
    path.add_argument("--z-to", dest="z_to", type=_float, required=True, metavar="Z",
                      help="centre height of the last pose")
    path.add_argument("--dz", dest="dz", type=_float, required=True, metavar="DZ",
                      help="step between poses (> 0; the direction is from --z-from to --z-to)")
    p.add_argument("--out", metavar="FILE.h5", required=True, help="the HDF5 file to write")
    _option(p, "--snapshot-every", "snapshot_every", _int,
            "store the film mesh every N poses (default 0 = never)", metavar="N")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_cmd_probe)


# ---------------------------------------------------------------------- sqfilm export
def _cmd_export(args: argparse.Namespace) -> int:
    from .export import export_snapshot  # no core needed: h5py and meshio only

    print(export_snapshot(args.run, step=args.step, out=args.out, fmt=args.format))  # ValueError: exit 2
    return 0


def _add_export(subparsers) -> None:
    from .export import FORMATS

    p = subparsers.add_parser(
        "export",
        help="write the film of one snapshot of a run as a mesh (VTU, PLY, OBJ) for ParaView",
        description="Write the film mesh stored in snapshots/<step> of a trajectory file (written with "
                    "--snapshot-every N) as VTU (with the point data z), PLY or OBJ, via meshio.",
    )
    p.add_argument("run", metavar="RUN.h5", help="the trajectory file")
    p.add_argument("--step", type=_int, default=None, metavar="N",
                   help="the step of the snapshot (default: the last snapshot)")
    p.add_argument("--out", default=None, metavar="FILE.vtu|.ply|.obj",
                   help="the mesh file to write (default: <RUN>_step<N>.vtu next to RUN.h5)")
    p.add_argument("--format", default=None, choices=FORMATS,
                   help="the mesh format (default: from the suffix of --out, else vtu)")
    p.set_defaults(handler=_cmd_export)


# ---------------------------------------------------------------------- sqfilm sweep
def _cmd_sweep(args: argparse.Namespace) -> int:
    from .studies import class_fractions, runs_of, select

    base = config_from_args(args)
    if args.n < 1:
        raise InputError(f"--n must be an integer >= 1 (random orientations), got {args.n}")
    if not 0 <= args.sample_seed < 2**63:
        raise InputError(f"--sample-seed must be an integer between 0 and 2**63 - 1, got {args.sample_seed}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be an integer >= 1, got {args.workers}")
    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers and --scheduler exclude each other (the cluster has its own workers)")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out must be a directory, got the file {args.out}")
    runs = select(runs_of(args.study, base, n=args.n, seed=args.sample_seed), args.select)
    for run in runs:  # every run's start is checked before any work
        run.cfg.check_fall_start()
    from .sweep import run_sweep

    try:
        result = run_sweep(args.study, runs, out, base=base, workers=args.workers, scheduler=args.scheduler,
                           progress=not args.quiet)
    except (OSError, ImportError) as exc:  # the Dask scheduler cannot be reached, or Dask is missing
        raise RuntimeError(f"cannot run the sweep{' on ' + args.scheduler if args.scheduler else ''}: "
                           f"{' '.join(str(exc).split())}") from None
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"finished runs are kept in {out}; run the same command again to complete "
                                "the sweep") from None
    counts = result.counts()
    print(f"sweep {args.study}: {len(result.rows)} runs in {out} ({counts['start']} run, {counts['resume']} "
          f"resumed, {counts['skip']} already done); {len(result.failed)} failed"
          + (f": {', '.join(result.failed)}" if result.failed else ""))
    if args.study == "random":
        n = sum(1 for r in result.rows if str(r["status"]) in ("detached", "completed"))
        for name, (k, frac, (lo, hi)) in class_fractions(result.rows).items():
            print(f"  {name:9s} {k:4d} / {n}  = {frac:.3f}  (95% CI {lo:.3f} .. {hi:.3f})")
    print(f"summary: {out / 'summary.csv'}, {out / 'summary.h5'}")
    return 1 if result.failed else 0


def _add_sweep(subparsers) -> None:
    from .studies import KINDS

    p = subparsers.add_parser(
        "sweep",
        help="run one of the paper's studies (or a Monte Carlo over orientations) in parallel",
        description="Run a study: shape (lam = 2..20), orientation (named, single-axis, 6x6 grid), "
                    "position (24 off-centre runs) or random (N orientations uniform on SO(3)). One HDF5 "
                    "file per run and a summary table in --out. Running it again skips finished runs, "
                    "resumes interrupted ones and retries failed ones.",
    )
    p.add_argument("study", choices=KINDS, help="which study")
    p.add_argument("--out", required=True, metavar="DIR", help="the sweep directory")
    add_config_options(p)
    add_fall_options(p, "the fall (applies to every run)")
    sweep = p.add_argument_group("the sweep")
    sweep.add_argument("--select", nargs="+", metavar="PATTERN", default=None,
                       help="only the runs whose names match these glob patterns (e.g. 'lam1*' grid_*)")
    sweep.add_argument("--n", type=_int, default=100, metavar="N", help="random: how many orientations (default 100)")
    sweep.add_argument("--sample-seed", type=_int, default=0, metavar="S",
                       help="random: seed of the orientation sample (default 0)")
    sweep.add_argument("--workers", type=_int, default=None, metavar="N",
                       help="local worker processes (default: the number of cores)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="run on this Dask scheduler (e.g. tcp://host:8786) instead of locally")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_cmd_sweep)


# ---------------------------------------------------------------------- sqfilm plot / report
def _notes_to_stderr() -> None:
    """Print the figure modules' notes (a figure skipped for missing data) as ``note: ...`` lines."""
    import logging

    logger = logging.getLogger("sqfilm.figures")
    if not any(getattr(h, "_sqfilm_cli", False) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        handler._sqfilm_cli = True  # type: ignore[attr-defined]
        logger.addHandler(handler)
    logger.setLevel(logging.INFO)


def _output_directory(text: str, option: str) -> Path:
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} must be a directory, got the file {text}")
    if not out.exists() and not out.parent.exists():
        raise InputError(f"{option}: the directory {out.parent} does not exist")
    return out


def _cmd_plot(args: argparse.Namespace) -> int:
    source = Path(args.source)
    if not source.exists():
        raise InputError(f"no such file or directory: {args.source}")
    out = _output_directory(args.out, "--out")
    from .figures import make_figures  # matplotlib and h5py only, no core

    _notes_to_stderr()
    written = make_figures(source, out)  # a ValueError is bad input: main() makes it exit 2
    if not written:
        return _fail(f"no figure could be drawn from {args.source} (no run has trajectory rows yet)", 1)
    for path in written:
        print(path)
    return 0


def _add_plot(subparsers) -> None:
    p = subparsers.add_parser(
        "plot",
        help="draw the paper's figures from a run file, a sweep directory or a directory of sweeps",
        description="Draw the paper's figures (PNG and PDF) from one trajectory file (its fall and film "
                    "snapshots), a sweep directory (the figures of its study) or a directory holding sweep "
                    "directories (each of them). Prints the files written; a figure whose data is absent "
                    "is skipped with a note.",
    )
    p.add_argument("source", metavar="FILE.h5|DIR", help="a trajectory file, a sweep directory or a directory of sweeps")
    p.add_argument("--out", required=True, metavar="DIR", help="the directory to write the figures into")
    p.set_defaults(handler=_cmd_plot)


def _cmd_report(args: argparse.Namespace) -> int:
    root = Path(args.root)
    if not root.is_dir():
        raise InputError(f"no such directory: {args.root}" if not root.exists() else
                         f"the report needs a directory of sweeps, got the file {args.root}")
    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"--out must be a markdown file, got the directory {args.out}")
    if not out.parent.exists():
        raise InputError(f"--out: the directory {out.parent} does not exist")
    from .figures import find_sweeps
    from .report import write_report

    try:
        find_sweeps(root)  # bad input is reported before anything is written
    except ValueError as exc:
        raise InputError(str(exc)) from None
    _notes_to_stderr()
    written = write_report(root, out)
    print(written)
    return 0


def _add_report(subparsers) -> None:
    p = subparsers.add_parser(
        "report",
        help="write docs/reproduction.md: the paper's claims judged against the sweeps, with figures",
        description="Judge every claim of the paper's results and conclusions against the sweeps in DIR "
                    "(sweep directories shape, orientation, position, random; any subset) and write a "
                    "markdown report with the figures (in figures/ next to it, reproduction_*.png).",
    )
    p.add_argument("root", metavar="DIR", help="a directory of sweep directories (or one sweep directory)")
    p.add_argument("--out", default="docs/reproduction.md", metavar="FILE.md",
                   help="the markdown file to write (default docs/reproduction.md)")
    p.set_defaults(handler=_cmd_report)


# ---------------------------------------------------------------------- the parser
def build_parser() -> argparse.ArgumentParser:
    """The ``sqfilm`` argument parser (one subparser per command)."""
    parser = _Parser(prog=PROG, description="A super-quadric object falling through a soap film in a tube.")
    try:
        from . import __version__ as version  # set by the package once it has one
    except ImportError:
        version = None
    if version:
        parser.add_argument("--version", action="version", version=f"%(prog)s {version}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    _add_equilibrium(subparsers)
    _add_probe(subparsers)
    _add_run(subparsers)
    _add_sweep(subparsers)
    _add_export(subparsers)
    _add_plot(subparsers)
    _add_report(subparsers)
    return parser


_NEGATIVE_VALUE = re.compile(r"^-(?:\d|\.\d|pi|π|inf|nan)", re.IGNORECASE)


def _join_negative_values(argv: Sequence[str]) -> list:
    """``--psi0 -0.25pi`` -> ``--psi0=-0.25pi``: argparse takes ``-0.25pi``, ``-pi/4`` and
    ``-1e-2`` for option names, so a negative value is glued to the option before it."""
    out: list = []
    for token in argv:
        if (out and _NEGATIVE_VALUE.match(token) and out[-1].startswith("--") and "=" not in out[-1]
                and "--" not in out[:-1] and out[-1] != "--"):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; returns the exit code."""
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else argv))
        except SystemExit as exc:  # --help / --version
            return int(exc.code or 0) if not isinstance(exc.code, str) else 2
        return int(args.handler(args))
    except InputError as exc:
        return _fail(str(exc), 2)
    except ValueError as exc:  # from the library: a pose or parameter it cannot accept
        return _fail(str(exc), 2)
    except RuntimeError as exc:
        return _fail(str(exc) or type(exc).__name__, 1)
    except KeyboardInterrupt as exc:
        return _fail(f"interrupted: {exc}" if str(exc) else "interrupted", 130)


def _fail(message: str, code: int) -> int:
    line = " ".join(message.split())  # exactly one line
    print(f"{PROG}: error: {line}", file=sys.stderr)
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
