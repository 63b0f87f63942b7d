"""The parameters of a simulation: one frozen, validated dataclass."""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import sys
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping, Optional, Tuple, Union

import numpy as np

from .angles import parse_angle
from .foam import START_ABOVE_REST, FilmSpec, default_start, film_specs
from .rotations import rotation_zyx

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

__all__ = ["Config", "METHODS", "ANGLE_FIELDS", "MAX_FILMS", "read_toml", "default_epsilon", "default_edge_far",
           "SIZING_GROWTH"]

#: Minimisation methods of the core.
METHODS = ("newton", "gradient")
#: Fields that may be given as angle strings (``"0.3pi"``, ``"pi/4"``).
ANGLE_FIELDS = ("phi0", "theta0", "psi0")
#: The most films a tube may hold.
MAX_FILMS = 50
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
    films: int = 1
    bubble_length: Optional[float] = None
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

        films = _integer("films", self.films, f"an integer between 1 and {MAX_FILMS}")
        if not 1 <= films <= MAX_FILMS:
            raise ValueError(f"films must be an integer between 1 and {MAX_FILMS}, got {_fmt(self.films)}")
        put("films", films)

        if not isinstance(self.method, str) or self.method not in METHODS:
            choices = ", ".join(repr(m) for m in METHODS)
            raise ValueError(f"method must be one of {choices}, got {_fmt(self.method)}")

        # --- relations between fields
        if not self.r_s < self.r_c / 2.0:
            raise ValueError(
                f"r_s must be less than r_c/2 so the object fits in the tube with room, "
                f"got r_s = {self.r_s!r}, r_c = {self.r_c!r}"
            )
        if self.bubble_length is not None:
            what = f"a number of at least 2 r_s = {2.0 * self.r_s!r}, or None (= h/(films + 1))"
            length = _real("bubble_length", self.bubble_length, what)
            if not 2.0 * self.r_s <= length:
                raise ValueError(f"bubble_length must be {what}, got {_fmt(self.bubble_length)}")
        if not self.h > 4.0 * self.r_s:
            raise ValueError(f"h must be greater than 4 r_s = {4.0 * self.r_s!r}, got {self.h!r}")
        if self.bubble_length is not None:
            tube = (self.films + 1) * length
            if abs(tube - self.h) > 1e-9 * self.h:
                raise ValueError(f"h must be (films + 1) bubble_length = {tube!r} for {self.films} film(s) of "
                                 f"bubble_length {length!r}, got {self.h!r} (leave bubble_length unset for "
                                 f"h/(films + 1))")
            put("bubble_length", length)
        elif not self.bubble_length_value >= 2.0 * self.r_s:
            raise ValueError(f"h/(films + 1) = {self.bubble_length_value!r}, the bubble length, must be at least "
                             f"2 r_s = {2.0 * self.r_s!r}: raise h or lower films = {self.films}")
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
    def bubble_length_value(self) -> float:
        """The length L of each of the films + 1 bubbles: ``h / (films + 1)``."""
        return self.h / (self.films + 1)

    @property
    def film_specs(self) -> Tuple[FilmSpec, ...]:
        """The films of the tube, top first: rest plane, gas below, flat heights
        (:mod:`sqfilm.core.foam`)."""
        return film_specs(self.films, self.h, self.r_c, self.object_volume)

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
        """The gas volume of each bubble, ``(π r_c² h − V_obj) / (films + 1)``: ``V_t = ½ (π r_c² h −
        V_obj)`` for one film, the gas below it."""
        return self.film_specs[-1].target_volume

    @property
    def flat_height_above(self) -> float:
        """Height of the top film while flat with the whole object above it (for one film: the
        flat film before contact, ``h/2 − V_obj/(2π r_c²)``)."""
        return self.film_specs[0].flat_above

    @property
    def flat_height_below(self) -> float:
        """Height of the lowest film when flat with the whole object below it (for one film: the
        flat film after detachment, ``h/2 + V_obj/(2π r_c²)``)."""
        return self.film_specs[-1].flat_below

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

    def films_above_start(self) -> Tuple[bool, ...]:
        """For each film (top first): whether the object starts entirely below it.

        Returns
        -------
        tuple of bool
            One per film, top first.

        Raises
        ------
        ValueError
            Naming z0, if the object starts across a free film (a fall and a probe start clear
            of every film).
        """
        z_min, z_max = self.initial_z_extent()
        below = []
        for spec in self.film_specs:
            if z_min > spec.flat_above:
                below.append(False)
            elif z_max < spec.flat_below:
                below.append(True)
            else:
                what = "the film" if self.films == 1 else f"film {spec.index}"
                raise ValueError(f"z0 must be > {self.z0 - z_min + spec.flat_above:.6g} (or < "
                                 f"{self.z0 - z_max + spec.flat_below:.6g}) for the object to start clear of "
                                 f"{what} at z = {spec.flat_above:.6g} (its bottom is at {z_min:.6g}, its top at "
                                 f"{z_max:.6g}), got {_fmt(self.z0)}")
        return tuple(below)

    def check_fall_start(self) -> None:
        """A fall must start with the whole object above the free film, or for a foam clear of every
        film and above the lowest (ValueError naming z0)."""
        z_min, _ = self.initial_z_extent()
        film = self.film_specs[-1].flat_above if self.films > 1 else self.flat_height_above
        if not z_min > film:
            need = self.z0 - z_min + film
            where = "the film" if self.films == 1 else "the lowest film"
            raise ValueError(f"z0 must be > {need:.6g} for a fall (the object must start above {where} at "
                             f"z = {film:.6g}; its bottom is at {z_min:.6g}), got {_fmt(self.z0)}")
        self.films_above_start()
        gap = self.r_c - self.initial_max_radius()
        if not gap >= self.d_c:
            raise ValueError(f"x0, y0 must keep the object at least d_c = {self.d_c!r} from the tube wall at the "
                             f"start of a fall (its gap is {gap:.6g}), got ({self.x0!r}, {self.y0!r})")
        if not z_min >= self.d_c:
            raise ValueError(f"z0 must keep the object at least d_c = {self.d_c!r} above the base at the start "
                             f"of a fall (its bottom is at {z_min:.6g}), got {_fmt(self.z0)}")

    def initial_max_radius(self) -> float:
        """The object's largest distance from the tube's axis in its initial pose: the largest
        ``c·u + h(u)`` over horizontal unit u, h the support function (a scan of 3600 directions,
        below the true value by at most 1e-6 r_s).

        Returns
        -------
        float
            The distance [r_s].
        """
        a = np.linspace(0.0, 2.0 * math.pi, 3600, endpoint=False)
        u = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)])
        q = self.lam / (self.lam - 1.0)
        support = self.r_s * np.sum(np.abs(self.initial_rotation().T @ u) ** q, axis=0) ** (1.0 / q)
        return float(np.max(self.x0 * u[0] + self.y0 * u[1] + support))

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

        Angle fields may be strings (``"0.3pi"``, ``"pi/4"``). Two fields absent from ``data``
        follow from the others (as a TOML file or the command line give them): ``h`` is
        ``(films + 1) bubble_length`` when ``bubble_length`` is given, and ``z0`` starts the object
        above the top film (:func:`~sqfilm.core.foam.default_start`: 6.2 for the default tube) when
        any of ``h``, ``films``, ``bubble_length`` is given.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"a config must be a table of parameters, got {type(data).__name__}")
        known = set(cls.field_names())
        unknown = sorted(str(key) for key in data if key not in known)
        if unknown:
            names = ", ".join(repr(k) for k in unknown)
            raise ValueError(f"unknown config key(s) {names}; known keys: {', '.join(cls.field_names())}")
        values = dict(data)
        films = values.get("films", 1)
        length = values.get("bubble_length")
        numbers_given = isinstance(films, numbers.Integral) and not isinstance(films, bool) and \
            isinstance(length, numbers.Real) and not isinstance(length, bool)
        if "h" not in values and length is not None and numbers_given and math.isfinite(length) and length > 0:
            values["h"] = (films + 1) * float(length)
        tube_given = any(key in values for key in ("h", "films", "bubble_length"))
        if "z0" not in values and tube_given:
            h, lam, r_s = values.get("h", cls.h), values.get("lam", cls.lam), values.get("r_s", cls.r_s)
            plain = [isinstance(v, numbers.Real) and not isinstance(v, bool) for v in (films, h, lam, r_s)]
            if all(plain) and isinstance(films, numbers.Integral) and films >= 1 and lam > 1:
                values["z0"] = default_start(films, float(h), float(r_s) * 3.0 ** (0.5 - 1.0 / float(lam)))
        return cls(**values)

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
