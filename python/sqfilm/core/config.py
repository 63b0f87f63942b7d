"""The parameters of a simulation: one frozen, validated dataclass."""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import sys
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping, Optional, Union

import numpy as np

from .angles import parse_angle
from .rotations import rotation_zyx

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

__all__ = ["Config", "METHODS", "ANGLE_FIELDS", "read_toml", "default_epsilon", "default_edge_far", "SIZING_GROWTH"]

#: Minimisation methods of the core.
METHODS = ("newton", "gradient")
#: Fields that may be given as angle strings (``"0.3pi"``, ``"pi/4"``).
ANGLE_FIELDS = ("phi0", "theta0", "psi0")
#: Growth of the target edge length with the distance from the object (per unit length).
SIZING_GROWTH = 0.3


def default_epsilon(bond: float) -> float:
    """The paper's step factor of the quasi-static fall, ``epsilon = 1/(400 Bo)``."""
    return 1.0 / (400.0 * bond)


def default_edge_far(edge: float) -> float:
    """The target edge length far from the object unless given: ``min(0.5, 5 edge)``."""
    return min(0.5, 5.0 * edge)

def _fmt(value: object) -> str:
    return repr(value)


def _real(name: str, value: object, what: str) -> float:
    """``value`` as a finite float, or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be {what}, got {_fmt(value)}")
    result = float(value)
    if not math.isfinite(result):
        raise ValueError(f"{name} must be {what}, got {_fmt(value)}")
    return result


def _integer(name: str, value: object, what: str) -> int:
    """``value`` as an int (bool excluded), or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be {what}, got {_fmt(value)}")
    return int(value)


def read_toml(path: Union[str, Path]) -> dict:
    """The parameter table of a TOML file, as a plain dict (not yet validated).

    The parameters are either the file's top-level keys or, when the file has a ``[sqfilm]``
    table, that table alone (other top-level tables are then left for other tools).
    Raises ``OSError`` if the file cannot be read and ``ValueError`` if it is not valid TOML.
    """
    path = Path(path)
    with path.open("rb") as stream:
        try:
            data = tomllib.load(stream)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path} is not valid TOML: {exc}") from None
    table = data.get("sqfilm")
    if isinstance(table, dict):
        return dict(table)
    return data


@dataclass(frozen=True)
class Config:
    """Every parameter of a run, validated on construction.

    Lengths are in units of the object radius scale of the paper (``r_s = 1``); angles in
    radians (angle fields also accept strings such as ``"0.3pi"`` or ``"pi/4"``). Any invalid
    value raises ``ValueError`` with one line naming the field and its allowed range.
    """

    # the model
    lam: int = 10
    r_s: float = 1.0
    r_c: float = 4.0
    h: float = 10.0
    bond: float = 1.95
    gamma: float = 0.5
    epsilon: Optional[float] = None
    d_c: float = 0.05
    # the initial pose
    phi0: float = 0.0
    theta0: float = 0.0
    psi0: float = 0.0
    x0: float = 0.0
    y0: float = 0.0
    z0: float = 6.2
    # the mesh
    edge: float = 0.08
    edge_far: Optional[float] = None
    curvature_angle: float = 0.0
    # the solver
    tol: float = 1e-9
    grad_tol: float = 1e-7
    seed: int = 0
    max_steps: int = 5000
    max_solver_iterations: int = 200
    jiggle: float = 0.0
    method: str = "newton"
    snapshot_every: int = 0

    def __post_init__(self) -> None:
        def put(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        # --- each field on its own: type and range
        lam = _integer("lam", self.lam, "an even integer between 2 and 40")
        if not (2 <= lam <= 40 and lam % 2 == 0):
            raise ValueError(f"lam must be an even integer between 2 and 40, got {_fmt(self.lam)}")
        put("lam", lam)

        for name, what in (
            ("r_s", "a positive number"),
            ("r_c", "a positive number"),
            ("h", "a positive number"),
            ("bond", "a positive number"),
            ("gamma", "a positive number"),
            ("d_c", "a positive number"),
            ("grad_tol", "a positive number"),
        ):
            value = _real(name, getattr(self, name), what)
            if value <= 0.0:
                raise ValueError(f"{name} must be {what}, got {_fmt(getattr(self, name))}")
            put(name, value)

        if self.epsilon is not None:
            value = _real("epsilon", self.epsilon, "a positive number or None (= 1/(400 bond))")
            if value <= 0.0:
                raise ValueError(
                    f"epsilon must be a positive number or None (= 1/(400 bond)), got {_fmt(self.epsilon)}"
                )
            put("epsilon", value)

        for name in ANGLE_FIELDS:
            raw = getattr(self, name)
            try:
                put(name, parse_angle(raw))
            except ValueError as exc:
                raise ValueError(f"{name} must be a finite angle in radians or a multiple of pi: {exc}") from None

        for name in ("x0", "y0", "z0"):
            put(name, _real(name, getattr(self, name), "a finite number"))

        edge = _real("edge", self.edge, "a number between 0.005 and 0.5")
        if not 0.005 <= edge <= 0.5:
            raise ValueError(f"edge must be a number between 0.005 and 0.5, got {_fmt(self.edge)}")
        put("edge", edge)

        bend = _real("curvature_angle", self.curvature_angle, "a number between 0 and 1 (radians; 0 = off)")
        if not 0.0 <= bend <= 1.0:
            raise ValueError(f"curvature_angle must be a number between 0 and 1 (radians; 0 = off), "
                             f"got {_fmt(self.curvature_angle)}")
        put("curvature_angle", bend)

        tol = _real("tol", self.tol, "a number between 1e-14 and 1e-3")
        if not 1e-14 <= tol <= 1e-3:
            raise ValueError(f"tol must be a number between 1e-14 and 1e-3, got {_fmt(self.tol)}")
        put("tol", tol)

        jiggle = _real("jiggle", self.jiggle, "a non-negative number")
        if jiggle < 0.0:
            raise ValueError(f"jiggle must be a non-negative number, got {_fmt(self.jiggle)}")
        put("jiggle", jiggle)

        for name, low, what in (
            ("seed", 0, "an integer between 0 and 2**63 - 1"),
            ("max_steps", 1, "an integer >= 1"),
            ("max_solver_iterations", 1, "an integer >= 1"),
            ("snapshot_every", 0, "an integer >= 0 (0 = no snapshots)"),
        ):
            value = _integer(name, getattr(self, name), what)
            if value < low or (name == "seed" and value >= 2**63):
                raise ValueError(f"{name} must be {what}, got {_fmt(getattr(self, name))}")
            put(name, value)

        if not isinstance(self.method, str) or self.method not in METHODS:
            choices = ", ".join(repr(m) for m in METHODS)
            raise ValueError(f"method must be one of {choices}, got {_fmt(self.method)}")

        # --- relations between fields
        if not self.r_s < self.r_c / 2.0:
            raise ValueError(
                f"r_s must be less than r_c/2 so the object fits in the tube with room, "
                f"got r_s = {self.r_s!r}, r_c = {self.r_c!r}"
            )
        if not self.h > 4.0 * self.r_s:
            raise ValueError(f"h must be greater than 4 r_s = {4.0 * self.r_s!r}, got {self.h!r}")
        if not self.d_c < self.r_s:
            raise ValueError(f"d_c must be a positive number less than r_s = {self.r_s!r}, got {self.d_c!r}")
        if self.edge_far is not None:
            high = self.r_c / 4.0
            what = f"a number between edge = {self.edge!r} and r_c/4 = {high!r}, or None (= min(0.5, 5 edge))"
            value = _real("edge_far", self.edge_far, what)
            if not self.edge <= value <= high:
                raise ValueError(f"edge_far must be {what}, got {_fmt(self.edge_far)}")
            put("edge_far", value)

        # --- the object must start inside the tube, whatever its orientation
        reach = self.object_reach
        radial = math.hypot(self.x0, self.y0)
        if not radial + reach < self.r_c:
            raise ValueError(
                f"the object at (x0, y0) = ({self.x0!r}, {self.y0!r}) does not fit in the tube of "
                f"radius r_c = {self.r_c!r}: need sqrt(x0^2 + y0^2) < r_c - {reach:.6g}"
            )
        if not reach < self.z0 < self.h - reach:
            raise ValueError(
                f"z0 must keep the object inside the tube, between {reach:.6g} and "
                f"{self.h - reach:.6g}, got {self.z0!r}"
            )

    # ------------------------------------------------------------------ derived values
    @property
    def epsilon_value(self) -> float:
        """The step factor ε of the quasi-static fall (``1/(400 bond)`` unless given)."""
        return self.epsilon if self.epsilon is not None else default_epsilon(self.bond)

    @property
    def edge_far_value(self) -> float:
        """The target edge length far from the object (``min(0.5, 5 edge)`` unless given)."""
        return self.edge_far if self.edge_far is not None else default_edge_far(self.edge)

    @property
    def object_volume(self) -> float:
        """``V_obj = 8 Γ(1+1/λ)³ / Γ(1+3/λ) r_s³``."""
        lam = self.lam
        return 8.0 * math.gamma(1.0 + 1.0 / lam) ** 3 / math.gamma(1.0 + 3.0 / lam) * self.r_s**3

    @property
    def object_reach(self) -> float:
        """The largest distance from the object's centre to its surface: ``r_s 3^(1/2 - 1/λ)``
        (the corner direction; ``r_s`` for the sphere, ``→ r_s √3`` for the cube)."""
        return self.r_s * 3.0 ** (0.5 - 1.0 / self.lam)

    @property
    def target_volume(self) -> float:
        """``V_t = ½ (π r_c² h − V_obj)``, the volume of each bubble."""
        return 0.5 * (math.pi * self.r_c**2 * self.h - self.object_volume)

    @property
    def flat_height_above(self) -> float:
        """Height of the flat film while the whole object is in the upper bubble."""
        return self.h / 2.0 - self.object_volume / (2.0 * math.pi * self.r_c**2)

    @property
    def flat_height_below(self) -> float:
        """Height of the flat film once the whole object is in the lower bubble."""
        return self.h / 2.0 + self.object_volume / (2.0 * math.pi * self.r_c**2)

    @property
    def weight(self) -> float:
        """The object's weight ``W = Bo γ V_obj / r_s²`` (acting along −z)."""
        return self.bond * self.gamma * self.object_volume / self.r_s**2

    def initial_z_extent(self) -> tuple:
        """``(z_min, z_max)`` of the object in its initial pose: ``z0 ∓ r_s ‖R₀ᵀ e_z‖_q`` with
        ``q = λ/(λ−1)``, the support function of the super-quadric (the dual norm of the λ-norm)."""
        u = np.abs(self.initial_rotation()[2])  # e_z in body coordinates
        q = self.lam / (self.lam - 1.0)
        half = self.r_s * float(np.sum(u**q) ** (1.0 / q))
        return self.z0 - half, self.z0 + half

    def check_fall_start(self) -> None:
        """A fall must start with the whole object above the free film (ValueError naming z0)."""
        z_min, _ = self.initial_z_extent()
        film = self.flat_height_above
        if not z_min > film:
            need = self.z0 - z_min + film
            raise ValueError(f"z0 must be > {need:.6g} for a fall (the object must start above the film at "
                             f"z = {film:.6g}; its bottom is at {z_min:.6g}), got {_fmt(self.z0)}")

    def initial_rotation(self) -> np.ndarray:
        """``R_0 = R_z(ψ₀) R_y(θ₀) R_x(φ₀)``, (3, 3) float64; its columns are the body axes."""
        return rotation_zyx(self.phi0, self.theta0, self.psi0)

    def initial_centre(self) -> np.ndarray:
        """``(x0, y0, z0)``, (3,) float64."""
        return np.array([self.x0, self.y0, self.z0], dtype=float)

    # ------------------------------------------------------------------ (de)serialisation
    @classmethod
    def field_names(cls) -> tuple:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Config":
        """A Config from a mapping of field names; unknown keys raise ``ValueError``.

        Angle fields may be strings (``"0.3pi"``, ``"pi/4"``).
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"a config must be a table of parameters, got {type(data).__name__}")
        known = set(cls.field_names())
        unknown = sorted(str(key) for key in data if key not in known)
        if unknown:
            names = ", ".join(repr(k) for k in unknown)
            raise ValueError(f"unknown config key(s) {names}; known keys: {', '.join(cls.field_names())}")
        return cls(**dict(data))

    @classmethod
    def from_toml(cls, path: Union[str, Path]) -> "Config":
        """A Config from a TOML file (top-level keys or a ``[sqfilm]`` table)."""
        return cls.from_dict(read_toml(path))

    def to_dict(self) -> dict:
        """Every field as a plain Python value (``None`` for unset optional fields)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_json(self, **kwargs: Any) -> str:
        """The fields as a JSON object (as stored in the ``config`` attribute of a run file)."""
        return json.dumps(self.to_dict(), **kwargs)

    def to_toml(self) -> str:
        """The fields as TOML text readable by :meth:`from_toml` (unset optional fields omitted)."""
        import tomli_w

        return tomli_w.dumps({name: value for name, value in self.to_dict().items() if value is not None})

    def replace(self, **changes: Any) -> "Config":
        """A copy with some fields changed, validated like a new Config."""
        unknown = sorted(key for key in changes if key not in self.field_names())
        if unknown:
            raise ValueError(f"unknown config key(s) {', '.join(repr(k) for k in unknown)}")
        return dataclasses.replace(self, **changes)
