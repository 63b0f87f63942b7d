"""Why we believe our number where it differs from the paper's: the notes of the claims, as data.

A note says what in our validation the measured difference rests on; it cites sections of
docs/validation.md by title (the report links them) instead of copying their numbers, so the
numbers live in one place and a note cannot go stale when they are re-measured.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

__all__ = ["Note", "ATTACH", "ATTACH_ORIENTATION", "SYMMETRY", "FORCE", "RANDOM", "POSITION", "GENERIC",
           "VALIDATION_SECTIONS"]

#: The sections of docs/validation.md that notes cite, by their titles there.
VALIDATION_SECTIONS = {
    "closed forms": "Closed forms",
    "convergence": "Convergence under refinement",
    "forces": "Forces and torques",
    "descents": "Attach, slide, detach along prescribed descents",
    "fall": "Fall physics",
}


@dataclass(frozen=True)
class Note:
    """The text of a note and the validation sections (keys of :data:`VALIDATION_SECTIONS`) it cites.

    Parameters
    ----------
    text : str
        The note.
    cites : tuple of str, optional
        The validation sections it cites.
    """

    text: str
    cites: Tuple[str, ...] = ()

    def __post_init__(self) -> None:
        unknown = [c for c in self.cites if c not in VALIDATION_SECTIONS]
        if unknown:
            raise ValueError(f"a note cites unknown validation sections {unknown}")


ATTACH = Note(
    "Ours is the first attached equilibrium, at the first pose within d_c of the film; the attach height "
    "is converged in the step and the edge, and the forces equal −dA/dz (virtual work) to well within 1 % "
    "at the default edge: the trend is far larger than either error. The first attached force depends on "
    "how deep the first attached pose reaches into the film, which the paper's coarser steps and "
    "tolerances may blur; we have not checked that.",
    ("descents", "forces"))
ATTACH_ORIENTATION = Note(
    "Ours is the first attached equilibrium, at the first pose within d_c of the film, with attach heights "
    "converged in the step and the edge and forces equal to −dA/dz within 1 %. The gap between the "
    "orientations is many times the validated error; why the paper ranks them otherwise we do not know.",
    ("descents", "forces"))
SYMMETRY = Note(
    "The paper's 'does not change' is at plot resolution, and its own word is meta-stable. The diagonal "
    "is an equilibrium by symmetry but unstable in the lower half of the fall (static torques a little "
    "off the diagonal push away from it there), so the seed of the mesh's small residual asymmetry grows "
    "to the measured drift; every orientation keeps its class, and a finer edge shrinks the seed.",
    ("forces", "fall"))
FORCE = Note(
    "Forces are checked against −dA/dz by virtual work to within 1 % and converge under refinement, far "
    "below the gaps between the orientations here; the flat cube's peak comes just before detachment, "
    "when the film hangs from the rounded edges of its top face (the paper's own §3.1 mechanism), which "
    "the rotated cube never does.",
    ("convergence", "forces"))
RANDOM = Note(
    "The paper's grid covers one octant of (φ0, θ0) with 36 starts; ours samples SO(3) uniformly. The film "
    "turns a tilted cube towards flat but not all the way (the single-axis family ends at a fraction of "
    "its start tilt, the same at two edges and for ε/2), so a start far from flat can detach still more "
    "than the class tolerance from it and count as 'other'; see the start→end figure. More samples narrow "
    "the interval; they do not change what one fall does.",
    ("fall",))
POSITION = Note(
    "Off-centre forces come from the same validated kernels (virtual work within 1 %; off-centre descents "
    "of the sphere and the flat λ=10 cube). The flat cube started off-centre follows the same r_xy(z0) at "
    "three edges, tips towards the wall and never detaches: it is dragged to the wall, where the run ends "
    "within d_c of it. The attached states along that path are also found from scratch, so this is the "
    "model's answer, not a warm-start artefact; the paper's cubes detached first. Runs that stopped before "
    "detaching are compared over the starts that all finished, else at the lowest height all reach.",
    ("forces", "descents", "fall"))
GENERIC = Note(
    "Our forces and areas are validated against closed forms, under refinement, by virtual work and "
    "symmetry, and along descents; see the measured numbers for the size of the difference.",
    ("closed forms", "convergence", "forces", "descents"))
