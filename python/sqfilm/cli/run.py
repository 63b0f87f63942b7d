"""``sqfilm run``: drop the object through the film (the quasi-static fall) and record it."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.config import Config
from .options import InputError, add_config_options, add_fall_options, add_pose_options, config_from_args, steps_text

__all__ = ['add_parser', 'run']


#: What a resumed run may change: how long it goes on and how hard the solver tries (a failed run
#: is retried from its last good step with a larger iteration limit).
_RESUME_OVERRIDES = ("max_steps", "max_solver_iterations")


def run(args: argparse.Namespace) -> int:
    """``sqfilm run``: the quasi-static fall (or its resumption), written to HDF5 with its figure."""
    if args.resume is not None:
        given = sorted(k[4:] for k, v in vars(args).items() if k.startswith("cfg_") and v is not None
                       and k[4:] not in _RESUME_OVERRIDES)
        if given or args.config is not None or args.out is not None:
            what = ", ".join(["--" + g.replace("_", "-") for g in given]
                             + (["--config"] if args.config is not None else [])
                             + (["--out"] if args.out is not None else []))
            raise InputError(f"--resume continues the run with the config stored in its file; only "
                             f"--max-steps, --max-solver-iterations and --quiet may be given with it (got {what})")
        out = Path(args.resume)
        if not out.is_file():
            raise InputError(f"--resume: no such file: {args.resume}")
        overrides = {name: getattr(args, "cfg_" + name) for name in _RESUME_OVERRIDES
                     if getattr(args, "cfg_" + name) is not None}
    else:
        if args.out is None:
            raise InputError("the following arguments are required: --out (or --resume RUN.h5)")
        cfg = config_from_args(args)
        out = Path(args.out)
        if out.is_dir() or not out.parent.exists():
            raise InputError(f"--out must be a file in an existing directory, got {args.out}")
    try:  # lazy: the C++ core is needed only from here on
        from ..engine.fall import resume, simulate
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None
    try:
        if args.resume is not None:
            try:
                traj = resume(out, progress=not args.quiet, **overrides)
            except (OSError, KeyError) as exc:
                raise InputError(f"--resume: cannot continue {args.resume}: {exc}") from None
            cfg = Config.from_dict(_stored_config(out))
        else:
            traj = simulate(cfg, out=out, progress=not args.quiet)
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"{out} keeps every finished step (status stopped); "
                                f"continue with: sqfilm run --resume {out}") from None
    figure = out.with_suffix(".png")
    if len(traj.rows) >= 2:
        from ..analysis.figures import fall_figure

        fall_figure(out).savefig(figure)  # the figure `sqfilm plot RUN.h5` draws
    events = list(traj.events)
    print(f"fall of lam = {cfg.lam} from z0 = {cfg.z0:g}: {len(traj.rows)} steps; attached at step "
          f"{steps_text(events, 'attach')}, detached at step {steps_text(events, 'detach')}; status "
          f"{traj.status}; written to {out}" + (f" and {figure}" if len(traj.rows) >= 2 else ""))
    return 0 if traj.status.finished else 1


def _stored_config(path: Path) -> dict:
    from ..io.h5io import load

    return load(path)["config"]


def add_parser(subparsers) -> None:
    """The ``run`` subcommand."""
    p = subparsers.add_parser(
        "run",
        help="drop the object through the film (the quasi-static fall) and record it",
        description="The quasi-static fall: equilibrate, move by epsilon F, turn by epsilon tau, until "
                    "the film has detached. Writes the HDF5 trajectory and a figure next to it. "
                    "Ctrl-C keeps every finished step; --resume continues from there.",
    )
    add_config_options(p)
    add_pose_options(p)
    add_fall_options(p, "the fall")
    p.add_argument("--out", metavar="FILE.h5", default=None, help="the HDF5 trajectory to write")
    p.add_argument("--resume", metavar="RUN.h5", default=None,
                   help="continue an interrupted run after its last finished step (same config)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)
