"""What every command shares: the one-line input error, the parser, the option groups of Config."""

from __future__ import annotations

import argparse
import sys
from typing import Callable

from ..core.angles import parse_angle
from ..core.config import Config, read_toml

__all__ = ["InputError", "Parser", "parse_float", "parse_int", "parse_angle_text", "add_option",
           "add_config_options", "add_pose_options", "add_fall_options", "config_from_args", "steps_text",
           "PROG", "fail"]

PROG = "sqfilm"


class InputError(Exception):
    """Bad command-line input (exit code 2)."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised to :func:`sqfilm.cli.main` (no usage dump)."""

    def error(self, message: str):  # type: ignore[override]
        raise InputError(message)


def parse_angle_text(text: str) -> float:
    """An angle option: radians or a multiple of pi (``0.3pi``, ``pi/4``)."""
    try:
        return parse_angle(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def parse_float(text: str) -> float:
    """A real-number option."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None


def parse_int(text: str) -> int:
    """An integer option."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None


def add_option(group, flag: str, field: str, kind: Callable, help: str, **kwargs) -> None:
    """An option that sets the Config field ``field`` (dest ``cfg_<field>``); default None, so only
    options given on the command line override the config file."""
    if "choices" not in kwargs:
        kwargs.setdefault("metavar", field.upper())
    group.add_argument(flag, dest=f"cfg_{field}", type=kind, default=None, help=help, **kwargs)


def add_config_options(parser: argparse.ArgumentParser) -> None:
    """The model, mesh and solver parameters of :class:`~sqfilm.Config`, and ``--config``."""
    parser.add_argument("--config", metavar="FILE.toml", default=None,
                        help="read parameters from a TOML file (options given here override it)")
    model = parser.add_argument_group("model")
    add_option(model, "--lam", "lam", parse_int, "shape exponent λ, even, 2..40 (default 10)")
    add_option(model, "--r-s", "r_s", parse_float, "object radius (default 1)")
    add_option(model, "--r-c", "r_c", parse_float, "tube radius (default 4)")
    add_option(model, "--h", "h", parse_float, "tube height (default 10)")
    add_option(model, "--bond", "bond", parse_float, "Bond number (default 1.95)")
    add_option(model, "--gamma", "gamma", parse_float, "surface tension (default 0.5)")
    add_option(model, "--d-c", "d_c", parse_float, "critical separation for attachment (default 0.05)")
    mesh = parser.add_argument_group("mesh and solver")
    add_option(mesh, "--edge", "edge", parse_float, "target edge length near the object (default 0.08)")
    add_option(mesh, "--edge-far", "edge_far", parse_float, "target edge length far from it (default min(0.5, 5 edge))")
    add_option(mesh, "--curvature-angle", "curvature_angle", parse_float,
            "refine where the film is strongly curved: largest turning across one edge, radians (default 0 = off)")
    add_option(mesh, "--tol", "tol", parse_float, "relative area change for convergence (default 1e-9)")
    add_option(mesh, "--grad-tol", "grad_tol", parse_float, "projected-gradient tolerance (default 1e-7)")
    add_option(mesh, "--max-solver-iterations", "max_solver_iterations", parse_int,
            "solver iteration limit per equilibrium (default 200)")
    add_option(mesh, "--jiggle", "jiggle", parse_float, "random vertex jiggle amplitude (default 0)")
    add_option(mesh, "--seed", "seed", parse_int, "random seed (default 0)")
    add_option(mesh, "--method", "method", str, "minimiser (default newton)", choices=("newton", "gradient"))


def add_pose_options(parser: argparse.ArgumentParser) -> None:
    """The object's (initial) pose: centre and the angles of ``R = Rz(psi0) Ry(theta0) Rx(phi0)``."""
    pose = parser.add_argument_group("pose (angles in radians or as 0.3pi, pi/4)")
    add_option(pose, "--x0", "x0", parse_float, "centre x (default 0)")
    add_option(pose, "--y0", "y0", parse_float, "centre y (default 0)")
    add_option(pose, "--z0", "z0", parse_float, "centre z (default 6.2)")
    add_option(pose, "--phi0", "phi0", parse_angle_text, "rotation about x (default 0)", metavar="ANGLE")
    add_option(pose, "--theta0", "theta0", parse_angle_text, "rotation about y (default 0)", metavar="ANGLE")
    add_option(pose, "--psi0", "psi0", parse_angle_text, "rotation about z (default 0)", metavar="ANGLE")


def add_fall_options(parser: argparse.ArgumentParser, title: str) -> None:
    """The parameters of the quasi-static fall itself (``run`` and ``sweep``)."""
    fall = parser.add_argument_group(title)
    add_option(fall, "--epsilon", "epsilon", parse_float, "step factor: c <- c + epsilon F (default 1/(400 bond))")
    add_option(fall, "--max-steps", "max_steps", parse_int, "stop a run after this many steps (default 5000)", metavar="N")
    add_option(fall, "--snapshot-every", "snapshot_every", parse_int,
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


def steps_text(events, kind: str) -> str:
    """The steps of the events of ``kind``, as text (``"never"`` if none)."""
    steps = [str(step) for name, step in events if name == kind]
    return ", ".join(steps) if steps else "never"


def fail(message: str, code: int) -> int:
    """Print ``message`` as the one error line and return the exit code ``code``."""
    line = " ".join(message.split())  # exactly one line
    print(f"{PROG}: error: {line}", file=sys.stderr)
    return code
