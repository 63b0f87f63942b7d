"""The equilibrated film for one fixed pose of the object.

This is the thin layer between :class:`~sqfilm.Config` and the C++ core: it builds the constraint
surfaces and the initial film (an attached one by the core's continuation from a pose where the
attached state is known exactly), runs the minimiser, and packs forces and mesh into an
:class:`~sqfilm.results.EquilibriumResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .config import SIZING_GROWTH, Config
from .native import native
from .results import EquilibriumResult, FilmForces
from .rotations import axis_rotation

__all__ = ["equilibrium", "virtual_work", "film_virtual_work", "VirtualWork", "solver_options", "make_object",
           "build_film", "solve", "sizing", "pierces", "film_forces"]


def solver_options(cfg: Config, upkeep: bool = True):
    """The core's SolverOptions for ``cfg`` (tolerances, method, jiggle, seed)."""
    C = native()
    o = C.SolverOptions()
    o.method = C.Method.newton if cfg.method == "newton" else C.Method.gradient
    o.tol_area_rel = cfg.tol
    o.tol_grad = cfg.grad_tol
    o.max_iterations = cfg.max_solver_iterations
    o.jiggle = cfg.jiggle
    o.seed = cfg.seed
    o.upkeep = upkeep
    return o


def make_object(cfg: Config, centre, R):
    """The super-quadric at ``centre`` (3,) with rotation ``R`` (3, 3), checked to fit the tube."""
    C = native()
    centre = np.asarray(centre, dtype=float).reshape(3)
    R = np.asarray(R, dtype=float).reshape(3, 3)
    if not np.all(np.isfinite(centre)):
        raise ValueError(f"centre must be finite, got {centre.tolist()}")
    if not np.all(np.isfinite(R)) or np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
        raise ValueError("R must be a rotation matrix (orthonormal, det +1)")
    obj = C.SuperQuadric(cfg.lam, cfg.r_s, centre, R)
    if obj.max_radius() >= cfg.r_c:
        raise ValueError(f"the object at (x0, y0) = ({centre[0]:g}, {centre[1]:g}) reaches the tube wall "
                         f"(radius r_c = {cfg.r_c:g})")
    if obj.z_min() <= 0.0 or obj.z_max() >= cfg.h:
        raise ValueError(f"the object at z0 = {centre[2]:g} leaves the tube (0 < z < h = {cfg.h:g})")
    return obj


def sizing(cfg: Config):
    """The core's Sizing (target edge length field) for ``cfg``."""
    return native().Sizing(cfg.edge, cfg.edge_far_value, SIZING_GROWTH, cfg.curvature_angle)


def pierces(cfg: Config, obj, margin: float = 0.0) -> bool:
    """Whether the rest plane z = h/2 cuts the object ``obj``, at least ``margin`` deep."""
    plane = 0.5 * cfg.h
    return obj.z_min() + margin < plane < obj.z_max() - margin


def build_film(cfg: Config, obj, attached: Optional[bool] = None):
    """An initial film for the pose of ``obj``.

    ``attached=None``: attached iff the object crosses the rest plane z = h/2. ``True``: the
    attached state, equilibrated, reached by the core's continuation from the object centred on
    the rest plane (RuntimeError if the attached branch ends before the pose: no attached state
    there; a film that did not converge within the solver's budget is returned with its report).
    ``False``: the free flat film (above or below the object).
    Returns ``(film, report)`` with the continuation's solver report (None for a free film).
    """
    C = native()
    wall = C.Cylinder(cfg.r_c, cfg.h)
    if attached is None:
        attached = pierces(cfg, obj)
    if not attached:
        # The free film is flat at the height the volumes give: lower if the object is above it,
        # higher if the object sits in the lower bubble.
        if obj.z_min() > cfg.flat_height_above:
            z_film = cfg.flat_height_above
        elif obj.z_max() < cfg.flat_height_below:
            z_film = cfg.flat_height_below
        else:
            raise ValueError(f"attached=False: the object at z0 = {obj.centre[2]:g} crosses the free "
                             f"film (z = {cfg.flat_height_above:.4f} above it, {cfg.flat_height_below:.4f} below)")
        return C.Film.make_free(wall, obj, z_film, cfg.target_volume, sizing(cfg)), None

    # Attached: the core's continuation from the object centred on the rest plane with its axes on
    # the world's (the flat film is then an equilibrium), rotated and moved to the pose.
    film, report = C.Film.attached_by_continuation(wall, obj, cfg.target_volume, sizing(cfg), solver_options(cfg))
    if report.status in (C.SolveStatus.branch_ended, C.SolveStatus.loop_collapsed):
        reached = film.object.centre
        raise RuntimeError(f"no attached state at z0 = {obj.centre[2]:g}: the attached branch ends at "
                           f"z0 = {reached[2]:.4f} ({report.reason}) on the way from the centred pose")
    return film, report


def solve(cfg: Config, film, upkeep: bool = True):
    """Equilibrate ``film`` in place with the options of ``cfg``; returns the core's report."""
    return film.equilibrate(solver_options(cfg, upkeep=upkeep))


def film_forces(cfg: Config, film) -> FilmForces:
    """The forces and torques of ``film`` (a core Film at equilibrium) in the units of
    docs/model.md.

    The core works with the tension 2γ = 1 (its energy is the film area); every force, torque and
    pressure scales with the tension, so they are multiplied by 2γ here, in one place.
    """
    tension = 2.0 * cfg.gamma
    f = film.forces()
    return FilmForces(Fn=tension * f.Fn, Fp=tension * f.Fp, taun=tension * f.taun, taup=tension * f.taup,
                      dp=tension * film.dp, contact_length=f.contact_length)


def _result(cfg: Config, film, report, iterations: int, seconds: float) -> EquilibriumResult:
    forces = film_forces(cfg, film)
    C = native()
    return EquilibriumResult(
        area=report.area,
        dp=forces.dp,
        Fn=forces.Fn,
        Fp=forces.Fp,
        taun=forces.taun,
        taup=forces.taup,
        volume_lower=report.volume,
        contact_length=forces.contact_length,
        n_vertices=film.n_vertices,
        n_faces=film.n_faces,
        iterations=iterations,
        seconds=seconds,
        attached=film.attached,
        converged=report.status == C.SolveStatus.converged,
        reason=report.reason,
        vertices=film.vertices,
        faces=film.faces,
    )


def equilibrium(cfg: Config, centre=None, R=None, attached: Optional[bool] = None) -> EquilibriumResult:
    """The equilibrated film for the object at ``centre`` with orientation ``R``.

    ``centre`` defaults to ``cfg.initial_centre()``, ``R`` to ``cfg.initial_rotation()``.
    Raises ValueError for a pose outside the tube (or a free film through the object) and
    RuntimeError when an attached state was asked for where none exists.
    """
    centre = cfg.initial_centre() if centre is None else centre
    R = cfg.initial_rotation() if R is None else R
    obj = make_object(cfg, centre, R)
    film, cont = build_film(cfg, obj, attached)
    report = solve(cfg, film)
    if report.status == native().SolveStatus.loop_collapsed:
        raise RuntimeError(f"no attached state at z0 = {obj.centre[2]:g}: the contact loop collapsed")
    iterations = report.iterations + (cont.iterations if cont is not None else 0)
    seconds = report.seconds + (cont.seconds if cont is not None else 0.0)
    return _result(cfg, film, report, iterations, seconds)


@dataclass(frozen=True)
class VirtualWork:
    """Film force and torque from virtual work, next to the ones from the contact line.

    ``force`` = -2γ dA/dc and ``torque`` = -2γ dA/d(rotation angle about x, y, z), by central
    differences of equilibria at fixed volumes (same mesh, no remeshing, so that the discrete
    area is a smooth function of the pose). ``direct_force`` = Fn + Fp and ``direct_torque`` =
    taun + taup of the base equilibrium.
    """

    force: np.ndarray
    torque: np.ndarray
    direct_force: np.ndarray
    direct_torque: np.ndarray
    step: float

    @property
    def force_difference(self) -> np.ndarray:
        return self.direct_force - self.force

    @property
    def torque_difference(self) -> np.ndarray:
        return self.direct_torque - self.torque


def virtual_work(cfg: Config, centre=None, R=None, attached: Optional[bool] = None,
                 step: float = 2e-3) -> VirtualWork:
    """Independent estimate of the film's force and torque: -2γ dA/dpose at fixed bubble volumes."""
    centre = np.asarray(cfg.initial_centre() if centre is None else centre, dtype=float)
    R = np.asarray(cfg.initial_rotation() if R is None else R, dtype=float)
    obj = make_object(cfg, centre, R)
    film, _ = build_film(cfg, obj, attached)
    solve(cfg, film)
    return film_virtual_work(cfg, film, step)


def film_virtual_work(cfg: Config, film, step: float = 2e-3) -> VirtualWork:
    """:func:`virtual_work` of an equilibrated ``film`` (polished in place on its mesh first)."""
    C = native()
    centre = np.array(film.object.centre, dtype=float)
    R = np.array(film.object.R, dtype=float)
    # Polish on the final mesh without upkeep, so every perturbed film shares its connectivity.
    tight = solver_options(cfg.replace(grad_tol=min(cfg.grad_tol, 1e-10)), upkeep=False)
    film.equilibrate(tight)
    forces = film_forces(cfg, film)
    tension = 2.0 * cfg.gamma

    def area_at(c, Rm):
        # Warm from the polished film: the predictor's first-order response to the small move.
        g = film.copy()
        r = g.equilibrate_at(np.asarray(c, dtype=float), np.asarray(Rm, dtype=float), tight)
        if r.status != C.SolveStatus.converged:
            raise RuntimeError(f"virtual work: perturbed equilibrium did not converge ({r.reason}, "
                               f"residual {r.residual:.2e})")
        return r.area

    F = np.zeros(3)
    T = np.zeros(3)
    for k in range(3):
        e = np.zeros(3)
        e[k] = step
        F[k] = -tension * (area_at(centre + e, R) - area_at(centre - e, R)) / (2 * step)
        T[k] = -tension * (area_at(centre, axis_rotation(k, step) @ R)
                           - area_at(centre, axis_rotation(k, -step) @ R)) / (2 * step)
    return VirtualWork(force=F, torque=T, direct_force=forces.force, direct_torque=forces.torque, step=step)
