"""What every command shares: the one-line input error, the parser, the option groups of Config."""

from __future__ import annotations

import argparse
import sys
from typing import Callable

from ..core.angles import parse_angle
from ..core.config import METHODS, PARAMETERS, PRESETS, Config, check_field, preset_text, read_toml

__all__ = ["InputError", "Parser", "parse_float", "parse_int", "parse_angle_text", "add_option",
           "add_config_options", "add_pose_options", "add_fall_options", "add_force_option", "config_help",
           "config_values", "config_from_args", "steps_text", "PROG", "fail"]

PROG = "sqfilm"


class InputError(Exception):
    """Bad command-line input (exit code 2)."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised to :func:`sqfilm.cli.main` (no usage dump).
    """

    def error(self, message: str):  # type: ignore[override]
        """Raise the parser's error as an :class:`InputError` (one line, exit code 2).

        Parameters
        ----------
        message : str
            What argparse found wrong.

        Raises
        ------
        InputError
            Always.
        """
        raise InputError(message)


def parse_angle_text(text: str) -> float:
    """An angle option: radians, a multiple of pi (``0.3pi``, ``pi/4``) or degrees (``60deg``).

    Parameters
    ----------
    text : str
        The option's value.

    Returns
    -------
    float
        The angle [rad].
    """
    try:
        return parse_angle(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def parse_float(text: str) -> float:
    """A real-number option.

    Parameters
    ----------
    text : str
        The option's value.

    Returns
    -------
    float
        The number.
    """
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None


def parse_int(text: str) -> int:
    """An integer option.

    Parameters
    ----------
    text : str
        The option's value.

    Returns
    -------
    int
        The integer.
    """
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None


def parse_on_off(text: str) -> bool:
    """A switch option: ``on``/``true`` or ``off``/``false`` (any case).

    Parameters
    ----------
    text : str
        The option's text.

    Returns
    -------
    bool
        The switch.
    """
    word = text.strip().lower()
    if word in ("on", "true", "off", "false"):
        return word in ("on", "true")
    raise argparse.ArgumentTypeError(f"'{text}' is not on, off, true or false")


def add_option(group, flag: str, field: str, kind: Callable, help: str, **kwargs) -> None:
    """An option that sets the Config field ``field`` (dest ``cfg_<field>``); default None, so only
    options given on the command line override the config file.

    Parameters
    ----------
    group : argparse._ArgumentGroup
        Where the option goes.
    flag : str
        The option (``--edge``).
    field : str
        The Config field it sets.
    kind : callable
        Parses the option's text.
    help : str
        The help text.
    **kwargs
        More arguments of ``add_argument``.
    """
    if "choices" not in kwargs:
        kwargs.setdefault("metavar", field.upper())
    group.add_argument(flag, dest=f"cfg_{field}", type=kind, default=None, help=help, **kwargs)


def config_help(field: str) -> str:
    """The option help of a Config field: meaning, unit, allowed range and default (from the one
    parameter table, :data:`sqfilm.core.config.PARAMETERS`).

    Parameters
    ----------
    field : str
        A Config field.

    Returns
    -------
    str
        The help text.
    """
    return next(p for p in PARAMETERS if p.name == field).help()


def add_config_options(parser: argparse.ArgumentParser) -> None:
    """The model, mesh and solver parameters of :class:`~sqfilm.Config`, and ``--config``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--preset", choices=tuple(PRESETS), default=None,
                        help="start from a named set of parameters, which --config and the options below "
                             f"override: 'default' {preset_text('default')}, 'accurate' ({preset_text('accurate')}"
                             ", tuned at the default edge 0.08 and r_s = 1: along the default fall the forces are "
                             "within 0.06 %% of the next finer edge's, against 0.24 %%, for 2-3 times the time)")
    parser.add_argument("--config", metavar="FILE.toml", default=None,
                        help="read parameters from a TOML file (options given here override it; every value in "
                             "it is checked all the same)")
    model = parser.add_argument_group("model (units: L = the length of r_s, F = gamma L)")
    for flag, field, kind in (("--lam", "lam", parse_int), ("--r-s", "r_s", parse_float), ("--r-c", "r_c", parse_float),
                              ("--h", "h", parse_float)):
        add_option(model, flag, field, kind, config_help(field))
    add_option(model, "--films", "films", parse_int, config_help("films"), metavar="N")
    add_option(model, "--bubble-length", "bubble_length", parse_float,
               config_help("bubble_length") + "; unless --z0 is given the fall starts above the top film", metavar="L")
    for flag, field, kind in (("--bond", "bond", parse_float), ("--gamma", "gamma", parse_float),
                              ("--d-c", "d_c", parse_float)):
        add_option(model, flag, field, kind, config_help(field))
    add_option(model, "--contact-angle", "contact_angle", parse_angle_text, config_help("contact_angle"),
               metavar="ANGLE")
    add_option(model, "--axes", "axes", str, config_help("axes"), metavar="A,B,C")
    for flag, field in (("--lam-h", "lam_h"), ("--lam-v", "lam_v")):
        add_option(model, flag, field, parse_float, config_help(field))
    mesh = parser.add_argument_group("mesh and solver")
    for flag, field, kind in (("--edge", "edge", parse_float), ("--edge-far", "edge_far", parse_float),
                              ("--grading", "grading", parse_float), ("--correction", "correction", parse_on_off),
                              ("--curvature-angle", "curvature_angle", parse_float), ("--tol", "tol", parse_float),
                              ("--grad-tol", "grad_tol", parse_float),
                              ("--max-solver-iterations", "max_solver_iterations", parse_int),
                              ("--jiggle", "jiggle", parse_float), ("--seed", "seed", parse_int)):
        add_option(mesh, flag, field, kind, config_help(field))
    add_option(mesh, "--method", "method", str, config_help("method"), choices=METHODS)


def add_pose_options(parser: argparse.ArgumentParser) -> None:
    """The object's (initial) pose: centre and the angles of ``R = Rz(psi0) Ry(theta0) Rx(phi0)``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    pose = parser.add_argument_group("pose (angles in radians or as 0.3pi, pi/4, 60deg)")
    for flag, field in (("--x0", "x0"), ("--y0", "y0"), ("--z0", "z0")):
        add_option(pose, flag, field, parse_float, config_help(field))
    for flag, field in (("--phi0", "phi0"), ("--theta0", "theta0"), ("--psi0", "psi0")):
        add_option(pose, flag, field, parse_angle_text, config_help(field), metavar="ANGLE")


def add_fall_options(parser: argparse.ArgumentParser, title: str) -> None:
    """The parameters of the quasi-static fall itself (``run`` and ``sweep``).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    title : str
        The title of the option group.
    """
    fall = parser.add_argument_group(title)
    add_option(fall, "--epsilon", "epsilon", parse_float, config_help("epsilon"))
    add_option(fall, "--max-steps", "max_steps", parse_int, config_help("max_steps"), metavar="N")
    add_option(fall, "--snapshot-every", "snapshot_every", parse_int, config_help("snapshot_every"), metavar="N")


def add_force_option(parser: argparse.ArgumentParser, what: str = "the files this command writes") -> None:
    """``--force``: replace existing outputs (never a directory, a device, or a file another
    process is writing).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    what : str, optional
        What ``--force`` replaces, for the help text.
    """
    parser.add_argument("--force", action="store_true",
                        help=f"replace {what} if they exist (without it an existing file is an error, "
                             f"exit 2, and is left untouched); never a directory, a device or a file that "
                             f"another process is writing")


def config_values(args: argparse.Namespace) -> dict:
    """The Config values of the parsed options: the ``--preset``'s, overridden by the ``--config``
    file's values, each checked on its own (even those an option overrides; an error names the
    file), overridden by given options.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    dict
        Field -> value.
    """
    return _sourced_values(args)[0]


def _sourced_values(args: argparse.Namespace) -> tuple:
    """:func:`config_values`, and the fields that the ``--config`` file or an option gave."""
    values: dict = dict(PRESETS[args.preset]) if getattr(args, "preset", None) is not None else {}
    given: set = set()
    path = getattr(args, "config", None)
    if path is not None:
        try:
            table = read_toml(path)
        except OSError as exc:
            raise InputError(f"cannot read config file {path}: {exc.strerror or exc}") from None
        except ValueError as exc:
            raise InputError(str(exc)) from None
        for key, value in table.items():
            try:
                values[key] = check_field(key, value)
            except ValueError as exc:
                raise InputError(f"{path}: {exc}") from None
            given.add(key)
    for key, value in vars(args).items():
        if key.startswith("cfg_") and value is not None:
            values[key[4:]] = value
            given.add(key[4:])
    return values, given


def config_from_args(args: argparse.Namespace, **fixed) -> Config:
    """The Config of the parsed options (:func:`config_values`, then ``fixed`` values).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    **fixed
        Values that the command sets itself (over any option).

    Returns
    -------
    Config
        The validated config.
    """
    values, given = _sourced_values(args)
    values.update(fixed)
    try:
        return Config.from_dict(values)
    except ValueError as exc:
        prefix = f"{args.config}: " if getattr(args, "config", None) is not None else ""
        message = str(exc)
        preset = getattr(args, "preset", None)
        # A value the user never typed is named as the preset's, so that the error says where it came from.
        supplied = [] if preset is None else [k for k in PRESETS[preset] if k not in given and k not in fixed]
        named = [k for k in supplied if message.startswith((f"{k} ", f"{k}:"))]
        if named:
            message += f" ({named[0]} set by --preset {preset})"
        raise InputError(prefix + message) from None


def steps_text(events, kind: str) -> str:
    """The steps of the events of ``kind``, as text (``"never"`` if none).

    Parameters
    ----------
    events : sequence of (str, int)
        ``(kind, step)`` of the events.
    kind : str
        The kind to list.

    Returns
    -------
    str
        The steps, comma-separated.
    """
    steps = [str(step) for name, step in events if name == kind]
    return ", ".join(steps) if steps else "never"


def fail(message: str, code: int) -> int:
    """Print ``message`` as the one error line and return the exit code ``code``.

    Parameters
    ----------
    message : str
        The error.
    code : int
        The exit code.

    Returns
    -------
    int
        ``code``.
    """
    line = " ".join(message.split())  # exactly one line
    print(f"{PROG}: error: {line}", file=sys.stderr)
    return code
