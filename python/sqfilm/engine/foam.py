"""The films of a foam carried together from pose to pose.

:class:`FoamTracker` holds one :class:`~sqfilm.engine.tracker.FilmTracker` per film of the tube
(one for the paper's tube). For a fixed pose of the object the films are independent problems
(each holds the gas below it: :mod:`sqfilm.core.foam`), so each film attaches, slides and detaches
on its own, and what the object feels is the sum over the films: forces, torques and the total
area (the energy). Two films may hold the object at once when the bubbles are short.

A free film is exactly flat at the height its gas gives, whatever the object's pose, as long as
the object stays on one side of it; once solved to convergence in that state it is not solved
again until the object comes within d_c of it: a foam costs what its attached films cost.
"""

from __future__ import annotations

import functools
import operator
import time
import uuid
from dataclasses import dataclass, replace
from typing import List, Optional, Sequence, Tuple

import numpy as np

from ..core import equilibria
from ..core.config import Config
from ..core.results import FilmForces
from .tracker import FilmState, FilmTracker, StepResult

__all__ = ["FoamTracker", "FoamStep", "FilmRecord", "current_film"]


@dataclass
class FilmRecord:
    """One film's part of a step.

    Parameters
    ----------
    index : int
        The film, top first.
    state : FilmState
        Its state after the step.
    height : float
        Its mean height where it meets the wall [r_s].
    result : StepResult
        Its equilibrium.
    solved : bool
        Whether it was solved this step (False: a settled free film, left as it was).
    """

    index: int
    state: FilmState
    height: float
    result: StepResult
    solved: bool


@dataclass
class FoamStep:
    """The equilibria of all films at one pose, and what the object feels from them.

    Parameters
    ----------
    films : list of FilmRecord
        Each film's part, top first.
    events : list of (str, int)
        (kind, film index) of the attach and detach events of the step, in film order.
    attached : bool
        Whether any film holds the object.
    area : float
        The total film area [r_s^2].
    dp : float
        The pressure jump of the current film (:func:`current_film`) [gamma/r_s].
    volume_lower : float
        The gas below the current film [r_s^3].
    forces : FilmForces
        Fn, Fp, taun, taup summed over the films; its ``dp`` that of the current film and its
        ``contact_length`` the sum.
    iterations : int
        Solver iterations, summed over the films.
    seconds : float
        Wall time of the step [s].
    converged : bool
        Whether every film converged.
    reason : str
        The solver's message (each failed film's, else the current film's).
    gradient_evaluations : int, optional
        Summed over the films.
    current : int, optional
        The index of the current film.
    """

    films: List[FilmRecord]
    events: List[Tuple[str, int]]
    attached: bool
    area: float
    dp: float
    volume_lower: float
    forces: FilmForces
    iterations: int
    seconds: float
    converged: bool
    reason: str
    gradient_evaluations: int = 0
    current: int = 0

    @property
    def event(self) -> Optional[str]:
        """The kind of the step's first event.

        Returns
        -------
        str or None
            None if the step has no event.
        """
        return self.events[0][0] if self.events else None


def current_film(states: Sequence[FilmState]) -> int:
    """The film the object is at: the lowest attached film, else the first one still below the
    object (the next it meets), else the lowest.

    Parameters
    ----------
    states : sequence of FilmState
        The films' states, top first.

    Returns
    -------
    int
        The film's index.
    """
    attached = [k for k, s in enumerate(states) if s is FilmState.ATTACHED]
    if attached:
        return attached[-1]
    ahead = [k for k, s in enumerate(states) if s is FilmState.ABOVE]
    return ahead[0] if ahead else len(states) - 1


def _sum(values):
    """The sum of one or more arrays or numbers, adding from the first (one film's value is kept
    as it is, signed zeros included)."""
    return functools.reduce(operator.add, values)


def film_height(film) -> float:
    """Mean height of a core film where it meets the wall."""
    loop = film.wall_loop
    return float(np.mean(film.vertices[loop, 2])) if len(loop) else float("nan")


class FoamTracker:
    """The films of the tube carried through a sequence of object poses (top film first).

    Parameters
    ----------
    cfg : Config
        The parameters of the model, mesh and solver (its ``films``).
    trackers : sequence of FilmTracker, optional
        The per-film trackers to use (default one :class:`FilmTracker` per film of ``cfg``); a
        single tracker of a one-film tube may be given, e.g. one that counts its work.
    """

    def __init__(self, cfg: Config, trackers: Optional[Sequence[FilmTracker]] = None):
        self.cfg = cfg
        self.trackers = list(trackers) if trackers is not None else [FilmTracker(cfg, k) for k in range(cfg.films)]
        if len(self.trackers) != cfg.films:
            raise ValueError(f"a tube of {cfg.films} film(s) needs as many trackers, got {len(self.trackers)}")
        self._last: List[Optional[FilmRecord]] = [None] * cfg.films
        # what a checkpoint needs to tell a changed film from one left alone
        self._token = uuid.uuid4().hex
        self._changes = [0] * cfg.films

    def versions(self) -> List[str]:
        """For each film, a text that changes whenever its film does (it is solved or rebuilt).

        Returns
        -------
        list of str
            One per film, top first.
        """
        return [f"{self._token}:{n}" for n in self._changes]

    @property
    def states(self) -> List[FilmState]:
        """The films' states, top first."""
        return [t.state for t in self.trackers]

    @property
    def current(self) -> int:
        """The index of the film the object is at (:func:`current_film`)."""
        return current_film(self.states)

    @property
    def state(self) -> FilmState:
        """The state of the current film (:func:`current_film`)."""
        return self.trackers[self.current].state

    @property
    def film(self):
        """The core film of the current film."""
        return self.trackers[self.current].film

    @property
    def n_vertices(self) -> int:
        """The vertices of all the films' meshes."""
        return sum(t.film.n_vertices for t in self.trackers if t.film is not None)

    @property
    def finished(self) -> bool:
        """Whether the object has passed every film (all free with the object below them)."""
        return all(s is FilmState.BELOW for s in self.states)

    def start(self, centre, R) -> None:
        """Put every film the object starts below into the state below (its free film built flat):
        a fall or a probe may start between the films of a foam. The others start above.

        Parameters
        ----------
        centre : array_like, shape (3,)
            The object's first centre [r_s].
        R : array_like, shape (3, 3)
            Its first orientation.
        """
        obj = equilibria.make_object(self.cfg, centre, R)
        for t in self.trackers:
            if t.film is None and obj.z_max() < t.spec.flat_below:
                t.restore(FilmState.BELOW, centre, R)

    def _settled(self, k: int, obj) -> bool:
        """Whether film ``k`` is free and was last solved to convergence in its state, with the
        object not within d_c above it (about to attach it). Its equilibrium is then the flat film at its
        bubbles' height, whatever the object's pose: the volume under a free film does not change
        while the object stays on one side of it, and a free film exerts no force (its solves
        return the same area to 1e-13 and forces of exactly 0). It is left as it is."""
        t, last = self.trackers[k], self._last[k]
        if t.state is FilmState.ATTACHED or last is None or last.state is not t.state or not last.result.converged:
            return False
        return not (t.state is FilmState.ABOVE and t.attach_due(obj))

    def step(self, centre, R) -> FoamStep:
        """Every film at the object's next pose: each attached film (or one the object is
        about to attach) is solved, a free film that has settled is left as it was.

        Parameters
        ----------
        centre : array_like, shape (3,)
            The object's centre [r_s].
        R : array_like, shape (3, 3)
            Its orientation.

        Returns
        -------
        FoamStep
            The films' equilibria and their sums.
        """
        t0 = time.perf_counter()
        obj = equilibria.make_object(self.cfg, centre, R)
        records: List[FilmRecord] = []
        events: List[Tuple[str, int]] = []
        for k, t in enumerate(self.trackers):
            last = self._last[k]
            if self._settled(k, obj):
                res = replace(last.result, event=None, iterations=0, seconds=0.0, gradient_evaluations=0,
                              factorisations=0)
                records.append(FilmRecord(k, t.state, last.height, res, solved=False))
                continue
            res = t.step(centre, R)
            self._changes[k] += 1
            rec = FilmRecord(k, t.state, film_height(t.film), res, solved=True)
            records.append(rec)
            self._last[k] = rec
            if res.event:
                events.append((res.event, k))
        return self._combine(records, events, time.perf_counter() - t0)

    def _combine(self, records: List[FilmRecord], events, seconds: float) -> FoamStep:
        results = [r.result for r in records]
        current = current_film([r.state for r in records])
        forces = FilmForces(Fn=_sum([r.forces.Fn for r in results]), Fp=_sum([r.forces.Fp for r in results]),
                            taun=_sum([r.forces.taun for r in results]), taup=_sum([r.forces.taup for r in results]),
                            dp=results[current].forces.dp,
                            contact_length=_sum([r.forces.contact_length for r in results]))
        failed = [r for r in records if not r.result.converged]
        if len(records) == 1:
            reason = results[0].reason
            seconds = results[0].seconds
        else:
            reason = "; ".join(f"film {r.index}: {r.result.reason}" for r in failed) if failed else results[current].reason
        return FoamStep(films=records, events=events, attached=any(r.attached for r in results),
                        area=_sum([r.area for r in results]), dp=results[current].dp,
                        volume_lower=results[current].volume_lower, forces=forces,
                        iterations=_sum([r.iterations for r in results]), seconds=seconds,
                        converged=not failed, reason=reason,
                        gradient_evaluations=_sum([r.gradient_evaluations for r in results]), current=current)

    def mesh(self):
        """All films as one mesh (the films' vertices in film order).

        Returns
        -------
        vertices : ndarray, shape (N, 3)
            The vertices [r_s].
        faces : ndarray, shape (M, 3)
            The triangles, 0-based.
        tags : ndarray, shape (N,)
            The vertex tags (0 interior, 1 wall, 2 object).
        """
        vertices, faces, tags, offset = [], [], [], 0
        for t in self.trackers:
            if t.film is None:
                continue
            vertices.append(t.film.vertices)
            faces.append(t.film.faces.astype(np.int64) + offset)
            tags.append(np.asarray(t.film.tags))
            offset += t.film.n_vertices
        return np.concatenate(vertices), np.concatenate(faces), np.concatenate(tags)

    # ------------------------------------------------------------------ resuming
    def restore(self, states: Sequence[FilmState], centre, R) -> None:
        """Every film rebuilt from scratch in its recorded state at a pose (see
        :meth:`FilmTracker.restore`).

        Parameters
        ----------
        states : sequence of FilmState
            The films' states, top first.
        centre : array_like, shape (3,)
            The object's centre [r_s].
        R : array_like, shape (3, 3)
            Its orientation.
        """
        for k, (t, s) in enumerate(zip(self.trackers, states)):
            t.restore(s, centre, R)
            self._changes[k] += 1

    def settle_from_row(self, row) -> None:
        """Mark every restored free film as settled with the results the run recorded for it at
        ``row``: the uninterrupted run leaves such a film as it is, so the resumed one must not
        solve it again (its mesh would then follow the object's pose and part from the run's).

        Parameters
        ----------
        row : mapping
            The last recorded step (its per-film fields ``film_state``, ``film_height``,
            ``film_area``, ``film_dp``, ``film_volume``, ``film_contact_length``, ``film_Fn``,
            ``film_Fp``).
        """
        names = ("film_height", "film_area", "film_dp", "film_volume", "film_contact_length", "film_Fn", "film_Fp")
        if any(name not in row for name in names):
            return  # a file from before the per-film fields: its free films are solved once more
        for k, t in enumerate(self.trackers):
            if t.state is FilmState.ATTACHED or t.film is None:
                continue
            dp = float(row["film_dp"][k])
            zero = np.zeros(3)
            forces = FilmForces(Fn=np.array(row["film_Fn"][k], float), Fp=np.array(row["film_Fp"][k], float),
                                taun=zero, taup=zero.copy(), dp=dp,
                                contact_length=float(row["film_contact_length"][k]))
            res = StepResult(attached=False, event=None, area=float(row["film_area"][k]), dp=dp,
                             volume_lower=float(row["film_volume"][k]), forces=forces, iterations=0, seconds=0.0,
                             converged=True, reason="converged")
            self._last[k] = FilmRecord(k, t.state, float(row["film_height"][k]), res, solved=False)

    def restore_checkpoints(self, checkpoints: Sequence[dict], centre, R) -> None:
        """Every film from its saved mesh (see :meth:`FilmTracker.restore_checkpoint`).

        Parameters
        ----------
        checkpoints : sequence of dict
            One saved film per film, top first (as :func:`sqfilm.io.h5io.load_checkpoint` gives).
        centre : array_like, shape (3,)
            The object's centre at the saved step [r_s].
        R : array_like, shape (3, 3)
            Its orientation there.
        """
        if len(checkpoints) != len(self.trackers):
            raise ValueError(f"the checkpoint holds {len(checkpoints)} film(s), the tube {len(self.trackers)}")
        for k, (t, ck) in enumerate(zip(self.trackers, checkpoints)):
            t.restore_checkpoint(ck, centre, R)
            self._changes[k] += 1
