"""``sqfilm probe``: move the object along a prescribed vertical path and record the film."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..core.config import Config
from .options import InputError, add_config_options, add_option, add_pose_options, config_from_args, parse_float, parse_int, steps_text

__all__ = ['add_parser', 'run', 'MAX_PROBE_POSES']


#: The most poses one probe may visit.
MAX_PROBE_POSES = 100_000


def _probe_pose_count(z_from: float, z_to: float, dz: float) -> int:
    """The number of poses of the path ``z_from -> z_to`` in steps of ``dz`` (both ends included)."""
    span = abs(z_to - z_from)
    return int(math.ceil(span / dz - 1e-9)) + 1


def _probe_config(args: argparse.Namespace) -> Config:
    """The Config of a probe: the options, with ``z0 = z_from`` (so the start pose is checked);
    the end pose ``z_to`` is checked the same way."""
    args.cfg_z0 = args.z_from
    try:
        cfg = config_from_args(args)
    except InputError as exc:
        text = str(exc)
        if text.startswith("z0 "):  # the start pose is the one given by --z-from
            raise InputError("--z-from" + text[2:]) from None
        raise
    try:
        cfg.replace(z0=args.z_to)
    except ValueError as exc:
        text = str(exc)
        raise InputError("--z-to" + text[2:] if text.startswith("z0 ") else f"--z-to: {text}") from None
    return cfg


def _check_probe_args(args: argparse.Namespace) -> None:
    if args.cfg_z0 is not None:
        raise InputError("--z0 is not used by probe: the path starts at --z-from")
    for flag, value in (("--z-from", args.z_from), ("--z-to", args.z_to), ("--dz", args.dz)):
        if not math.isfinite(value):
            raise InputError(f"{flag} must be a finite number, got {value!r}")
    if not args.dz > 0.0:
        raise InputError(f"--dz must be a positive number (the path goes from --z-from to --z-to), got {args.dz!r}")
    if args.z_from == args.z_to:
        raise InputError(f"--z-from and --z-to must differ, both are {args.z_from!r}")
    count = _probe_pose_count(args.z_from, args.z_to, args.dz)
    if count > MAX_PROBE_POSES:
        raise InputError(f"the path from z = {args.z_from!r} to {args.z_to!r} in steps of --dz {args.dz!r} "
                         f"has {count} poses, more than {MAX_PROBE_POSES}; use a larger --dz")
    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"--out {args.out} is a directory, not a file")
    if not out.resolve().parent.is_dir():
        raise InputError(f"--out {args.out}: the directory {out.resolve().parent} does not exist")


def run(args: argparse.Namespace) -> int:
    """``sqfilm probe``: the film along a prescribed vertical path, written to HDF5."""
    _check_probe_args(args)
    cfg = _probe_config(args)
    try:  # lazy: the C++ core is needed only from here on
        from ..engine.probe import descent_poses, probe
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None

    poses = descent_poses(cfg, args.z_from, args.z_to, args.dz)
    traj = probe(cfg, poses, out=args.out, progress=not args.quiet, snapshot_every=cfg.snapshot_every)
    events = list(traj.events)
    print(f"probe of lam = {cfg.lam} from z = {args.z_from:g} to {args.z_to:g} in steps of {args.dz:g}: "
          f"{len(poses)} poses, {len(traj.rows)} recorded; attached at step {steps_text(events, 'attach')}, "
          f"detached at step {steps_text(events, 'detach')}; status {traj.status}; written to {args.out}")
    return 0 if traj.status.finished else 1


def add_parser(subparsers) -> None:
    """The ``probe`` subcommand."""
    p = subparsers.add_parser(
        "probe",
        help="move the object along a prescribed vertical path and record the film",
        description="Move the object along a prescribed vertical path (no dynamics), from --z-from "
                    "to --z-to in steps of --dz, and record the equilibrated film at each pose.",
    )
    add_config_options(p)
    add_pose_options(p)
    path = p.add_argument_group("path")
    path.add_argument("--z-from", dest="z_from", type=parse_float, required=True, metavar="Z",
                      help="centre height of the first pose")
    path.add_argument("--z-to", dest="z_to", type=parse_float, required=True, metavar="Z",
                      help="centre height of the last pose")
    path.add_argument("--dz", dest="dz", type=parse_float, required=True, metavar="DZ",
                      help="step between poses (> 0; the direction is from --z-from to --z-to)")
    p.add_argument("--out", metavar="FILE.h5", required=True, help="the HDF5 file to write")
    add_option(p, "--snapshot-every", "snapshot_every", parse_int,
            "store the film mesh every N poses (default 0 = never)", metavar="N")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)
