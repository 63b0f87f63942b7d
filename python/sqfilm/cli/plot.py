"""``sqfilm plot``: draw the paper's figures from a run file, a sweep directory or a directory of sweeps."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .options import InputError, fail

__all__ = ['add_parser', 'run', 'notes_to_stderr', 'output_directory']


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


def output_directory(text: str, option: str) -> Path:
    """The directory named by option ``option`` (created by the writer if its parent exists)."""
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} must be a directory, got the file {text}")
    if not out.exists() and not out.parent.exists():
        raise InputError(f"{option}: the directory {out.parent} does not exist")
    return out


def run(args: argparse.Namespace) -> int:
    """``sqfilm plot``: the paper's figures from a run file or sweeps."""
    source = Path(args.source)
    if not source.exists():
        raise InputError(f"no such file or directory: {args.source}")
    out = output_directory(args.out, "--out")
    from ..analysis.figures import make_figures  # matplotlib and h5py only, no core

    notes_to_stderr()
    written = make_figures(source, out)  # a ValueError is bad input: main() makes it exit 2
    if not written:
        return fail(f"no figure could be drawn from {args.source} (no run has trajectory rows yet)", 1)
    for path in written:
        print(path)
    return 0


def add_parser(subparsers) -> None:
    """The ``plot`` subcommand."""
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
    p.set_defaults(handler=run)
