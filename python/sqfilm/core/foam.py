"""The films of a bamboo foam: where each rests and how much gas lies below it.

A tube of height ``h`` holds ``N`` films that split it into ``N + 1`` bubbles of length
``L = h / (N + 1)`` and of equal gas volume ``V_b = (π r_c² h − V_obj) / (N + 1)`` (the tube is
full: the gas and the object fill it). Films are numbered from the top, in the order a falling
object meets them: film ``k`` rests at ``z = (N − k) L`` with ``m = N − k`` bubbles below it.

Each film's constraint is that the gas below it is fixed, ``m V_b``: the lower bubble's gas of a
one-film tube, summed over the bubbles below. For a fixed pose of the object the films are
independent problems (the gas below film k is the column under it less the object's part below
its own contact loop, whatever the films below it do). A free film is flat at the height where
the column under it holds that gas, plus the object's volume when the object lies below it:

    z_above = (N − k) L − m V_obj / ((N + 1) π r_c²)         (the object entirely above it)
    z_below = (N − k) L + (N + 1 − m) V_obj / ((N + 1) π r_c²)  (the object entirely below it)

For ``N = 1`` this is the paper's model: both bubbles hold ``½ (π r_c² h − V_obj)`` and the film
rests at ``h/2 ∓ V_obj / (2π r_c²)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

__all__ = ["FilmSpec", "film_specs", "default_start", "START_ABOVE_REST", "FILM_STATE_CODES"]

#: The default start of a fall is this far above the rest plane of the top film (6.2 for the
#: paper's film at z = 5).
START_ABOVE_REST = 1.2

def default_start(films: int, h: float, reach: float) -> float:
    """The default start height of a fall: :data:`START_ABOVE_REST` above the top film's rest plane,
    or lower where the top bubble is short, as high as the tube's lid allows an object reaching
    ``reach`` from its centre (in any orientation), less a margin of 1e-3.

    Parameters
    ----------
    films : int
        The films of the tube.
    h : float
        The tube's height [r_s].
    reach : float
        The object's reach from its centre [r_s].

    Returns
    -------
    float
        The start height z0 [r_s].
    """
    return min(films * (h / (films + 1)) + START_ABOVE_REST, h - reach - 1e-3)


#: How a run file codes the state of each film (``film_state``): free with the object above it,
#: attached to it, free with the object below it.
FILM_STATE_CODES = {"above": 0, "attached": 1, "below": 2}


@dataclass(frozen=True)
class FilmSpec:
    """One film of the foam (lengths in r_s, volumes in r_s³).

    Parameters
    ----------
    index : int
        0 for the top film (the first the falling object meets), N − 1 for the lowest.
    rest_height : float
        Its rest plane ``(N − index) L``, where it is cut to start an attached state.
    target_volume : float
        The gas below it, held fixed.
    flat_above : float
        The height of the free flat film while the object is entirely above it.
    flat_below : float
        The height of the free flat film while the object is entirely below it.
    """

    index: int
    rest_height: float
    target_volume: float
    flat_above: float
    flat_below: float


def film_specs(films: int, h: float, r_c: float, object_volume: float) -> Tuple[FilmSpec, ...]:
    """The ``films`` films of a tube of height ``h`` and radius ``r_c`` holding an object of volume
    ``object_volume``, top first (the module docstring has the formulas).

    Parameters
    ----------
    films : int
        How many films.
    h : float
        The tube's height [r_s].
    r_c : float
        The tube's radius [r_s].
    object_volume : float
        The object's volume [r_s^3].

    Returns
    -------
    tuple of FilmSpec
        The films, top first.
    """
    n = int(films)
    bubbles = n + 1
    bubble_gas = (math.pi * r_c**2 * h - object_volume) / bubbles
    section = bubbles * math.pi * r_c**2
    specs = []
    for k in range(n):
        below = n - k  # bubbles below film k
        rest = below * (h / bubbles)
        specs.append(FilmSpec(index=k, rest_height=rest, target_volume=below * bubble_gas,
                              flat_above=rest - below * object_volume / section,
                              flat_below=rest + (bubbles - below) * object_volume / section))
    return tuple(specs)
