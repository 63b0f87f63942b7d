"""The ``sqfilm`` parser and the dispatch of one command line to its subcommand."""

from __future__ import annotations

import argparse
import re
from typing import Sequence

from . import equilibrium, export, info, movie, plot, probe, report, run, sweep
from .options import PROG, InputError, Parser, fail

__all__ = ["build_parser", "join_negative_values", "run"]

#: The subcommands, in the order of ``sqfilm --help``.
COMMANDS = (equilibrium, probe, run, sweep, info, export, movie, plot, report)


def build_parser() -> argparse.ArgumentParser:
    """The ``sqfilm`` argument parser (one subparser per command).

    Returns
    -------
    argparse.ArgumentParser
        The parser.
    """
    from .. import __version__ as version

    parser = Parser(prog=PROG, description="A super-quadric object falling through a soap film in a tube. "
                                           "Exit codes: 0 done, 1 the computation failed, 2 bad input (nothing "
                                           "done), 3 internal error, 130 interrupted.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {version}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.add_parser(subparsers)
    return parser


_NEGATIVE_VALUE = re.compile(r"^-(?:\d|\.\d|pi|π|inf|nan)", re.IGNORECASE)


def join_negative_values(argv: Sequence[str]) -> list:
    """``--psi0 -0.25pi`` -> ``--psi0=-0.25pi``: argparse takes ``-0.25pi``, ``-pi/4`` and
    ``-1e-2`` for option names, so a negative value is glued to the option before it.

    Parameters
    ----------
    argv : sequence of str
        The command-line words.

    Returns
    -------
    list of str
        The words with negative values joined to their options.
    """
    out: list = []
    for token in argv:
        if (out and _NEGATIVE_VALUE.match(token) and out[-1].startswith("--") and "=" not in out[-1]
                and "--" not in out[:-1] and out[-1] != "--"):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def run(argv: Sequence[str]) -> int:
    """Parse ``argv`` and run its command; bad input is one line and exit code 2, a failed
    computation exit code 1 (``KeyboardInterrupt`` and other errors are left to :func:`sqfilm.cli.main`).

    Parameters
    ----------
    argv : sequence of str
        The command-line words after ``sqfilm``.

    Returns
    -------
    int
        The exit code.
    """
    try:
        args = build_parser().parse_args(join_negative_values(argv))
        return int(args.handler(args))
    except InputError as exc:
        return fail(str(exc), 2)
    except ValueError as exc:  # from the library: a value, pose, input or output file it cannot accept
        return fail(str(exc) or type(exc).__name__, 2)
    except RuntimeError as exc:
        return fail(str(exc) or type(exc).__name__, 1)
