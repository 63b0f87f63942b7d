"""``sqfilm report``: judge the paper's claims against the sweeps and write the reproduction report."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..io.outputs import OutputPlan
from .options import InputError, add_force_option
from .plot import notes_to_stderr, plan_figures

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm report``: the reproduction report of a directory of sweeps.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the subcommand.

    Returns
    -------
    int
        The exit code: 0 done, 1 a solver failure (bad input raises, for exit code 2).
    """
    root = Path(args.root)
    if not root.is_dir():
        raise InputError(f"no such directory: {args.root}" if not root.exists() else
                         f"the report needs a directory of sweeps, got the file {args.root}")
    from ..analysis.report import write_report
    from ..analysis.rundata import find_sweeps

    try:
        sweeps = find_sweeps(root)  # bad input is reported before anything is written
    except ValueError as exc:
        raise InputError(str(exc)) from None
    plan = OutputPlan(force=args.force)
    out = plan.file(args.out if args.out is not None else root / "reproduction.md",
                    "--out" if args.out is not None else "the default --out")
    figures = plan.directory(out.parent / "figures", "--out", what="the figure directory next to it")
    for sweep in sweeps:
        plan_figures(plan, sweep.directory, figures, "--out", prefix="reproduction_")
    notes_to_stderr()
    written = write_report(root, out, overwrite=args.force)
    print(written)
    return 0


def add_parser(subparsers) -> None:
    """The ``report`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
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
                   help="the markdown file to write (default DIR/reproduction.md); an existing file is an error "
                        "unless --force")
    add_force_option(p, "the report and its figures")
    p.set_defaults(handler=run)
