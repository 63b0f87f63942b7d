"""``sqfilm export``: a run's film as mesh files for ParaView and other viewers (one snapshot, or
every snapshot with the object as a time series)."""

from __future__ import annotations

import argparse

from ..io.outputs import OutputPlan
from .options import InputError, add_force_option, parse_int

__all__ = ['add_parser', 'run']


def run(args: argparse.Namespace) -> int:
    """``sqfilm export``: one snapshot of a run as a mesh file, or every snapshot as a series.

    Every file it writes is checked before anything is written (an existing one is refused unless
    ``--force``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the ``export`` subcommand.

    Returns
    -------
    int
        The exit code, 0 (bad input raises, for exit code 2).
    """
    plan = OutputPlan(force=args.force)
    plan.input(args.run, "RUN.h5")
    if args.all:  # no core needed: h5py and meshio only
        given = [flag for flag, value in (("--step", args.step), ("--format", args.format)) if value is not None]
        if given:
            raise InputError(f"--all writes every snapshot as VTU files and a .pvd collection: "
                             f"{' and '.join(given)} cannot be given with it")
        from ..io.series import export_series, series_files

        directory, files = series_files(args.run, out=args.out)  # ValueError: exit 2
        option = "--out" if args.out is not None else "the default --out"
        plan.directory(directory, option)
        for path in files:
            plan.file(path, option)
        print(export_series(args.run, out=directory, overwrite=args.force))
        return 0
    from ..io.export import export_snapshot, export_target

    step, out, fmt = export_target(args.run, step=args.step, out=args.out, fmt=args.format)  # ValueError: exit 2
    plan.file(out, "--out" if args.out is not None else "the default --out")
    print(export_snapshot(args.run, step=step, out=out, fmt=fmt, overwrite=args.force))
    return 0


def add_parser(subparsers) -> None:
    """The ``export`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    from ..io.export import FORMATS

    p = subparsers.add_parser(
        "export",
        help="write the film of a run's snapshots as meshes (VTU, PLY, OBJ) for ParaView",
        description="Write the film mesh stored in snapshots/<step> of a trajectory file (written with "
                    "--snapshot-every N) as VTU (with the point data z and tag), PLY or OBJ, via meshio; "
                    "with --all, every snapshot and the object at its pose as VTU files and a ParaView "
                    "collection DIR/<RUN>.pvd (time = step; z0 and the forces as field data).",
    )
    p.add_argument("run", metavar="RUN.h5", help="the trajectory file")
    p.add_argument("--all", action="store_true",
                   help="every snapshot, film and object, as a ParaView time series in the directory --out")
    p.add_argument("--step", type=parse_int, default=None, metavar="N",
                   help="the step of the snapshot (default: the last snapshot)")
    p.add_argument("--out", default=None, metavar="FILE.vtu|.ply|.obj|DIR",
                   help="the mesh file to write (default: <RUN>_step<N>.vtu next to RUN.h5); with --all "
                        "the directory (default: <RUN>_series next to RUN.h5); an existing file is an error "
                        "unless --force")
    p.add_argument("--format", default=None, choices=FORMATS,
                   help="the mesh format (default: from the suffix of --out, else vtu)")
    add_force_option(p, "the mesh files")
    p.set_defaults(handler=run)
