"""``sqfilm plot``: draw the paper's figures from a run file, a sweep directory or a directory of sweeps."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..io.outputs import OutputPlan
from .options import InputError, add_force_option, fail

__all__ = ['add_parser', 'run', 'notes_to_stderr', 'plan_figures']


def notes_to_stderr() -> None:
    """Print the figure modules' notes (a figure skipped for missing data) as ``note: ...`` lines."""
    import logging

    logger = logging.getLogger("sqfilm.figures")
    if not any(getattr(h, "_sqfilm_cli", False) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        handler._sqfilm_cli = True  # type: ignore[attr-defined]
        logger.addHandler(handler)
    logger.setLevel(logging.INFO)


def plan_figures(plan: OutputPlan, source: Path, out: Path, option: str, prefix: str = "") -> None:
    """Add every figure file drawing ``source`` into ``out`` may write to ``plan`` (each checked:
    an existing one is an error unless --force).

    Parameters
    ----------
    plan : OutputPlan
        The command's outputs.
    source : Path
        What is drawn.
    out : Path
        The figures' directory.
    option : str
        The option that named it (for messages).
    prefix : str, optional
        Put before every file name.
    """
    from ..analysis.figures import figure_files

    for path in figure_files(source, out, prefix=prefix):
        plan.file(path, option, what="a figure")


def run(args: argparse.Namespace) -> int:
    """``sqfilm plot``: the paper's figures from a run file or sweeps.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the subcommand.

    Returns
    -------
    int
        The exit code: 0 done, 1 a solver failure (bad input raises, for exit code 2).
    """
    source = Path(args.source)
    if not source.exists():
        raise InputError(f"no such file or directory: {args.source}")
    plan = OutputPlan(force=args.force)
    plan.input(source, "FILE.h5|DIR")
    out = plan.directory(args.out, "--out")
    plan_figures(plan, source, out, "--out")  # every figure checked before any is drawn
    from ..analysis.figures import make_figures  # matplotlib and h5py only, no core

    notes_to_stderr()
    written = make_figures(source, out, overwrite=args.force)  # a ValueError is bad input: main() makes it exit 2
    if not written:
        return fail(f"no figure could be drawn from {args.source} (no run has trajectory rows yet)", 1)
    for path in written:
        print(path)
    return 0


def add_parser(subparsers) -> None:
    """The ``plot`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    p = subparsers.add_parser(
        "plot",
        help="draw the paper's figures from a run file, a sweep directory or a directory of sweeps",
        description="Draw the paper's figures (PNG and PDF) from one trajectory file (its fall and film "
                    "snapshots), a sweep directory (the figures of its study) or a directory holding sweep "
                    "directories (each of them). Prints the files written; a figure whose data is absent "
                    "is skipped with a note.",
    )
    p.add_argument("source", metavar="FILE.h5|DIR", help="a trajectory file, a sweep directory or a directory of sweeps")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="the directory to write the figures into (created if missing); an existing figure file "
                        "is an error unless --force")
    add_force_option(p, "existing figure files")
    p.set_defaults(handler=run)
