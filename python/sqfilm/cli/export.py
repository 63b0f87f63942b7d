"""``sqfilm export``: write a snapshot of a run's film as a mesh file for ParaView and other viewers."""

from __future__ import annotations

import argparse

from .options import parse_int

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm export``: one snapshot of a run as a mesh file."""
    from ..io.export import export_snapshot  # no core needed: h5py and meshio only

    print(export_snapshot(args.run, step=args.step, out=args.out, fmt=args.format))  # ValueError: exit 2
    return 0


def add_parser(subparsers) -> None:
    """The ``export`` subcommand."""
    from ..io.export import FORMATS

    p = subparsers.add_parser(
        "export",
        help="write the film of one snapshot of a run as a mesh (VTU, PLY, OBJ) for ParaView",
        description="Write the film mesh stored in snapshots/<step> of a trajectory file (written with "
                    "--snapshot-every N) as VTU (with the point data z), PLY or OBJ, via meshio.",
    )
    p.add_argument("run", metavar="RUN.h5", help="the trajectory file")
    p.add_argument("--step", type=parse_int, default=None, metavar="N",
                   help="the step of the snapshot (default: the last snapshot)")
    p.add_argument("--out", default=None, metavar="FILE.vtu|.ply|.obj",
                   help="the mesh file to write (default: <RUN>_step<N>.vtu next to RUN.h5)")
    p.add_argument("--format", default=None, choices=FORMATS,
                   help="the mesh format (default: from the suffix of --out, else vtu)")
    p.set_defaults(handler=run)
