"""``sqfilm sweep``: run one of the studies (or a Monte Carlo over orientations) in parallel."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import InputError, add_config_options, add_fall_options, config_from_args, parse_int

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm sweep``: one of the studies, on a local pool or a Dask cluster."""
    from ..studies.catalogue import runs_of, select
    from ..studies.outcomes import class_fractions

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
    from ..studies.sweep import run_sweep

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
        fractions = class_fractions(result.rows)
        for name, (k, frac, (lo, hi)) in fractions.classes.items():
            print(f"  {name:9s} {k:4d} / {fractions.n}  = {frac:.3f}  (95% CI {lo:.3f} .. {hi:.3f})")
        if fractions.left_out:
            print(f"  of {len(result.rows)} runs, {fractions.n} detached; {fractions.left_out_text()} "
                  "(no final orientation)")
    print(f"summary: {out / 'summary.csv'}, {out / 'summary.h5'}")
    return 1 if result.failed else 0


def add_parser(subparsers) -> None:
    """The ``sweep`` subcommand."""
    from ..studies.catalogue import KINDS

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
    sweep.add_argument("--n", type=parse_int, default=100, metavar="N", help="random: how many orientations (default 100)")
    sweep.add_argument("--sample-seed", type=parse_int, default=0, metavar="S",
                       help="random: seed of the orientation sample (default 0)")
    sweep.add_argument("--workers", type=parse_int, default=None, metavar="N",
                       help="local worker processes (default: the number of cores)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="run on this Dask scheduler (e.g. tcp://host:8786) instead of locally")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)
