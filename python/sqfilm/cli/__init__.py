"""The ``sqfilm`` command line: a thin shell over the library, one module per command.

Exit codes: 0 success, 1 solver failure (or an unconverged equilibrium), 2 bad input
(always one line ``sqfilm: error: ...`` on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import re
import sys
from typing import Optional, Sequence

from . import equilibrium, export, plot, probe, report, run, sweep
from .options import PROG, InputError, Parser, fail, add_config_options, add_fall_options, add_pose_options, config_from_args

__all__ = ["main", "build_parser", "add_config_options", "add_pose_options", "add_fall_options",
           "config_from_args", "join_negative_values", "fail", "InputError"]


def build_parser() -> argparse.ArgumentParser:
    """The ``sqfilm`` argument parser (one subparser per command)."""
    parser = Parser(prog=PROG, description="A super-quadric object falling through a soap film in a tube.")
    try:
        from . import __version__ as version  # set by the package once it has one
    except ImportError:
        version = None
    if version:
        parser.add_argument("--version", action="version", version=f"%(prog)s {version}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in (equilibrium, probe, run, sweep, export, plot, report):
        command.add_parser(subparsers)
    return parser


_NEGATIVE_VALUE = re.compile(r"^-(?:\d|\.\d|pi|π|inf|nan)", re.IGNORECASE)


def join_negative_values(argv: Sequence[str]) -> list:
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
            args = parser.parse_args(join_negative_values(sys.argv[1:] if argv is None else argv))
        except SystemExit as exc:  # --help / --version
            return int(exc.code or 0) if not isinstance(exc.code, str) else 2
        return int(args.handler(args))
    except InputError as exc:
        return fail(str(exc), 2)
    except ValueError as exc:  # from the library: a pose or parameter it cannot accept
        return fail(str(exc), 2)
    except RuntimeError as exc:
        return fail(str(exc) or type(exc).__name__, 1)
    except KeyboardInterrupt as exc:
        return fail(f"interrupted: {exc}" if str(exc) else "interrupted", 130)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
