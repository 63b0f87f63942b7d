"""``sqfilm equilibrium``: the equilibrated film for one fixed pose of the object."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ..core.config import Config
from ..io.outputs import OutputPlan
from .options import (PROG, InputError, add_config_options, add_force_option, add_pose_options, config_from_args,
                      parse_float, parse_int)

__all__ = ['add_parser', 'run']


def _summary(result, cfg: Config) -> str:
    def vec(v) -> str:
        return "(" + ", ".join(f"{x:+.6f}" for x in v) + ")"

    state = "attached" if result.attached else "free"
    status = "converged" if result.converged else f"NOT converged ({result.reason})"
    corrected = []
    if result.correction is not None:
        c = result.correction
        corrected = [f"  correction     area {c['area']:+.2e}, dp {c['dp']:+.2e}, F {vec(c['force'])} (included above)"]
    return "\n".join([
        f"equilibrium at centre ({cfg.x0:g}, {cfg.y0:g}, {cfg.z0:g}), lam = {cfg.lam}: {state} film, {status}",
        f"  area           {result.area:.8f}",
        f"  dp             {result.dp:+.8f}",
        f"  volume_lower   {result.volume_lower:.8f}  (target {cfg.target_volume:.8f})",
        f"  contact_length {result.contact_length:.8f}",
        f"  Fn             {vec(result.Fn)}",
        f"  Fp             {vec(result.Fp)}",
        f"  taun           {vec(result.taun)}",
        f"  taup           {vec(result.taup)}",
        *corrected,
        f"  mesh           {result.n_vertices} vertices, {result.n_faces} faces",
        f"  solver         {result.iterations} iterations, {result.seconds:.3f} s",
    ])


def _richardson_summary(x) -> str:
    lines = [f"  richardson     edges {', '.join(f'{e:g}' for e in x.edges)} "
             f"({', '.join(str(r.n_faces) for r in x.results)} faces), order {x.order:g}"]
    for k in ("area", "dp"):
        lines.append(f"    {k:<12} {x.values[k]:.8f} +- {x.errors[k]:.1e}")
    for k in ("Fn", "Fp", "taun", "taup"):
        v, e = x.values[k], x.errors[k]
        lines.append(f"    {k:<12} ({', '.join(f'{a:+.6f}' for a in v)}) +- ({', '.join(f'{b:.1e}' for b in e)})")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """``sqfilm equilibrium``: one equilibrium, printed (or as JSON), optionally drawn.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of the subcommand.

    Returns
    -------
    int
        The exit code: 0 done, 1 a solver failure (bad input raises, for exit code 2).
    """
    cfg = config_from_args(args)
    if args.richardson is not None:
        from ..core.richardson import richardson_levels

        try:  # checked before any work
            richardson_levels(cfg, levels=args.richardson, ratio=args.richardson_ratio)
        except ValueError as exc:
            raise InputError(str(exc)) from None
    png = None
    if args.png is not None:
        plan = OutputPlan(force=args.force)
        plan.input(args.config, "--config")
        png = plan.file(args.png, "--png")
    try:  # lazy: the C++ core is needed only from here on
        from ..core.equilibria import equilibrium
    except ImportError as exc:
        raise RuntimeError(f"the sqfilm core is not available ({exc})") from None

    result = equilibrium(cfg, centre=cfg.initial_centre(), R=cfg.initial_rotation(), attached=args.attached)
    check = None
    if args.check_virtual_work:
        from ..core.equilibria import virtual_work

        vw = virtual_work(cfg, centre=cfg.initial_centre(), R=cfg.initial_rotation(), attached=args.attached)
        scale = float(np.linalg.norm(vw.direct_force)) or 1.0
        check = {
            "force": vw.force.tolist(), "torque": vw.torque.tolist(),
            "direct_force": vw.direct_force.tolist(), "direct_torque": vw.direct_torque.tolist(),
            "force_difference": vw.force_difference.tolist(),
            "torque_difference": vw.torque_difference.tolist(),
            "relative_difference": float(max(np.linalg.norm(vw.force_difference),
                                             np.linalg.norm(vw.torque_difference)) / scale),
            "step": vw.step,
        }
    extrapolated = None
    if args.richardson is not None:
        from ..core.richardson import richardson

        extrapolated = richardson(cfg, centre=cfg.initial_centre(), R=cfg.initial_rotation(), attached=args.attached,
                                  levels=args.richardson, ratio=args.richardson_ratio, finest=result)
    if args.json:
        out = result.to_json_dict()
        if check is not None:
            out["virtual_work"] = check
        if extrapolated is not None:
            out["richardson"] = extrapolated.to_json_dict()
        print(json.dumps(out))
    else:
        print(_summary(result, cfg))
        if extrapolated is not None:
            print(_richardson_summary(extrapolated))
        if check is not None:
            print(f"  virtual work   F = {np.round(check['force'], 6).tolist()}, "
                  f"tau = {np.round(check['torque'], 6).tolist()}, "
                  f"relative difference {check['relative_difference']:.2e}")
    if png is not None:
        from ..analysis.plotting import plot_film, superquadric_outline

        outline = superquadric_outline(cfg.lam, cfg.r_s, cfg.initial_centre(), cfg.initial_rotation(), shape=cfg.shape)
        title = f"lam = {cfg.lam}, z0 = {cfg.z0:g}, area = {result.area:.5f}"
        plot_film(result.vertices, result.faces, png, title=title, object_outline=outline, overwrite=args.force)
    if not result.converged:
        print(f"{PROG}: warning: the equilibrium did not converge: {result.reason}", file=sys.stderr)
        return 1
    return 0


def add_parser(subparsers) -> None:
    """The ``equilibrium`` subcommand.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``sqfilm``.
    """
    p = subparsers.add_parser(
        "equilibrium",
        help="equilibrate the film for one fixed pose of the object",
        description="Equilibrate the film for one fixed pose of the object and report area, "
                    "pressure jump, forces and torques.",
    )
    add_config_options(p)
    add_pose_options(p)
    state = p.add_mutually_exclusive_group()
    state.add_argument("--attached", dest="attached", action="store_const", const=True, default=None,
                       help="the attached film, also where it is only metastable")
    state.add_argument("--free", dest="attached", action="store_const", const=False,
                       help="the free film")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--png", metavar="PATH", default=None,
                   help="save a picture of the film (PNG); an existing file is an error unless --force")
    add_force_option(p, "--png")
    p.add_argument("--richardson", nargs="?", type=parse_int, const=2, default=None, metavar="LEVELS",
                   help="also solve at LEVELS (2, default, or 3) edges edge * ratio^k and print the Richardson "
                        "extrapolation at order 2 with an error estimate (key 'richardson' in --json; needs "
                        "--correction off)")
    p.add_argument("--richardson-ratio", type=parse_float, default=2.0, metavar="RATIO",
                   help="edge ratio between Richardson levels, 1.2 to 4 (default 2)")
    p.add_argument("--check-virtual-work", action="store_true",
                   help="also estimate force and torque as -dA/dpose at fixed volumes and report "
                        "the difference from Fn + Fp of the film it differentiates (key "
                        "'virtual_work' in --json)")
    p.set_defaults(handler=run)
