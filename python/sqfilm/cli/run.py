"""``sqfilm run``: drop the object through the film (the quasi-static fall) and record it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.config import Config, check_field
from ..io.outputs import FileLock, OutputPlan, atomic_output
from .options import (PROG, InputError, add_config_options, add_fall_options, add_force_option, add_pose_options,
                      config_from_args, steps_text)

__all__ = ['add_parser', 'run', 'raised_start']


#: What a resumed run may change: how long it goes on and how hard the solver tries (a failed run
#: is retried from its last good step with a larger iteration limit).
_RESUME_OVERRIDES = ("max_steps", "max_solver_iterations")


def raised_start(cfg: Config, args: argparse.Namespace) -> Config:
    """``cfg`` with z0 raised so that the object starts above the free film, if z0 was not given.

    The default z0 = 6.2 leaves a flat cube 0.18 above the film, but a tilted cube reaches lower:
    as the sweeps do (:func:`sqfilm.studies.catalogue.start_above_film`), its start is raised until
    its lowest point is 0.1 above the film (and a note says so on stderr). A z0 given as an
    option or in the config file is kept as it is (and refused if too low).

    Parameters
    ----------
    cfg : Config
        The run's config from the command line.
    args : argparse.Namespace
        The parsed options (``cfg_z0`` and ``config`` tell whether z0 was given).

    Returns
    -------
    Config
        ``cfg``, or a copy with a higher z0.
    """
    from ..core.config import read_toml
    from ..studies.catalogue import START_CLEARANCE, start_above_film

    given = args.cfg_z0 is not None or (args.config is not None and "z0" in read_toml(args.config))
    if given:
        return cfg
    raised = start_above_film(cfg)
    if raised.z0 > cfg.z0 + 1e-6:  # not the rounding of a default that already starts there
        print(f"{PROG}: note: z0 = {raised.z0:g} (the default {cfg.z0:g} raised: the object, tilted, starts "
              f"{START_CLEARANCE:g} above the free film; give --z0 to choose)", file=sys.stderr)
    return raised


def _resume_plan(args: argparse.Namespace):
    """The file to continue, its figure and the overrides, checked before any work."""
    given = sorted(k[4:] for k, v in vars(args).items() if k.startswith("cfg_") and v is not None
                   and k[4:] not in _RESUME_OVERRIDES)
    if given or args.preset is not None or args.config is not None or args.out is not None:
        what = ", ".join(["--" + g.replace("_", "-") for g in given]
                         + (["--preset"] if args.preset is not None else [])
                         + (["--config"] if args.config is not None else [])
                         + (["--out"] if args.out is not None else []))
        raise InputError(f"--resume continues the run with the config stored in its file; only "
                         f"--max-steps, --max-solver-iterations, --force and --quiet may be given with it (got {what})")
    out = Path(args.resume)
    if not out.is_file():
        raise InputError(f"--resume: no such file: {args.resume}" if not out.exists() else
                         f"--resume {args.resume} is not a run file")
    overrides = {}
    for name in _RESUME_OVERRIDES:  # checked like every other source of these values
        value = getattr(args, "cfg_" + name)
        if value is not None:
            try:
                overrides[name] = check_field(name, value)
            except ValueError as exc:
                raise InputError(str(exc)) from None
    holder = FileLock.holder_text(out)
    if holder is not None:
        raise InputError(f"--resume {args.resume} is being written by another process{holder}; it was not touched")
    plan = OutputPlan(force=True)  # the run's own figure is rewritten with it
    plan.input(out, "--resume")
    figure = plan.file(out.with_suffix(".png"), "--resume", what="its figure")
    return out, figure, overrides


def run(args: argparse.Namespace) -> int:
    """``sqfilm run``: the quasi-static fall (or its resumption), written to HDF5 with its figure.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the subcommand.

    Returns
    -------
    int
        The exit code: 0 done, 1 a solver failure (bad input raises, for exit code 2).
    """
    if args.resume is not None:
        out, figure, overrides = _resume_plan(args)
    else:
        if args.out is None:
            raise InputError("the following arguments are required: --out (or --resume RUN.h5)")
        cfg = raised_start(config_from_args(args), args)
        try:
            cfg.check_fall_start()
        except ValueError as exc:
            raise InputError(str(exc)) from None
        plan = OutputPlan(force=args.force)
        plan.input(args.config, "--config")
        out = plan.file(args.out, "--out", in_place=True)
        figure = plan.file(out.with_suffix(".png"), "--out", what="its figure")
    try:  # lazy: the C++ core is needed only from here on
        from ..engine.fall import resume, simulate
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None
    try:
        if args.resume is not None:
            traj = resume(out, progress=not args.quiet, **overrides)  # a damaged file: ValueError, untouched
            cfg = Config.from_dict(_stored_config(out))
        else:
            traj = simulate(cfg, out=out, progress=not args.quiet, overwrite=args.force)
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"{out} keeps every finished step (status stopped); "
                                f"continue with: sqfilm run --resume {out}") from None
    if len(traj.rows) >= 2:
        from ..analysis.figures import fall_figure

        fig = fall_figure(out)  # the figure `sqfilm plot RUN.h5` draws
        with atomic_output(figure, overwrite=args.force or args.resume is not None) as tmp:
            fig.savefig(tmp, format="png")
    events = list(traj.events)
    print(f"fall of lam = {cfg.lam} from z0 = {cfg.z0:g}: {len(traj.rows)} steps; attached at step "
          f"{steps_text(events, 'attach')}, detached at step {steps_text(events, 'detach')}; status "
          f"{traj.status}; written to {out}" + (f" and {figure}" if len(traj.rows) >= 2 else ""))
    return 0 if traj.status.finished else 1


def _stored_config(path: Path) -> dict:
    from ..io.h5io import load

    return load(path)["config"]


def add_parser(subparsers) -> None:
    """The ``run`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    p = subparsers.add_parser(
        "run",
        help="drop the object through the film (the quasi-static fall) and record it",
        description="The quasi-static fall: equilibrate, move by epsilon F, turn by epsilon tau, until "
                    "the film has detached. Writes the HDF5 trajectory and a figure next to it (the --out "
                    "name with .png). Ctrl-C or a kill keeps every finished step; --resume continues from "
                    "there. Every value is checked before any work: exit 2 and one line naming it if it "
                    "is outside its range. Unless --z0 is given (or z0 in --config), a tilted object starts "
                    "higher than 6.2 if needed, so that its lowest point is 0.1 above the free film.",
    )
    add_config_options(p)
    add_pose_options(p)
    add_fall_options(p, "the fall")
    p.add_argument("--out", metavar="FILE.h5", default=None,
                   help="the HDF5 trajectory to write (its figure goes to FILE.png); an existing file is an "
                        "error unless --force")
    p.add_argument("--resume", metavar="RUN.h5", default=None,
                   help="continue an interrupted run after its last finished step (same config) and rewrite its "
                        "figure RUN.png; a damaged file is refused and left as it is")
    add_force_option(p, "--out and its figure")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)
