"""``sqfilm sweep``: run one of the studies (or a Monte Carlo over orientations) in parallel."""

from __future__ import annotations

import argparse
import os
import re

from ..io.outputs import OutputPlan
from .options import InputError, add_config_options, add_fall_options, add_force_option, config_from_args, parse_int

__all__ = ['add_parser', 'run', 'MAX_RUNS', 'MAX_WORKERS', 'check_scheduler', 'physical_memory']

#: The most runs one sweep may hold (--n of the random study).
MAX_RUNS = 100_000
#: The most local worker processes.
MAX_WORKERS = 256

# A Dask scheduler address: scheme://host[:port], host:port, or inproc://<id>.
_HOST = r"(?:[A-Za-z0-9_\-]+(?:\.[A-Za-z0-9_\-]+)*|\[[0-9A-Fa-f:.]+\])"
_ADDRESS = re.compile(rf"^(?:(?:tcp|tls|ucx|ws|wss)://{_HOST}(?::\d{{1,5}})?/?|{_HOST}:\d{{1,5}}|inproc://\S+)$")


def check_scheduler(address: str) -> str:
    """A Dask scheduler address (``tcp://host:8786``, ``host:8786``), checked by its form alone.

    Parameters
    ----------
    address : str
        The address given.

    Returns
    -------
    str
        The address, with ``tcp://`` if it had no scheme.
    """
    if not _ADDRESS.match(address):
        shown = address if len(address) <= 60 else address[:57] + "..."
        raise InputError(f"--scheduler must be a Dask scheduler address such as tcp://host:8786, got {shown!r}")
    return address


def physical_memory() -> float:
    """The machine's memory in bytes (inf if unknown).

    Returns
    -------
    float
        Bytes.
    """
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def run(args: argparse.Namespace) -> int:
    """``sqfilm sweep``: one of the studies, on a local pool or a Dask cluster.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the subcommand.

    Returns
    -------
    int
        The exit code: 0 done, 1 a solver failure (bad input raises, for exit code 2).
    """
    from ..studies.catalogue import runs_of, select
    from ..studies.outcomes import class_fractions

    base = config_from_args(args)
    if not 1 <= args.n <= MAX_RUNS:
        raise InputError(f"--n must be an integer between 1 and {MAX_RUNS} (random orientations), got {args.n}")
    if not 0 <= args.sample_seed < 2**63:
        raise InputError(f"--sample-seed must be an integer between 0 and 2**63 - 1, got {args.sample_seed}")
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise InputError(f"--workers must be an integer between 1 and {MAX_WORKERS}, got {args.workers}")
    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers and --scheduler exclude each other (the cluster has its own workers)")
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    plan = OutputPlan(force=args.force)
    plan.input(args.config, "--config")
    out = plan.directory(args.out, "--out")
    from ..studies.sweep import check_sweep_directory

    check_sweep_directory(out, args.study, force=args.force)  # another study's sweep: refused
    runs = select(runs_of(args.study, base, n=args.n, seed=args.sample_seed), args.select)
    for run in runs:  # every run's start is checked before any work
        run.cfg.check_fall_start()
    if args.scheduler is None and runs:
        workers = min(args.workers or os.cpu_count() or 1, len(runs))
        need = workers * max(r.cfg.estimated_memory for r in runs)
        if need > 0.8 * physical_memory():
            raise InputError(f"--workers {workers} would need about {need / 1e9:.1f} GB for their films, more than "
                             f"this machine's {physical_memory() / 1e9:.1f} GB allows; use fewer --workers or a "
                             f"larger --edge")
    from ..studies.sweep import run_sweep

    try:
        result = run_sweep(args.study, runs, out, base=base, workers=args.workers, scheduler=args.scheduler,
                           progress=not args.quiet, force=args.force)
    except (OSError, ImportError, TimeoutError) as exc:  # the Dask scheduler cannot be reached, or Dask is missing
        raise RuntimeError(f"cannot run the sweep{' on ' + args.scheduler if args.scheduler else ''}: "
                           f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"finished runs are kept in {out}; run the same command again to complete "
                                "the sweep") from None
    counts = result.counts()
    print(f"sweep {args.study}: {len(result.rows)} runs in {out} ({counts['start']} run, {counts['resume']} "
          f"resumed, {counts['skip']} already done); {len(result.failed)} failed"
          + (f": {', '.join(result.failed)}" if result.failed else ""))
    if args.study == "foam":
        from ..analysis.foam import flat_after_each_film

        for film, (k, n, (lo, hi)) in enumerate(flat_after_each_film(out)):
            print(f"  random orientations flat after film {film}: {k:4d} / {n} (95% CI {lo:.3f} .. {hi:.3f})")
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
    """The ``sweep`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    from ..studies.catalogue import KINDS

    p = subparsers.add_parser(
        "sweep",
        help="run one of the paper's studies (or a Monte Carlo over orientations) in parallel",
        description="Run a study: shape (lam = 2..20), orientation (named, single-axis, 6x6 grid), "
                    "position (24 off-centre runs), random (N orientations uniform on SO(3)), tube (the "
                    "sphere and the flat lam = 10 cube in tubes of r_c = 3..6 and two bubble lengths), foam "
                    "(off-centre objects through 6 films, N random orientations through 4 films, and a foam "
                    "of short bubbles), aspect (27 spheroids of one volume, c/a = 0.25..4, axis vertical, "
                    "horizontal and tilted by pi/6) or wetting (the sphere and the flat lam = 10 cube at "
                    "contact angles 30..150 degrees). One HDF5 file per run and a summary table in --out. "
                    "Running it again skips finished runs, resumes interrupted ones and retries failed ones. "
                    "One sweep at a time per directory; the workers end with the sweep, however it ends.",
    )
    p.add_argument("study", choices=KINDS, help="which study")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="the sweep directory (created if missing; the same study's sweep is completed, another "
                        "study's is an error unless --force)")
    add_force_option(p, "a directory that holds another study's sweep or files a sweep writes; its files")
    add_config_options(p)
    add_fall_options(p, "the fall (applies to every run)")
    sweep = p.add_argument_group("the sweep")
    sweep.add_argument("--select", nargs="+", metavar="PATTERN", default=None,
                       help="only the runs whose names match these glob patterns (e.g. 'lam1*' grid_*)")
    sweep.add_argument("--n", type=parse_int, default=100, metavar="N",
                       help=f"random, foam: how many random orientations, 1 to {MAX_RUNS} (default 100)")
    sweep.add_argument("--sample-seed", type=parse_int, default=0, metavar="S",
                       help="random, foam: seed of the orientation sample, 0 to 2**63 - 1 (default 0)")
    sweep.add_argument("--workers", type=parse_int, default=None, metavar="N",
                       help=f"local worker processes, 1 to {MAX_WORKERS}, within the machine's memory (default: "
                            f"the number of cores)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="run on this Dask scheduler (tcp://host:8786 or host:8786) instead of locally")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)
