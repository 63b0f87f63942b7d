"""``sqfilm movie``: a movie of a fall, one frame per snapshot of the film (MP4 or GIF)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..io.outputs import OutputPlan
from .options import add_force_option, parse_float

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm movie``: write the movie and print its path.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the ``movie`` subcommand.

    Returns
    -------
    int
        The exit code, 0 (bad input raises ValueError, for exit code 2).
    """
    from ..analysis.movie import make_movie, movie_format  # no core needed: h5py, matplotlib, imageio

    out = Path(args.out) if args.out is not None else Path(args.run).with_suffix(".mp4")
    movie_format(out)  # ValueError: exit 2
    plan = OutputPlan(force=args.force)
    plan.input(args.run, "RUN.h5")
    plan.file(out, "--out" if args.out is not None else "the default --out")
    print(make_movie(args.run, out, fps=args.fps, overwrite=args.force))
    return 0


def add_parser(subparsers) -> None:
    """The ``movie`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    p = subparsers.add_parser(
        "movie",
        help="a movie of a fall: the film coloured by height and the object, one frame per snapshot",
        description="Draw every snapshot of a run (written with --snapshot-every N) as one frame: the film "
                    "coloured by height and the object at its pose, from the side and in perspective, with "
                    "z0 and the forces written on it; encoded as MP4 (H.264, imageio-ffmpeg) or GIF.",
    )
    p.add_argument("run", metavar="RUN.h5", help="the run file")
    p.add_argument("--out", default=None, metavar="FILE.mp4|.gif",
                   help="the movie to write (default: RUN.mp4 next to RUN.h5); an existing file is an error "
                        "unless --force")
    p.add_argument("--fps", type=parse_float, default=8.0, metavar="N", help="frames per second (default 8)")
    add_force_option(p, "the movie")
    p.set_defaults(handler=run)
