"""``sqfilm info``: what a run file holds: config, status, events, a summary, its datasets."""

from __future__ import annotations

import argparse
import json

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm info``: print a run file's description, as text or (``--json``) as JSON.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the ``info`` subcommand.

    Returns
    -------
    int
        The exit code, 0 (an unreadable file raises ValueError, for exit code 2).
    """
    from ..analysis.runinfo import info_text, run_info  # h5py only: no core needed

    info = run_info(args.run)
    print(json.dumps(info, indent=1) if args.json else info_text(info), end="\n" if args.json else "")
    return 0


def add_parser(subparsers) -> None:
    """The ``info`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    p = subparsers.add_parser(
        "info",
        help="describe a run file: config, status, events, a summary and its datasets with units",
        description="Print what a run (or probe) file holds: the config as given and the values used, "
                    "the status, the attach/detach events, a summary of the trajectory (steps, heights, "
                    "force extremes, final orientation, mesh sizes, wall time), the conventions and every "
                    "dataset with its units and description.",
    )
    p.add_argument("run", metavar="RUN.h5", help="the run or probe file")
    p.add_argument("--json", action="store_true", help="print it as JSON (for programs)")
    p.set_defaults(handler=run)
