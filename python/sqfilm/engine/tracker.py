"""The film carried from pose to pose: attach, slide, detach.

:class:`FilmTracker` is the engine of both the prescribed descent (:mod:`sqfilm.engine.probe`) and
the quasi-static fall (:mod:`sqfilm.engine.fall`): it warm-starts each equilibrium from the previous
film and detects the two topological events:

* attach: the free film is flat before contact, so the object is within ``d_c`` of it exactly when
  ``z_min(object) - z_film < d_c``; the attached state is then built by the core's continuation
  from the object centred on the rest plane (the main state, not the small-neck saddle);
* detach: the contact loop shrinks over the top of the object until the solver reports it
  collapsed (no attached equilibrium); the hole is closed and the free film re-equilibrated.

Each attached step is one call of the core's ``Film.equilibrate_at``: it predicts the film at the
new pose from the previous equilibrium, solves, and when that fails climbs its own ladder (sub-steps
of the pose change, then the descent flow that tells a hard step from detachment).
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass
from typing import Optional, Union

import numpy as np

from ..core import equilibria
from ..core.config import Config
from ..core.foam import FilmSpec
from ..core.native import native
from ..core.results import FilmForces

__all__ = ["FilmState", "FilmTracker", "StepResult"]


class FilmState(enum.Enum):
    """Where the film is relative to the object (the value is what a checkpoint stores)."""

    ABOVE = "above"  #: free and flat, the object above it (before attachment)
    ATTACHED = "attached"  #: attached: a contact loop on the object
    BELOW = "below"  #: free and flat again, the object in the lower bubble (after detachment)


@dataclass
class StepResult:
    """The equilibrium of one step: its state, event (``"attach"``, ``"detach"`` or None),
    scalars, forces and the solver's effort.

    Parameters
    ----------
    attached : bool
        Whether the film is attached after the step.
    event : str or None
        ``"attach"``, ``"detach"`` or None.
    area : float
        Film area [r_s^2].
    dp : float
        ``p_lower - p_upper`` [gamma/r_s].
    volume_lower : float
        Gas volume of the lower bubble [r_s^3].
    forces : FilmForces
        The forces and torques on the object.
    iterations : int
        Solver iterations of the step.
    seconds : float
        Wall time of the step [s].
    converged : bool
        Whether the equilibrium converged.
    reason : str
        Why the solver stopped, in words.
    gradient_evaluations : int, optional
        Gradient evaluations of the step (the solver's effort).
    factorisations : int, optional
        Factorisations of the reduced Hessian in the step.
    """

    attached: bool
    event: Optional[str]  # "attach", "detach" or None
    area: float
    dp: float
    volume_lower: float
    forces: FilmForces
    iterations: int
    seconds: float
    converged: bool
    reason: str
    gradient_evaluations: int = 0
    factorisations: int = 0


def squeezed_gap(film, r_c: float) -> Optional[float]:
    """The width of the narrowest gap an attached film passes between the object and the tube wall,
    if some interior vertex lies within one edge (the sizing's edge near the object) of both, else
    None: the width there is the vertex's distance to the wall plus its distance to the object.

    Parameters
    ----------
    film : sqfilm._core.Film
        The film.
    r_c : float
        The tube radius [r_s].

    Returns
    -------
    float or None
        The gap [r_s].
    """
    if not film.attached:
        return None
    edge = film.sizing.edge_near
    X = np.asarray(film.vertices)
    interior = np.asarray(film.tags) == 0
    to_wall = r_c - np.hypot(X[:, 0], X[:, 1])
    near = np.flatnonzero(interior & (to_wall < edge))
    if len(near) == 0:
        return None
    to_object = np.linalg.norm(X[near] - np.asarray(film.object.project(X[near])), axis=1)
    inside = to_object < edge
    if not np.any(inside):
        return None
    return float(np.min(to_wall[near][inside] + to_object[inside]))


class FilmTracker:
    """One film carried through a sequence of object poses: the one film of the tube, or film
    ``film`` of a foam.

    Parameters
    ----------
    cfg : Config
        The parameters of the model, mesh and solver.
    film : int or FilmSpec, optional
        The film, an index (top first) or a :class:`~sqfilm.core.foam.FilmSpec` (default 0, the
        top film).

    Attributes
    ----------
    state : FilmState
        Where the film is relative to the object.
    film : sqfilm._core.Film or None
        The current film (None before the first step).
    """

    def __init__(self, cfg: Config, film: Union[int, FilmSpec, None] = None):
        self.cfg = cfg
        self.spec = equilibria.film_spec(cfg, 0 if film is None else film)
        self.state = FilmState.ABOVE
        self.film = None
        self._canonical_film, self._canonical_faces = None, None  # the film last rebuilt, its faces
        self._C = native()

    def solver_options(self, warm: bool = False):
        """The solver options of a step, and of the continuation that attaches the film: those of
        the config (the core's warm path, Film.equilibrate_at, carries its own predictor and
        fallback ladder). A subclass that changes them changes both.

        Parameters
        ----------
        warm : bool, optional
            Whether the solve starts from the previous pose's film (the options are the same).

        Returns
        -------
        sqfilm._core.SolverOptions
            The options.
        """
        return equilibria.solver_options(self.cfg)

    def fixed_mesh_options(self, jiggle: float = 0.0, seed: int = 0):
        """Solver options that equilibrate the film on its mesh as it stands (no upkeep, every
        Newton iteration in one sweep), optionally from a random normal jiggle of ``jiggle``
        local edge lengths.

        Parameters
        ----------
        jiggle : float, optional
            Amplitude of the random normal displacement [local edge lengths].
        seed : int, optional
            Its seed.

        Returns
        -------
        sqfilm._core.SolverOptions
            The options.
        """
        o = self.solver_options(warm=True)
        o.upkeep = False
        o.sweep_iterations = o.max_iterations
        o.jiggle, o.seed = jiggle, seed
        return o

    def _flow_options(self):
        """Solver options of the gradient flow that follows the descent where Newton cannot."""
        o = self.solver_options()
        o.method = self._C.Method.gradient
        o.max_iterations = 2000
        return o

    def _free_film(self, obj, below: bool):
        cfg = self.cfg
        C = self._C
        z = self.spec.flat_below if below else self.spec.flat_above
        film = C.Film.make_free(C.Cylinder(cfg.r_c, cfg.h), obj, z, self.spec.target_volume, equilibria.sizing(cfg))
        film.contact_angle = cfg.contact_angle
        return film

    def restore(self, state: FilmState, centre, R) -> None:
        """Start the tracker in ``state`` at a pose, with a film built from scratch (used to resume a
        run from its last recorded step: the equilibrium does not depend on the path that led to it,
        which tests/test_probe.py checks, so a rebuilt film continues the same trajectory).

        Parameters
        ----------
        state : FilmState
            The contact state to start in.
        centre : array_like, shape (3,)
            The object's centre [r_s].
        R : array_like, shape (3, 3)
            Its orientation; column k is the body axis N_k.
        """
        if not isinstance(state, FilmState):
            raise ValueError(f"state must be a FilmState, got {state!r}")
        obj = equilibria.make_object(self.cfg, centre, R)
        if state is FilmState.ATTACHED:
            self.film, _ = equilibria.build_film(self.cfg, obj, attached=True, film=self.spec,
                                                 options=self.solver_options())
        else:
            self.film = self._free_film(obj, below=state is FilmState.BELOW)
        self.state = state

    def restore_checkpoint(self, checkpoint: dict, centre, R) -> None:
        """Continue from a film saved by :meth:`TrajectoryWriter.checkpoint` at the pose
        (``centre``, ``R``) it was equilibrated for: the same mesh and cone-volume reference, so the
        same next steps.

        Parameters
        ----------
        checkpoint : dict
            One saved film: an entry of the ``films`` that :func:`sqfilm.io.h5io.load_checkpoint`
            returns.
        centre : array_like, shape (3,)
            The object's centre [r_s].
        R : array_like, shape (3, 3)
            Its orientation; column k is the body axis N_k.
        """
        self.film = self._rebuilt(centre, R, checkpoint["vertices"], checkpoint["faces"], checkpoint["tags"],
                                  checkpoint["object_below"], checkpoint["dp"], checkpoint.get("cone_reference"),
                                  checkpoint.get("path_term"), checkpoint.get("linearisation"))
        self.state = FilmState(checkpoint["state"])

    def _rebuilt(self, centre, R, vertices, faces, tags, object_below, dp, cone_reference, path_term=None,
                 linearisation=None):
        """The film built from its arrays, as a checkpoint restores it."""
        cfg, C = self.cfg, self._C
        obj = equilibria.make_object(cfg, centre, R)
        film = C.Film.from_arrays(C.Cylinder(cfg.r_c, cfg.h), obj, vertices, np.asarray(faces, dtype=np.int32),
                                  np.asarray(tags, dtype=np.int32), self.spec.target_volume, equilibria.sizing(cfg),
                                  object_below, dp, cone_reference, path_term, linearisation)
        film.contact_angle = cfg.contact_angle
        return film

    def _canonical(self) -> None:
        """Replace the film by the one its arrays build. The half-edge order of a film that went
        through splits, collapses and flips is its history's; a film restored from a checkpoint
        has the order of its face array. The mesh upkeep visits edges in that order, so without
        this a resumed run would take other (equally valid) upkeep decisions than the uninterrupted
        one and part from it by the discretisation instead of repeating it."""
        f = self.film
        faces = f.faces
        if f is self._canonical_film and np.array_equal(faces, self._canonical_faces):
            return  # positions moved on the rebuilt film's own half-edges: it is what a rebuild gives
        obj = f.object  # its own pose: a solve that failed may have stopped short of the step's
        self.film = self._rebuilt(np.array(obj.centre, dtype=float), np.array(obj.R, dtype=float), f.vertices, faces,
                                  f.tags, f.object_below, f.dp, f.cone_reference, f.path_term, f.linearisation)
        self._canonical_film, self._canonical_faces = self.film, faces

    def attach_due(self, obj) -> bool:
        """Whether the object (at its pose) is within d_c of this free flat film from above: the
        film attaches at the next step.

        Parameters
        ----------
        obj : sqfilm._core.SuperQuadric
            The object at its pose.

        Returns
        -------
        bool
            True if ``z_min - flat_above < d_c``.
        """
        return obj.z_min() - self.spec.flat_above < self.cfg.d_c

    def step(self, centre, R) -> StepResult:
        """Equilibrate the film with the object at a new pose, attaching or detaching it when due.

        Parameters
        ----------
        centre : array_like, shape (3,)
            The object's centre [r_s].
        R : array_like, shape (3, 3)
            Its orientation; column k is the body axis N_k.

        Returns
        -------
        StepResult
            The equilibrium and its event.

        Raises
        ------
        ValueError
            If the first pose has the object through the film.
        """
        cfg, C = self.cfg, self._C
        t0 = time.perf_counter()
        obj = equilibria.make_object(cfg, centre, R)
        event = None
        iterations = 0
        evaluations = 0
        factorisations = 0
        if self.state is FilmState.ABOVE:
            if self.film is None:
                if obj.z_min() <= self.spec.flat_above:
                    raise ValueError(f"the path starts with the object through the film (z_min = {obj.z_min():.4f})")
                self.film = self._free_film(obj, below=False)
            else:
                self.film.set_object_pose(np.asarray(centre, float), np.asarray(R, float))
            if self.attach_due(obj):
                film, cont = equilibria.build_film(cfg, obj, attached=True, film=self.spec,
                                                   options=self.solver_options())
                iterations += cont.iterations
                if cont.status != C.SolveStatus.converged:
                    # The continuation stopped short of the pose (its budget): no attached film at
                    # this pose to record; the tracker keeps its free film, the step fails.
                    forces = equilibria.film_forces(cfg, film)
                    return StepResult(attached=False, event=None, area=cont.area, dp=forces.dp,
                                      volume_lower=cont.volume, forces=forces, iterations=iterations,
                                      seconds=time.perf_counter() - t0, converged=False, reason=cont.reason,
                                      gradient_evaluations=cont.gradient_evaluations)
                self.film = film
                self.state = FilmState.ATTACHED
                event = "attach"
        if self.state is FilmState.ATTACHED and event is None:
            report = self.film.equilibrate_at(np.asarray(centre, float), np.asarray(R, float), self.solver_options())
        else:
            if self.state is FilmState.BELOW:
                self.film.set_object_pose(np.asarray(centre, float), np.asarray(R, float))
            report = self.film.equilibrate(self.solver_options())
        iterations += report.iterations
        evaluations += report.gradient_evaluations
        factorisations += report.factorisations
        if self.state is FilmState.ATTACHED and report.status == C.SolveStatus.loop_collapsed:
            self.film = self.film.closed()
            self.state = FilmState.BELOW
            event = "detach"
            report = self.film.equilibrate(self.solver_options())
            iterations += report.iterations
            evaluations += report.gradient_evaluations
            factorisations += report.factorisations
            if report.status != C.SolveStatus.converged:
                # The closed film starts far from flat (hung over the object, and pinched between it
                # and the wall when the object touches the wall), where Newton can stall: descend
                # by the gradient flow first, then finish with Newton.
                for options in (self._flow_options(), self.solver_options()):
                    report = self.film.equilibrate(options)
                    iterations += report.iterations
                    evaluations += report.gradient_evaluations
                    factorisations += report.factorisations
        area, forces, _ = equilibria.corrected_state(cfg, self.film, report)
        reason = report.reason
        if report.status == C.SolveStatus.converged:  # a failed step ends the run: its film is never resumed
            self._canonical()
        elif self.state is FilmState.ATTACHED:
            gap = squeezed_gap(self.film, cfg.r_c)
            if gap is not None:
                reason += (f" (the film is squeezed between the object and the tube wall, through a gap "
                           f"{gap:.3g} r_s wide: within two edges, too narrow for this mesh)")
        return StepResult(attached=self.state is FilmState.ATTACHED, event=event, area=area, dp=forces.dp,
                          volume_lower=report.volume, forces=forces, iterations=iterations,
                          seconds=time.perf_counter() - t0,
                          converged=report.status == C.SolveStatus.converged, reason=reason,
                          gradient_evaluations=evaluations, factorisations=factorisations)
