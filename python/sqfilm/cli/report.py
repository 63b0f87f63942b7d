"""``sqfilm report``: judge the paper's claims against the sweeps and write the reproduction report."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import InputError
from .plot import notes_to_stderr

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm report``: the reproduction report of a directory of sweeps."""
    root = Path(args.root)
    if not root.is_dir():
        raise InputError(f"no such directory: {args.root}" if not root.exists() else
                         f"the report needs a directory of sweeps, got the file {args.root}")
    out = Path(args.out) if args.out is not None else root / "reproduction.md"
    if out.is_dir():
        raise InputError(f"--out must be a markdown file, got the directory {args.out}")
    if not out.parent.exists():
        raise InputError(f"--out: the directory {out.parent} does not exist")
    from ..analysis.report import write_report
    from ..analysis.rundata import find_sweeps

    try:
        find_sweeps(root)  # bad input is reported before anything is written
    except ValueError as exc:
        raise InputError(str(exc)) from None
    notes_to_stderr()
    written = write_report(root, out)
    print(written)
    return 0


def add_parser(subparsers) -> None:
    """The ``report`` subcommand."""
    p = subparsers.add_parser(
        "report",
        help="write DIR/reproduction.md: the paper's claims judged against the sweeps, with figures",
        description="Judge every claim of the paper's results and conclusions against the sweeps in DIR "
                    "(sweep directories shape, orientation, position, random; any subset) and write a "
                    "markdown report with the figures (in figures/ next to it, reproduction_*.png) and "
                    "the validation document its notes cite (validation.md next to it).",
    )
    p.add_argument("root", metavar="DIR", help="a directory of sweep directories (or one sweep directory)")
    p.add_argument("--out", default=None, metavar="FILE.md",
                   help="the markdown file to write (default DIR/reproduction.md)")
    p.set_defaults(handler=run)
