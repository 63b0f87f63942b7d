"""``sqfilm probe``: move the object along a prescribed vertical path and record the film."""

from __future__ import annotations

import argparse

from ..core.config import Config
from ..io.outputs import OutputPlan
from .options import (InputError, add_config_options, add_force_option, add_option, add_pose_options, config_help,
                      config_values, parse_float, parse_int, steps_text)

__all__ = ['add_parser', 'run']

#: The path's options, as the messages name them.
_PATH_NAMES = ("--z-from", "--z-to", "--dz")


def _probe_config(args: argparse.Namespace) -> Config:
    """The Config of a probe: the options, with ``z0 = z_from`` (so the start pose is checked)."""
    if args.cfg_z0 is not None:
        raise InputError("--z0 is not used by probe: the path starts at --z-from")
    values = config_values(args)
    values["z0"] = args.z_from
    try:
        return Config.from_dict(values)
    except ValueError as exc:
        text = str(exc)
        if text.startswith("z0 "):  # the start pose is the one given by --z-from
            raise InputError("--z-from" + text[2:]) from None
        prefix = f"{args.config}: " if args.config is not None else ""
        raise InputError(prefix + text) from None


def run(args: argparse.Namespace) -> int:
    """``sqfilm probe``: the film along a prescribed vertical path, written to HDF5.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the subcommand.

    Returns
    -------
    int
        The exit code: 0 done, 1 a solver failure (bad input raises, for exit code 2).
    """
    cfg = _probe_config(args)
    from ..engine.paths import check_path  # no core: the path's size is checked before any core import

    try:
        check_path(cfg, args.z_from, args.z_to, args.dz, names=_PATH_NAMES)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    plan = OutputPlan(force=args.force)
    plan.input(args.config, "--config")
    out = plan.file(args.out, "--out", in_place=True)
    try:  # lazy: the C++ core is needed only from here on
        from ..engine.probe import descent_poses, probe
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None

    poses = descent_poses(cfg, args.z_from, args.z_to, args.dz)
    traj = probe(cfg, poses, out=str(out), progress=not args.quiet, snapshot_every=cfg.snapshot_every,
                 overwrite=args.force)
    events = list(traj.events)
    print(f"probe of lam = {cfg.lam} from z = {args.z_from:g} to {args.z_to:g} in steps of {args.dz:g}: "
          f"{len(poses)} poses, {len(traj.rows)} recorded; attached at step {steps_text(events, 'attach')}, "
          f"detached at step {steps_text(events, 'detach')}; status {traj.status}; written to {args.out}")
    return 0 if traj.status.finished else 1


def add_parser(subparsers) -> None:
    """The ``probe`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    from ..engine.paths import MAX_PROBE_POSES, MIN_DZ

    p = subparsers.add_parser(
        "probe",
        help="move the object along a prescribed vertical path and record the film",
        description="Move the object along a prescribed vertical path (no dynamics), from --z-from "
                    "to --z-to in steps of --dz, and record the equilibrated film at each pose. "
                    f"At most {MAX_PROBE_POSES} poses; every value is checked before any work.",
    )
    add_config_options(p)
    add_pose_options(p)
    path = p.add_argument_group("path")
    path.add_argument("--z-from", dest="z_from", type=parse_float, required=True, metavar="Z",
                      help="centre height of the first pose [L]: the object inside the tube and above the film")
    path.add_argument("--z-to", dest="z_to", type=parse_float, required=True, metavar="Z",
                      help="centre height of the last pose [L]: the object inside the tube")
    path.add_argument("--dz", dest="dz", type=parse_float, required=True, metavar="DZ",
                      help=f"step between poses [L]: between {MIN_DZ:g} and the tube height h (the direction is "
                           f"from --z-from to --z-to)")
    p.add_argument("--out", metavar="FILE.h5", required=True,
                   help="the HDF5 file to write; an existing file is an error unless --force")
    add_force_option(p, "--out")
    add_option(p, "--snapshot-every", "snapshot_every", parse_int, config_help("snapshot_every").replace("steps", "poses"),
               metavar="N")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)
