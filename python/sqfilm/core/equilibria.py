"""The equilibrated film for one fixed pose of the object.

This is the thin layer between :class:`~sqfilm.Config` and the C++ core: it builds the constraint
surfaces and the initial film (an attached one by the core's continuation from a pose where the
attached state is known exactly), runs the minimiser, and packs forces and mesh into an
:class:`~sqfilm.results.EquilibriumResult`.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Any, Optional, Sequence, Union

import numpy as np

from .config import Config, require_config
from .foam import FilmSpec
from .native import native
from .results import EquilibriumResult, FilmForces
from .rotations import axis_rotation

__all__ = ["equilibrium", "virtual_work", "film_virtual_work", "films_virtual_work", "VirtualWork", "solver_options",
           "make_object", "as_centre", "as_rotation", "as_attached", "build_film", "solve", "sizing", "pierces",
           "film_forces", "corrected_state", "film_spec"]

# How far inside the object the plane z = h/2 must cut for the flat cut to be a safe start of an
# attached state (a shallower hole can fall onto the small-neck saddle and close again).
_CUT_MARGIN = 0.3
# Largest vertical move of the object between two equilibria of a continuation.
_CONTINUATION_STEP = 0.05


def solver_options(cfg: Config, upkeep: bool = True):
    """The core's SolverOptions for ``cfg`` (tolerances, method, jiggle, seed).

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    upkeep : bool, optional
        Whether the mesh upkeep (split, collapse, flip, averaging) runs between solver sweeps.

    Returns
    -------
    sqfilm._core.SolverOptions
        The options of one solve.
    """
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


def as_centre(centre) -> np.ndarray:
    """``centre`` as a finite (3,) float array; ValueError for any other shape or value (a (1, 3)
    array is not silently flattened).

    Parameters
    ----------
    centre : array_like
        A centre.

    Returns
    -------
    ndarray, shape (3,)
        The centre.
    """
    try:
        c = np.array(centre, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"centre must be 3 finite numbers (x, y, z), got {centre!r}") from None
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"centre must be 3 finite numbers (x, y, z), got shape {c.shape}: {c.tolist()}")
    return c


def as_rotation(R) -> np.ndarray:
    """``R`` as a (3, 3) rotation matrix (orthonormal to 1e-9, det +1); ValueError otherwise (a
    flat 9-vector is not silently reshaped).

    Parameters
    ----------
    R : array_like
        A rotation matrix.

    Returns
    -------
    ndarray, shape (3, 3)
        The rotation.
    """
    try:
        m = np.array(R, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"R must be a 3x3 rotation matrix, got {R!r}") from None
    if m.shape != (3, 3):
        raise ValueError(f"R must be a 3x3 rotation matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)) or np.abs(m.T @ m - np.eye(3)).max() > 1e-9 or np.linalg.det(m) < 0:
        raise ValueError("R must be a rotation matrix (orthonormal, det +1)")
    return m


def as_attached(attached) -> Optional[bool]:
    """``attached`` as None, True or False; ValueError for anything else (``"yes"`` is not True).

    Parameters
    ----------
    attached : object
        The contact state asked for.

    Returns
    -------
    bool or None
        The contact state.
    """
    if attached is None or isinstance(attached, (bool, np.bool_)):
        return None if attached is None else bool(attached)
    raise ValueError(f"attached must be None (attached iff the object crosses the rest plane), True or "
                     f"False, got {attached!r}")


def make_object(cfg: Config, centre, R):
    """The super-quadric at ``centre`` (3,) with rotation ``R`` (3, 3), checked to fit the tube.

    A thread asking again for the pose and config it asked for last gets the same (immutable)
    object back.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    centre : array_like, shape (3,)
        The object's centre [r_s].
    R : array_like, shape (3, 3)
        Its orientation; column k is the body axis N_k.

    Returns
    -------
    sqfilm._core.SuperQuadric
        The object.

    Raises
    ------
    ValueError
        If the object at that pose does not fit in the tube.
    """
    key = _pose_key(cfg, centre, R)
    last = getattr(_last_object, "entry", None)
    if key is not None and last is not None and last[0] == key:
        return last[1]
    centre = as_centre(centre)
    R = as_rotation(R)
    obj = cfg.make_object(centre, R)
    if obj.max_radius() >= cfg.r_c:
        raise ValueError(f"the object at (x0, y0) = ({centre[0]:g}, {centre[1]:g}) reaches the tube wall "
                         f"(radius r_c = {cfg.r_c:g})")
    if obj.z_min() <= 0.0 or obj.z_max() >= cfg.h:
        raise ValueError(f"the object at z0 = {centre[2]:g} leaves the tube (0 < z < h = {cfg.h:g})")
    if key is not None:
        _last_object.entry = (key, obj)
    return obj


# The last object each thread made: a step of a fall asks for the object at its pose three times
# (the fall's check, the foam's and the film's tracker), each 0.2 ms of checks and of the
# object's reach. The core's SuperQuadric is immutable, so sharing it changes nothing.
_last_object = threading.local()


def _pose_key(cfg: Config, centre, R) -> Optional[tuple]:
    """The exact pose (the config and the bits of centre and R as float arrays), or None for input
    that only :func:`as_centre` and :func:`as_rotation` can judge."""
    try:
        c, m = np.asarray(centre, dtype=float), np.asarray(R, dtype=float)
    except (TypeError, ValueError):
        return None
    if c.shape != (3,) or m.shape != (3, 3):
        return None
    return cfg, c.tobytes(), m.tobytes()


def sizing(cfg: Config):
    """The core's Sizing (target edge length field) for ``cfg``.

    Parameters
    ----------
    cfg : Config
        The run's parameters.

    Returns
    -------
    sqfilm._core.Sizing
        The target edge length: ``edge`` at the object, growing as edge (1 + d / grading) with the
        distance d up to ``edge_far``. The grading is a length, so the field scales with the edge
        and refinement is self-similar.
    """
    return native().Sizing(cfg.edge, cfg.edge_far_value, cfg.edge / cfg.grading, cfg.curvature_angle)


def film_spec(cfg: Config, film: Union[int, FilmSpec, None] = None, obj=None) -> FilmSpec:
    """The film ``film`` of the tube (an index, top first, or a FilmSpec). None: the one film of a
    one-film tube; in a foam the film whose rest plane cuts ``obj`` deepest, else the first film
    below it, else the lowest.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    film : int or FilmSpec, optional
        The film.
    obj : sqfilm._core.SuperQuadric, optional
        The object, to pick the film when ``film`` is None.

    Returns
    -------
    FilmSpec
        The film.
    """
    specs = cfg.film_specs
    if isinstance(film, FilmSpec):
        return film
    if film is not None:
        if isinstance(film, bool) or not isinstance(film, (int, np.integer)) or not 0 <= film < len(specs):
            raise ValueError(f"film must be an integer between 0 and {len(specs) - 1} (top first), got {film!r}")
        return specs[int(film)]
    if len(specs) == 1 or obj is None:
        return specs[0]
    zlo, zhi = obj.z_min(), obj.z_max()
    depth = [min(s.rest_height - zlo, zhi - s.rest_height) for s in specs]
    k = int(np.argmax(depth))
    if depth[k] > 0:
        return specs[k]
    below = [s for s in specs if s.rest_height < zlo]
    return below[0] if below else specs[-1]


def pierces(cfg: Config, obj, margin: float = 0.0, film: Union[int, FilmSpec, None] = None) -> bool:
    """Whether the rest plane of ``film`` (z = h/2 for one film) cuts the object ``obj``, at least
    ``margin`` deep.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    obj : sqfilm._core.SuperQuadric
        The object at its pose.
    margin : float, optional
        How deep [r_s] the plane must cut it.
    film : int or FilmSpec, optional
        The film (:func:`film_spec`; default the one the object crosses).

    Returns
    -------
    bool
        True if ``z_min + margin < plane < z_max - margin``.
    """
    plane = film_spec(cfg, film, obj).rest_height
    return obj.z_min() + margin < plane < obj.z_max() - margin


def build_film(cfg: Config, obj, attached: Optional[bool] = None, film: Union[int, FilmSpec, None] = None,
               options: Optional[Any] = None):
    """An initial film for the pose of ``obj``.

    ``film``: which film of the tube (:func:`film_spec`). ``attached=None``: attached iff the
    object crosses its rest plane (z = h/2 for one film). ``True``: the attached state,
    equilibrated, reached by the core's continuation from the object centred on the rest plane
    (RuntimeError if the attached branch ends before the pose: no attached state there; a film that
    did not converge within the solver's budget is returned with its report). ``False``: the free
    flat film (above or below the object).

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    obj : sqfilm._core.SuperQuadric
        The object at its pose.
    attached : bool or None, optional
        The contact state wanted (see above).
    film : int or FilmSpec, optional
        Which film of the tube (:func:`film_spec`).
    options : sqfilm._core.SolverOptions, optional
        The continuation's solver options (default: :func:`solver_options` of ``cfg``).

    Returns
    -------
    film : sqfilm._core.Film
        The initial film.
    report : sqfilm._core.SolveReport or None
        The continuation's solver report, None for a free film.

    Raises
    ------
    RuntimeError
        If ``attached`` and the attached branch ends before the pose.
    """
    C = native()
    spec = film_spec(cfg, film, obj)
    wall = C.Cylinder(cfg.r_c, cfg.h)
    plane = spec.rest_height
    if attached is None:
        attached = pierces(cfg, obj, film=spec)
    if not attached:
        # The free film is flat at the height the volumes give: lower if the object is above it,
        # higher if the object sits in the lower bubble.
        if obj.z_min() > spec.flat_above:
            z_film = spec.flat_above
        elif obj.z_max() < spec.flat_below:
            z_film = spec.flat_below
        else:
            raise ValueError(f"attached=False: the object at z0 = {obj.centre[2]:g} crosses the free "
                             f"film (z = {spec.flat_above:.4f} above it, {spec.flat_below:.4f} below)")
        film = C.Film.make_free(wall, obj, z_film, spec.target_volume, sizing(cfg))
        film.contact_angle = cfg.contact_angle
        return film, None

    # Attached: the core's continuation from the object centred on the rest plane with its axes on
    # the world's (the flat film is then an equilibrium), rotated and moved to the pose.
    if options is None:
        options = solver_options(cfg)
    film, report = C.Film.attached_by_continuation(wall, obj, spec.target_volume, sizing(cfg), options,
                                                   rest_height=plane, contact_angle=cfg.contact_angle)
    if report.status in (C.SolveStatus.branch_ended, C.SolveStatus.loop_collapsed):
        reached = film.object.centre
        raise RuntimeError(f"no attached state at z0 = {obj.centre[2]:g}: the attached branch ends at "
                           f"z0 = {reached[2]:.4f} ({report.reason}) on the way from the centred pose")
    return film, report


def solve(cfg: Config, film, upkeep: bool = True):
    """Equilibrate ``film`` in place with the options of ``cfg``; returns the core's report.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    film : sqfilm._core.Film
        The film, changed in place.
    upkeep : bool, optional
        Whether the mesh upkeep runs between solver sweeps.

    Returns
    -------
    sqfilm._core.SolveReport
        Status, iterations, residuals and time of the solve.
    """
    return film.equilibrate(solver_options(cfg, upkeep=upkeep))


def film_forces(cfg: Config, film) -> FilmForces:
    """The forces and torques of ``film`` (a core Film at equilibrium) in the units of
    docs/model.md.

    The core works with the tension 2γ = 1 (its energy is the film area); every force, torque and
    pressure scales with the tension, so they are multiplied by 2γ here, in one place.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    film : sqfilm._core.Film
        An equilibrated film.

    Returns
    -------
    FilmForces
        Forces [gamma r_s], torques [gamma r_s^2], dp [gamma/r_s] and the contact length [r_s].
    """
    return _scaled(cfg, film.forces(), film.dp)


def _scaled(cfg: Config, f, dp: float) -> FilmForces:
    tension = 2.0 * cfg.gamma
    return FilmForces(Fn=tension * f.Fn, Fp=tension * f.Fp, taun=tension * f.taun, taup=tension * f.taup,
                      dp=tension * dp, contact_length=f.contact_length)


def corrected_state(cfg: Config, film, report):
    """``(area, forces, correction)`` of an equilibrated film (``report`` its last solve).

    With ``cfg.correction`` and a converged attached film, area, Δp, forces and torques are
    corrected for the leading error of the piecewise-linear film (the C++ consistency.hpp), and
    ``correction`` is a dict of the amounts added, in the units of the result: ``area``, ``dp``,
    ``force``, ``torque``, and the estimated ``excess`` of the discrete area. Otherwise the plain
    values and ``None``.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    film : sqfilm._core.Film
        An equilibrated film.
    report : sqfilm._core.SolveReport
        Its last solve.

    Returns
    -------
    area : float
        The film area [r_s^2].
    forces : FilmForces
        Forces, torques, dp and contact length, in the units of :func:`film_forces`.
    correction : dict or None
        The amounts the correction added, or None when it was not applied.
    """
    C = native()
    if not (cfg.correction and film.attached and report.status == C.SolveStatus.converged):
        return report.area, film_forces(cfg, film), None
    try:
        c = C.consistency_correction(film)
    except RuntimeError:  # reduced Hessian not factorisable: no first-order response to use
        return report.area, film_forces(cfg, film), None
    tension = 2.0 * cfg.gamma
    amounts = {"area": c.area, "dp": tension * c.dp, "force": tension * np.array(c.force),
               "torque": tension * np.array(c.torque), "excess": c.excess}
    return report.area + c.area, _scaled(cfg, C.corrected_forces(film, c), film.dp + c.dp), amounts


def _result(cfg: Config, film, report, iterations: int, seconds: float) -> EquilibriumResult:
    t0 = time.perf_counter()
    area, forces, correction = corrected_state(cfg, film, report)
    seconds += time.perf_counter() - t0
    C = native()
    return EquilibriumResult(
        area=area,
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
        correction=correction,
    )


def equilibrium(cfg: Config, centre=None, R=None, attached: Optional[bool] = None,
                film: Union[int, FilmSpec, None] = None) -> EquilibriumResult:
    """The equilibrated film for the object at ``centre`` with orientation ``R``.

    ``centre`` (3 numbers) defaults to ``cfg.initial_centre()``, ``R`` (a 3x3 rotation) to
    ``cfg.initial_rotation()``; ``attached`` is None, True or False; ``film`` picks a film of a
    foam (:func:`film_spec`: by default the one the object crosses). Raises TypeError for a
    ``cfg`` that is not a :class:`~sqfilm.Config`, ValueError for any other bad argument (a
    centre or R of the wrong shape, a pose outside the tube, a free film through the object) and
    RuntimeError when an attached state was asked for where none exists.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    centre : array_like, shape (3,), optional
        The object's centre [r_s].
    R : array_like, shape (3, 3), optional
        Its orientation; column k is the body axis N_k.
    attached : bool or None, optional
        None: attached iff the object crosses the rest plane z = h/2; True: the attached state,
        also where it is only metastable (by continuation from a piercing pose); False: the free
        flat film.
    film : int or FilmSpec, optional
        Which film of a foam (:func:`film_spec`; default the one the object crosses).

    Returns
    -------
    EquilibriumResult
        The film and the forces on the object.
    """
    cfg = require_config(cfg)
    centre = cfg.initial_centre() if centre is None else as_centre(centre)
    R = cfg.initial_rotation() if R is None else as_rotation(R)
    attached = as_attached(attached)
    obj = make_object(cfg, centre, R)
    film, cont = build_film(cfg, obj, attached, film)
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
    taun + taup of the base equilibrium. With ``cfg.correction`` both sides are corrected: A is
    the corrected area (discrete area minus its estimated excess, from each re-solved film) and
    the direct values are the corrected forces, whose correction comes from linear responses
    instead of re-solves.

    Parameters
    ----------
    force : ndarray, shape (3,)
        ``-2γ dA/dc`` at fixed volumes [gamma r_s].
    torque : ndarray, shape (3,)
        ``-2γ dA/dθ`` for rotations about x, y, z through the centre [gamma r_s^2].
    direct_force : ndarray, shape (3,)
        ``Fn + Fp`` of the equilibrium [gamma r_s].
    direct_torque : ndarray, shape (3,)
        ``taun + taup`` of the equilibrium [gamma r_s^2].
    step : float
        The central-difference step [r_s, and rad for the rotations].
    """

    force: np.ndarray
    torque: np.ndarray
    direct_force: np.ndarray
    direct_torque: np.ndarray
    step: float

    @property
    def force_difference(self) -> np.ndarray:
        """``direct_force - force`` [gamma r_s]: the discretisation's disagreement.

        Returns
        -------
        ndarray, shape (3,)
            The difference.
        """
        return self.direct_force - self.force

    @property
    def torque_difference(self) -> np.ndarray:
        """``direct_torque - torque`` [gamma r_s^2]: the discretisation's disagreement.

        Returns
        -------
        ndarray, shape (3,)
            The difference.
        """
        return self.direct_torque - self.torque


def virtual_work(cfg: Config, centre=None, R=None, attached: Optional[bool] = None,
                 step: float = 2e-3, film: Union[int, FilmSpec, None] = None) -> VirtualWork:
    """Independent estimate of the film's force and torque: -2γ dA/dpose at fixed bubble volumes.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    centre : array_like, shape (3,), optional
        The object's centre [r_s]; default the initial centre.
    R : array_like, shape (3, 3), optional
        Its orientation; default the initial one.
    attached : bool or None, optional
        The contact state, as for :func:`equilibrium`.
    step : float, optional
        The central-difference step [r_s, and rad for the rotations].
    film : int or FilmSpec, optional
        Which film of a foam, as in :func:`equilibrium`.

    Returns
    -------
    VirtualWork
        Both estimates of the force and torque.
    """
    cfg = require_config(cfg)
    centre = cfg.initial_centre() if centre is None else as_centre(centre)
    R = cfg.initial_rotation() if R is None else as_rotation(R)
    attached = as_attached(attached)
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not 1e-6 <= step <= 0.1:
        raise ValueError(f"step must be a number between 1e-06 and 0.1 (the finite-difference step), got {step!r}")
    obj = make_object(cfg, centre, R)
    core_film, _ = build_film(cfg, obj, attached, film)
    solve(cfg, core_film)
    return films_virtual_work(cfg, [core_film], centre, R, step)


def film_virtual_work(cfg: Config, film, step: float = 2e-3) -> VirtualWork:
    """:func:`virtual_work` of an equilibrated ``film`` at its object's pose (:func:`films_virtual_work`
    of the one film).

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    film : sqfilm._core.Film
        An equilibrated film (copied, not changed).
    step : float, optional
        The central-difference step [r_s, and rad for the rotations].

    Returns
    -------
    VirtualWork
        Both estimates of the force and torque.
    """
    return films_virtual_work(cfg, [film], np.array(film.object.centre, dtype=float),
                              np.array(film.object.R, dtype=float), step)


def films_virtual_work(cfg: Config, films: Sequence, centre, R, step: float = 2e-3) -> VirtualWork:
    """-2γ d(Σ_k A_k)/dpose over the core films ``films`` of one tube, all at the pose (``centre``,
    ``R``), next to the sum of their contact-line and pressure forces and torques.

    Each film holds its own gas volume below it, so for a fixed pose the films are independent
    equilibria and the total area is the sum of theirs: the derivative is taken film by film, by
    central differences of equilibria at fixed volumes on each film's final mesh (polished without
    upkeep so that the discrete area is a smooth function of the pose). The films are copied, not
    changed.

    Parameters
    ----------
    cfg : Config
        The run's parameters.
    films : sequence of sqfilm._core.Film
        The equilibrated films of the tube at the pose.
    centre : array_like, shape (3,)
        The object's centre [r_s].
    R : array_like, shape (3, 3)
        Its orientation.
    step : float, optional
        The central-difference step [r_s, and rad for the rotations].

    Returns
    -------
    VirtualWork
        Both estimates of the summed force and torque.
    """
    C = native()
    centre = np.asarray(centre, dtype=float)
    R = np.asarray(R, dtype=float)
    tight = cfg.replace(grad_tol=min(cfg.grad_tol, 1e-10))
    tension = 2.0 * cfg.gamma
    F = np.zeros(3)
    T = np.zeros(3)
    direct_force = np.zeros(3)
    direct_torque = np.zeros(3)
    for given in films:
        film = given.copy()
        film.set_object_pose(centre, R)
        # Polish on the final mesh without upkeep, so every perturbed film shares its connectivity.
        report = solve(tight, film, upkeep=False)
        _, forces, correction = corrected_state(cfg, film, report)
        opposite = C.face_opposite_vertices(film.faces, film.n_vertices)
        direct_force += forces.force
        direct_torque += forces.torque

        def area_at(c, Rm, film=film, correction=correction, opposite=opposite):
            # The object moves and its contact vertices are projected onto it from where they are
            # (not carried along, which for a rotation would slide them all along the contact line
            # and shear the mesh: a turning sphere would change the discrete area).
            g = film.copy()
            X0 = g.vertices
            g.set_object_pose(np.asarray(c, dtype=float), np.asarray(Rm, dtype=float))
            g.set_vertices(X0)
            g.project_boundary()
            r = solve(tight, g, upkeep=False)
            if r.status != C.SolveStatus.converged:
                raise RuntimeError(f"virtual work: perturbed equilibrium did not converge ({r.reason}, "
                                   f"residual {r.residual:.2e})")
            if correction is None:
                return r.area
            return r.area - C.interpolation_excess(g.vertices, g.faces, opposite)[0]

        for k in range(3):
            e = np.zeros(3)
            e[k] = step
            F[k] -= tension * (area_at(centre + e, R) - area_at(centre - e, R)) / (2 * step)
            T[k] -= tension * (area_at(centre, axis_rotation(k, step) @ R)
                               - area_at(centre, axis_rotation(k, -step) @ R)) / (2 * step)
    return VirtualWork(force=F, torque=T, direct_force=direct_force, direct_torque=direct_torque, step=step)
