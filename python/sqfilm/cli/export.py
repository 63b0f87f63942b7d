"""``sqfilm export``: write a snapshot of a run's film as a mesh file for ParaView and other viewers."""

from __future__ import annotations

import argparse

from ..io.outputs import OutputPlan
from .options import add_force_option, parse_int

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm export``: one snapshot of a run as a mesh file."""
    from ..io.export import export_snapshot, export_target  # no core needed: h5py and meshio only

    step, out, fmt = export_target(args.run, step=args.step, out=args.out, fmt=args.format)  # ValueError: exit 2
    plan = OutputPlan(force=args.force)
    plan.input(args.run, "RUN.h5")
    plan.file(out, "--out" if args.out is not None else "the default --out")
    print(export_snapshot(args.run, step=step, out=out, fmt=fmt, overwrite=args.force))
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
                   help="the mesh file to write (default: <RUN>_step<N>.vtu next to RUN.h5); an existing file "
                        "is an error unless --force")
    p.add_argument("--format", default=None, choices=FORMATS,
                   help="the mesh format (default: from the suffix of --out, else vtu)")
    add_force_option(p, "the mesh file")
    p.set_defaults(handler=run)
