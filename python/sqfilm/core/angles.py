"""Parsing of angles given as text: radians, multiples of pi, or degrees (never ``eval``).

The unit rule: a bare number is in radians; ``pi`` (or ``π``) marks a multiple of pi; a ``deg``
(or ``°``) suffix marks degrees.
"""

from __future__ import annotations

import math
import numbers
import re

__all__ = ["parse_angle"]

_NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:e[+-]?\d+)?"
_ANGLE = re.compile(
    rf"""
    ^\s*(?P<sign>[+-])?\s*
    (?:
        (?P<deg>{_NUMBER})\s*(?:deg|°)                # 60deg, 60 deg, 60° (degrees)
      |
        (?P<plain>{_NUMBER})                          # 0.3, -1e-2 (radians)
      |
        (?:(?P<coef>{_NUMBER})\s*\*?\s*)?(?:pi|π)      # pi, 0.3pi, 0.5*pi
        (?:\s*/\s*(?P<den>{_NUMBER}))?                # .../4
    )
    \s*$
    """,
    re.IGNORECASE | re.VERBOSE,
)


def _error(text: object) -> ValueError:
    return ValueError(f"angle '{text}' is not a number (radians), a multiple of pi (e.g. 0.3pi, pi/4) or "
                      f"degrees (e.g. 60deg)")


def parse_angle(text: str | float) -> float:
    """Return the angle in radians.

    Accepts a real number (returned as ``float``) or a string: a plain number in radians
    (``"0.3"``, ``"-1e-2"``), a multiple of pi (``"pi"``, ``"0.3pi"``, ``"-0.25pi"``,
    ``"pi/4"``, ``"3pi/4"``, ``"0.5*pi"``, ``"3*pi/4"``) or degrees (``"60deg"``, ``"60 deg"``,
    ``"60°"``). Anything else, and any non-finite value, raises ``ValueError``.

    Parameters
    ----------
    text : str or float
        The angle: radians, or a multiple of pi or degrees as text.

    Returns
    -------
    float
        The angle in radians.
    """
    if isinstance(text, bool):
        raise _error(text)
    if isinstance(text, numbers.Real):
        value = float(text)
    elif isinstance(text, str):
        match = _ANGLE.match(text)
        if match is None:
            raise _error(text)
        if match["deg"] is not None:
            value = math.radians(float(match["deg"]))
        elif match["plain"] is not None:
            value = float(match["plain"])
        else:
            coef = float(match["coef"]) if match["coef"] is not None else 1.0
            den = float(match["den"]) if match["den"] is not None else 1.0
            if den == 0.0:
                raise _error(text)
            value = coef * math.pi / den
        if match["sign"] == "-":
            value = -value
    else:
        raise _error(text)
    if not math.isfinite(value):
        raise _error(text)
    return value
