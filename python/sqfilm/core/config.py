"""The parameters of a simulation: one frozen, validated dataclass, and the table of their ranges.

:data:`PARAMETERS` states, for every :class:`Config` field, what it means, its unit, its default
and the range it must lie in. That one table drives every check (a value from the command line, a
TOML file, ``Config(...)`` in Python or the config stored in a run file goes through
:func:`check_field` and :meth:`Config.__post_init__`), the option help of the command line and the
parameter table of ``docs/model.md`` (a test keeps that table equal to this one).

Units: lengths in L, the length in which ``r_s`` is given (``r_s = 1`` by default, so lengths are
in object radii); forces in γL, torques in γL², pressures in γ/L; angles in radians.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import os
import stat
import sys
from types import MappingProxyType
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping, Optional, Tuple, Union

import numpy as np

from .angles import parse_angle
from .foam import START_ABOVE_REST, FilmSpec, default_start, film_specs
from .rotations import rotation_zyx
from .shape import superellipsoid_reach, superellipsoid_support, superellipsoid_volume

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

__all__ = ["Config", "Param", "PARAMETERS", "check_field", "require_config", "METHODS", "ANGLE_FIELDS", "MAX_FILMS",
           "read_toml", "default_epsilon", "default_edge_far", "estimated_faces", "DEFAULT_GRADING", "MAX_FACES",
           "BYTES_PER_FACE", "MAX_CONFIG_BYTES", "ACCURATE_MESH", "PRESETS", "preset_text", "parameter_table"]

#: Minimisation methods of the core.
METHODS = ("newton", "gradient")
#: Fields that may be given as angle strings (``"0.3pi"``, ``"pi/4"``).
ANGLE_FIELDS = ("phi0", "theta0", "psi0", "contact_angle")
#: The most films a tube may hold.
MAX_FILMS = 50
#: Distance from the object over which the target edge length grows by one edge: a length, so
#: that the whole sizing field scales with the edge and refinement is self-similar (at the default
#: edge 0.08 it is a growth of 0.3 per unit distance).
DEFAULT_GRADING = 0.08 / 0.3
#: The largest film mesh a config may ask for (estimated faces, :func:`estimated_faces`): about a
#: gigabyte of memory and minutes per equilibrium; the finest edge at the default tube is 0.4 million.
MAX_FACES = 1_000_000
#: Memory of the film per face while it is solved (measured: 0.71-0.77 kB at 22k-122k faces).
BYTES_PER_FACE = 1000
#: Faces per unit area of film per 1/edge^2 in the core's meshes (measured 4.99-5.02 on uniform meshes).
_FACES_PER_AREA = 5.0
#: A config file larger than this is not a config file.
MAX_CONFIG_BYTES = 1 << 20
#: The mesh on which corrected forces are most accurate per face: refined where the film turns
#: by more than 0.15 rad across an edge (where it holds on an object's rounded edge, whose radius
#: across the contact line is under two default edges), graded faster (0.2) and coarser far from
#: the object (0.5). For corrected runs: the plain film on it is less accurate than on the default
#: mesh (docs/validation.md §3.9, "A contact line on a rounded edge").
ACCURATE_MESH = MappingProxyType({"grading": 0.2, "edge_far": 0.5, "curvature_angle": 0.15})
#: Named sets of parameters (:meth:`Config.preset`, ``--preset``), the base that other values
#: override. ``default``: the defaults (the paper's model on the default mesh). ``accurate``: the
#: consistency correction on :data:`ACCURATE_MESH`; along the default fall its forces are within
#: 0.06 % of the next finer edge's (the default's: 0.24 %), for 2-3 times the time (the default
#: fall and randomly tilted cubes alike; docs/validation.md §3.7, "The accuracy targets";
#: docs/benchmarks.md). Its values are tuned at the default edge 0.08 and r_s = 1; the same mesh
#: family at another edge has edge_far = min(0.5, 6.25 edge), curvature_angle = 0.15 edge / 0.08.
PRESETS = MappingProxyType({"default": MappingProxyType({}),
                            "accurate": MappingProxyType({"correction": True, **ACCURATE_MESH})})


def preset_text(name: str) -> str:
    """A preset's values as the options that give them (``--correction on --grading 0.2 ...``).

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS`.

    Returns
    -------
    str
        The options, or ``"(the defaults)"`` for a preset that sets nothing.
    """
    def value(v: object) -> str:
        return ("on" if v else "off") if isinstance(v, bool) else _num(float(v))

    words = [f"--{field.replace('_', '-')} {value(v)}" for field, v in PRESETS[name].items()]
    return " ".join(words) if words else "(the defaults)"

_TWO_PI = 2.0 * math.pi


def default_epsilon(bond: float) -> float:
    """The paper's step factor of the quasi-static fall, ``epsilon = 1/(400 Bo)``.

    Parameters
    ----------
    bond : float
        The Bond number.

    Returns
    -------
    float
        ε [r_s per gamma r_s].
    """
    return 1.0 / (400.0 * bond)


def default_edge_far(edge: float) -> float:
    """The target edge length far from the object unless given: ``min(0.5, 5 edge)``.

    Parameters
    ----------
    edge : float
        The target edge length at the object [r_s].

    Returns
    -------
    float
        The target edge length far from it [r_s].
    """
    return min(0.5, 5.0 * edge)


def estimated_faces(r_c: float, r_s: float, edge: float, edge_far: float, grading: float = DEFAULT_GRADING) -> float:
    """The number of faces of the film mesh, estimated before it is built: the film as the tube's
    cross-section outside a disk of radius ``r_s`` (the hole of an attached film, the part of a
    free one far below the object), with the target edge ``min(edge (1 + d / grading), edge_far)``
    at a distance d from that disk, and 5 faces per ``edge^2`` of area (the core's meshes). Within
    0.92-1.33 of the meshes the core builds (free and attached films of 1000 to 630000 faces,
    tests/test_limits.py).

    Parameters
    ----------
    r_c : float
        The tube radius [L].
    r_s : float
        The object size [L].
    edge : float
        The target edge length at the object [L].
    edge_far : float
        The target edge length far from it [L].
    grading : float, optional
        The distance over which the target edge grows by one edge [L].

    Returns
    -------
    float
        The estimated number of faces.
    """
    r_s = min(r_s, r_c)
    g = edge / grading
    # edge + g d grows until it reaches edge_far at d_far, then stays there
    d_far = max(0.0, (edge_far - edge) / g)
    d_mid = min(d_far, r_c - r_s)
    # the integral of 2 pi (r_s + d) / (edge + g d)^2 over [0, d_mid], in closed form
    a, b = edge, edge + g * d_mid
    ramp = 2.0 * math.pi * ((r_s - a / g) * (1.0 / a - 1.0 / b) / g + math.log(b / a) / g**2)
    outer = math.pi * (r_c**2 - (r_s + d_mid) ** 2) / edge_far**2
    return _FACES_PER_AREA * (ramp + max(0.0, outer))


def _fmt(value: object) -> str:
    return repr(value)


def _num(x: float) -> str:
    if x == 2**63 - 1:
        return "2**63 - 1"
    if isinstance(x, int) or float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return f"{x:g}"


@dataclass(frozen=True)
class Param:
    """One Config field: its meaning, unit, the default text and the range its values must lie in.

    ``kind``: ``"real"``, ``"int"``, ``"even"`` (an even integer), ``"angle"`` (radians, or text
    such as ``0.3pi``), ``"axes"`` (three reals, each within the bounds), ``"choice"`` or
    ``"switch"`` (true or false). ``low``/``high``: the bounds of the value on its own
    (inclusive); ``relation``: how it is bounded by other fields (checked on the whole config);
    ``optional``: the default used when the value is None (the field may then be None).

    Parameters
    ----------
    name : str
        The field.
    meaning : str
        What it is, in a few words.
    unit : str
        Its unit (``L`` the length unit, ``F`` the force unit; empty for a plain number).
    kind : str
        ``"real"``, ``"int"``, ``"even"``, ``"angle"``, ``"axes"``, ``"choice"`` or ``"switch"``.
    low, high : float, optional
        The inclusive bounds of the value on its own.
    relation : str, optional
        How other fields bound it, in words.
    optional : str, optional
        What None stands for, if the field may be None.
    choices : tuple of str, optional
        The allowed values of a choice.
    """

    name: str
    meaning: str
    unit: str
    kind: str
    low: Optional[float] = None
    high: Optional[float] = None
    relation: str = ""
    optional: str = ""
    choices: Tuple[str, ...] = ()

    @property
    def default(self) -> Any:
        """The field's default value in :class:`Config`.

        Returns
        -------
        object
            The default.
        """
        return next(f.default for f in fields(Config) if f.name == self.name)

    def bounds_text(self) -> str:
        """The range on its own: ``"an even integer between 2 and 40"``.

        Returns
        -------
        str
            The text.
        """
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "switch":
            return "one of true, false"
        if self.kind == "angle":
            if self.low is not None:
                return (f"an angle between {_num(math.degrees(self.low))}deg and {_num(math.degrees(self.high))}deg "
                        f"(radians, or as 0.3pi, pi/4, 60deg)")
            return "an angle between -2pi and 2pi (radians, or as 0.3pi, pi/4, 60deg)"
        if self.kind == "axes":
            return f"three numbers a,b,c, each between {_num(self.low)} and {_num(self.high)}"
        what = {"real": "a number", "int": "an integer", "even": "an even integer"}[self.kind]
        return f"{what} between {_num(self.low)} and {_num(self.high)}"

    def range_text(self) -> str:
        """The whole allowed range, relations and the meaning of None included.

        Returns
        -------
        str
            The text.
        """
        text = self.bounds_text()
        if self.relation:
            text += f", {self.relation}"
        if self.optional:
            text += f", or None (= {self.optional})"
        return text

    def default_text(self) -> str:
        """The default as text (what None stands for, for an optional field).

        Returns
        -------
        str
            The text.
        """
        if self.optional:
            return self.optional
        value = self.default
        if isinstance(value, bool):
            return "true" if value else "false"
        return repr(value) if isinstance(value, str) else _num(value)

    def help(self) -> str:
        """The option help of the command line: meaning, unit, range, default.

        Returns
        -------
        str
            The help text.
        """
        unit = f" [{self.unit}]" if self.unit else ""
        text = self.bounds_text() + (f", {self.relation}" if self.relation else "")
        return f"{self.meaning}{unit}: {text} (default {self.default_text()})".replace("%", "%%")

    def check(self, value: object) -> Any:
        """``value`` normalised (float, int or str), or ValueError naming the field and its range.

        Parameters
        ----------
        value : object
            A value of the field.

        Returns
        -------
        object
            The value normalised.
        """
        if value is None and self.optional:
            return None
        if self.kind == "axes":
            if isinstance(value, str):
                value = value.split(",")
            try:
                items = list(value)  # type: ignore[call-overload]
            except TypeError:
                raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}") from None
            numbers_ = []
            for item in items:
                if isinstance(item, str):
                    try:
                        item = float(item)
                    except ValueError:
                        raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}") from None
                if isinstance(item, (bool, np.bool_)) or not isinstance(item, numbers.Real):
                    raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
                numbers_.append(float(item))
            if len(numbers_) != 3 or not all(math.isfinite(x) and self.low <= x <= self.high for x in numbers_):
                raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
            return tuple(numbers_)
        if self.kind == "switch":
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
            return bool(value)
        if self.kind == "choice":
            if not isinstance(value, str) or value not in self.choices:
                raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
            return value
        if self.kind == "angle":
            try:
                angle = parse_angle(value)  # type: ignore[arg-type]
            except ValueError as exc:
                raise ValueError(f"{self.name} must be {self.range_text()}: {exc}") from None
            low, high = (-_TWO_PI, _TWO_PI) if self.low is None else (self.low, self.high)
            if not low <= angle <= high:
                raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
            return angle
        if self.kind in ("int", "even"):
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
                raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
            number = int(value)
            if not (self.low <= number <= self.high) or (self.kind == "even" and number % 2):
                raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
            return number
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
        number = float(value)
        if not (math.isfinite(number) and self.low <= number <= self.high):
            raise ValueError(f"{self.name} must be {self.range_text()}, got {_fmt(value)}")
        return number


_REACH = "the object's reach (r_s 3^(1/2 - 1/lam) for the paper's object)"

#: Every Config field, in field order: meaning, unit, kind, bounds, relation to other fields.
PARAMETERS: Tuple[Param, ...] = (
    Param("lam", "shape exponent of the paper's object |x|^lam + |y|^lam + |z|^lam = r_s^lam (2: sphere, large: "
          "cube); the default of lam_h and lam_v", "", "even", 2, 40),
    Param("r_s", "object size (the length unit: lengths are in r_s when r_s = 1); the default semi-axes", "L", "real",
          0.1, 10),
    Param("axes", "semi-axes a,b,c of the super-ellipsoid ((|x/a|^lam_h + |y/b|^lam_h)^(lam_v/lam_h) + "
          "|z/c|^lam_v = 1 in the body frame)", "L", "axes", 0.05, 10,
          relation="each less than r_c/2 and h/4, the smallest at least 2 edge and more than d_c",
          optional="r_s,r_s,r_s"),
    Param("lam_h", "horizontal exponent of the super-ellipsoid (in its body x-y plane)", "", "real", 2, 40,
          optional="lam"),
    Param("lam_v", "vertical exponent of the super-ellipsoid (along its body z axis)", "", "real", 2, 40,
          optional="lam"),
    Param("r_c", "tube radius", "L", "real", 0.2, 100, relation="more than 2 r_s"),
    Param("h", "tube height", "L", "real", 0.4, 1000,
          relation="more than 4 r_s; (films + 1) bubble_length when bubble_length is given"),
    Param("films", "films of the bamboo foam, spaced by the bubble length", "", "int", 1, MAX_FILMS,
          relation="bubble length h/(films + 1) at least 2 r_s"),
    Param("bubble_length", "length of each of the films + 1 bubbles (h = (films + 1) bubble_length)", "L", "real",
          0.2, 500, relation="at least 2 r_s", optional="h/(films + 1)"),
    Param("bond", "Bond number rho g r_s^2 / gamma (the object's weight)", "", "real", 0.01, 100),
    Param("gamma", "surface tension of one side of the film (sets the force unit gamma L)", "F/L", "real", 1e-3, 1e3),
    Param("epsilon", "step factor of the fall: c <- c + epsilon F, angles by epsilon tau", "L/F", "real", 1e-6, 0.1,
          optional="1/(400 bond)"),
    Param("d_c", "critical separation: the film attaches when the object comes this close", "L", "real", 1e-4, 10,
          relation="less than r_s"),
    # The bounds keep the film off tangency with the object (at 0 and pi the contact line has no
    # direction to move in across itself).
    Param("contact_angle", "contact angle of the film on the object, measured through the lower bubble (pi/2: "
          "the film meets the object at a right angle, the paper's model)", "rad", "angle",
          math.radians(1.0), math.radians(179.0)),
    Param("phi0", "initial rotation about x (R0 = Rz(psi0) Ry(theta0) Rx(phi0))", "rad", "angle"),
    Param("theta0", "initial rotation about y", "rad", "angle"),
    Param("psi0", "initial rotation about z", "rad", "angle"),
    Param("x0", "initial centre x", "L", "real", -100, 100,
          relation=f"with sqrt(x0^2 + y0^2) < r_c - {_REACH}"),
    Param("y0", "initial centre y", "L", "real", -100, 100,
          relation=f"with sqrt(x0^2 + y0^2) < r_c - {_REACH}"),
    Param("z0", "initial centre height", "L", "real", 0, 1000,
          relation=f"between {_REACH} and h minus it (a fall: the whole object above the film)"),
    Param("edge", "target edge length of the film at the object", "L", "real", 0.005, 0.5,
          relation=f"at most r_s/2; the mesh at most {MAX_FACES} faces"),
    Param("edge_far", "target edge length far from the object", "L", "real", 0.005, 25,
          relation="between edge and r_c/4", optional="min(0.5, 5 edge)"),
    Param("grading", "distance from the object over which the target edge grows by one edge (a length: the mesh "
          "refines self-similarly with edge)", "L", "real", 0.05, 10),
    Param("curvature_angle", "refine where the film turns by more than this across an edge (0 = off)", "rad", "real",
          0, 1),
    Param("correction", "correct area, dp, forces and torques of attached films for the leading error of the "
          "piecewise-linear film", "", "switch", choices=(False, True), relation="only with contact_angle = pi/2"),
    Param("tol", "convergence: relative area change between solver sweeps", "", "real", 1e-14, 1e-3),
    Param("grad_tol", "convergence: projected area gradient per vertex area (a curvature residual)", "1/L", "real",
          1e-12, 1e-3),
    Param("seed", "random seed of the jiggle", "", "int", 0, 2**63 - 1),
    Param("max_steps", "the most steps of a fall", "steps", "int", 1, 1_000_000),
    Param("max_solver_iterations", "solver iteration limit per equilibrium (the gradient method needs about 20 "
          "times as many, cheaper, iterations as newton)", "iterations", "int", 1, 100_000),
    Param("jiggle", "random normal vertex displacement at the start of a solve", "local edges", "real", 0, 0.5),
    Param("method", "minimiser", "", "choice", choices=METHODS),
    Param("snapshot_every", "store the film mesh every N steps (0 = never)", "steps", "int", 0, 1_000_000),
)

_BY_NAME = {p.name: p for p in PARAMETERS}


def check_field(name: str, value: object) -> Any:
    """The value of field ``name`` checked on its own (type and bounds) and normalised; relations
    to other fields are checked by :class:`Config`. ValueError (one line) naming the field.

    Parameters
    ----------
    name : str
        The field.
    value : object
        Its value.

    Returns
    -------
    object
        The value normalised.
    """
    if name not in _BY_NAME:
        raise ValueError(f"unknown config key {name!r}; known keys: {', '.join(_BY_NAME)}")
    return _BY_NAME[name].check(value)


def require_config(cfg: object) -> "Config":
    """``cfg`` if it is a :class:`Config`; a TypeError saying what to pass instead otherwise (the
    library's entry points check their config with it).

    Parameters
    ----------
    cfg : object
        What was passed as a config.

    Returns
    -------
    Config
        ``cfg``.
    """
    if not isinstance(cfg, Config):
        raise TypeError(f"cfg must be a sqfilm.Config (for example sqfilm.Config(lam=10), or "
                        f"sqfilm.Config.from_dict(d) for a dict), got {type(cfg).__name__}")
    return cfg


def read_toml(path: Union[str, Path]) -> dict:
    """The parameter table of a TOML file, as a plain dict (not yet validated).

    The parameters are either the file's top-level keys or, when the file has a ``[sqfilm]``
    table, that table alone (other top-level tables are then left for other tools).
    Raises ``OSError`` if the file cannot be read and ``ValueError`` (naming the file) if it is
    not a regular file of at most :data:`MAX_CONFIG_BYTES`, or not UTF-8 TOML.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    dict
        The parameter table.
    """
    path = Path(path)
    st = os.stat(path)  # FileNotFoundError, PermissionError, ...
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"{path} is a directory, not a config file")
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{path} is not a regular file (a device or a pipe), not a config file")
    if st.st_size > MAX_CONFIG_BYTES:
        raise ValueError(f"{path} is {st.st_size} bytes, more than a config file of at most {MAX_CONFIG_BYTES}")
    with path.open("rb") as stream:
        raw = stream.read(MAX_CONFIG_BYTES + 1)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path} is not a TOML config file (not UTF-8 text: byte {exc.start} is "
                         f"0x{raw[exc.start]:02x})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path} is not valid TOML: {' '.join(str(exc).split())}") from None
    table = data.get("sqfilm")
    if isinstance(table, dict):
        return dict(table)
    return data


@dataclass(frozen=True)
class Config:
    """Every parameter of a run, validated on construction.

    Lengths are in L, the length unit of ``r_s`` (``r_s = 1``: object radii); forces in γL;
    angles in radians (angle fields also accept strings such as ``"0.3pi"`` or ``"pi/4"``). Any
    invalid value raises ``ValueError`` with one line naming the field and its allowed range;
    a value of the wrong type (a string for a number, a float for an integer, a bool) is an
    invalid value too. Besides each field's range, a config must describe a mesh of at most
    :data:`MAX_FACES` faces (:func:`estimated_faces`; about a kilobyte of memory each) and an
    object that starts inside the tube. Each field's meaning, unit, default and range are those of
    :data:`PARAMETERS`:

{parameters}    """

    # the model
    lam: int = 10
    r_s: float = 1.0
    axes: Optional[Tuple[float, float, float]] = None
    lam_h: Optional[float] = None
    lam_v: Optional[float] = None
    r_c: float = 4.0
    h: float = 10.0
    films: int = 1
    bubble_length: Optional[float] = None
    bond: float = 1.95
    gamma: float = 0.5
    epsilon: Optional[float] = None
    d_c: float = 0.05
    contact_angle: float = math.pi / 2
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
    grading: float = DEFAULT_GRADING
    curvature_angle: float = 0.0
    correction: bool = False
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

        # --- each field on its own: type and range (before any arithmetic with it)
        for param in PARAMETERS:
            put(param.name, param.check(getattr(self, param.name)))

        # --- relations between fields
        if not self.r_s < self.r_c / 2.0:
            raise ValueError(
                f"r_s must be less than r_c/2 so the object fits in the tube with room, "
                f"got r_s = {self.r_s!r}, r_c = {self.r_c!r}"
            )
        length = self.bubble_length
        if length is not None and not 2.0 * self.r_s <= length:
            raise ValueError(f"bubble_length must be a number of at least 2 r_s = {2.0 * self.r_s!r}, or None "
                             f"(= h/(films + 1)), got {_fmt(length)}")
        if not self.h > 4.0 * self.r_s:
            raise ValueError(f"h must be greater than 4 r_s = {4.0 * self.r_s!r}, got {self.h!r}")
        if self.bubble_length is not None:
            tube = (self.films + 1) * length
            if abs(tube - self.h) > 1e-9 * self.h:
                raise ValueError(f"h must be (films + 1) bubble_length = {tube!r} for {self.films} film(s) of "
                                 f"bubble_length {length!r}, got {self.h!r} (leave bubble_length unset for "
                                 f"h/(films + 1))")
        elif not self.bubble_length_value >= 2.0 * self.r_s:
            raise ValueError(f"h/(films + 1) = {self.bubble_length_value!r}, the bubble length, must be at least "
                             f"2 r_s = {2.0 * self.r_s!r}: raise h or lower films = {self.films}")
        if not self.d_c < self.r_s:
            raise ValueError(f"d_c must be a positive number less than r_s = {self.r_s!r}, got {self.d_c!r}")
        if not self.edge <= self.r_s / 2.0:
            raise ValueError(f"edge must be at most r_s/2 = {self.r_s / 2.0!r} (the object needs edges "
                             f"across it), got {self.edge!r}")
        if self.correction and self.contact_angle != math.pi / 2:
            raise ValueError(f"correction is only for contact_angle = pi/2 (the excess estimate assumes a right "
                             f"angle), got contact_angle = {self.contact_angle!r}")
        if self.axes is not None:
            big, small = max(self.axes), min(self.axes)
            if not big < self.r_c / 2.0:
                raise ValueError(f"axes must each be less than r_c/2 = {self.r_c / 2.0!r} so the object fits in the "
                                 f"tube with room, got {_fmt(self.axes)}")
            if not self.h > 4.0 * big:
                raise ValueError(f"axes must each be less than h/4 = {self.h / 4.0!r}, got {_fmt(self.axes)}")
            if not small >= 2.0 * self.edge:
                raise ValueError(f"axes must each be at least 2 edge = {2.0 * self.edge!r} (the object needs edges "
                                 f"across it), got {_fmt(self.axes)}")
            if not small > self.d_c:
                raise ValueError(f"axes must each be more than d_c = {self.d_c!r}, got {_fmt(self.axes)}")
        if self.edge_far is not None:
            high = self.r_c / 4.0
            if not self.edge <= self.edge_far <= high:
                raise ValueError(f"edge_far must be a number between edge = {self.edge!r} and r_c/4 = {high!r}, "
                                 f"or None (= min(0.5, 5 edge)), got {_fmt(self.edge_far)}")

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

        # --- the work it asks for
        faces = self.estimated_faces
        if faces > MAX_FACES:
            raise ValueError(
                f"the film mesh would have about {faces:.3g} faces (r_c = {self.r_c!r}, edge = {self.edge!r}, "
                f"edge_far = {self.edge_far_value!r}), more than the {MAX_FACES} allowed (about "
                f"{MAX_FACES * BYTES_PER_FACE / 1e9:.0f} GB of memory): use a larger edge or edge_far, or a smaller r_c"
            )

    @property
    def estimated_faces(self) -> float:
        """The estimated number of faces of the film mesh (:func:`estimated_faces`)."""
        return estimated_faces(self.r_c, self.r_s, self.edge, self.edge_far_value, self.grading)

    @property
    def estimated_memory(self) -> float:
        """The estimated memory of the films of a run while they are solved, in bytes: each of the
        ``films`` films counted as meshed at the object (a bound: far films are coarser)."""
        return self.films * self.estimated_faces * BYTES_PER_FACE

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
    def shape_axes(self) -> Tuple[float, float, float]:
        """The object's semi-axes ``(a, b, c)``: ``axes``, or ``(r_s, r_s, r_s)``."""
        return self.axes if self.axes is not None else (self.r_s, self.r_s, self.r_s)

    @property
    def shape_lam_h(self) -> float:
        """The horizontal exponent: ``lam_h``, or ``lam``."""
        return float(self.lam_h if self.lam_h is not None else self.lam)

    @property
    def shape_lam_v(self) -> float:
        """The vertical exponent: ``lam_v``, or ``lam``."""
        return float(self.lam_v if self.lam_v is not None else self.lam)

    @property
    def shape(self) -> Tuple[Tuple[float, float, float], float, float]:
        """``(axes, lam_h, lam_v)`` of the object (defaults resolved)."""
        return self.shape_axes, self.shape_lam_h, self.shape_lam_v

    @property
    def paper_object(self) -> bool:
        """Whether the object is the paper's ``||p||_lam = r_s`` (axes, lam_h and lam_v unset or
        equal to r_s and lam)."""
        return self.shape_axes == (self.r_s,) * 3 and self.shape_lam_h == self.shape_lam_v == float(self.lam)

    @property
    def is_sphere(self) -> bool:
        """Whether the object is a sphere (every orientation the same)."""
        a, b, c = self.shape_axes
        return a == b == c and self.shape_lam_h == self.shape_lam_v == 2.0

    def make_object(self, centre, R):
        """The core's object at a pose (:class:`sqfilm._core.SuperQuadric`).

        Parameters
        ----------
        centre : array_like, shape (3,)
            The centre.
        R : array_like, shape (3, 3)
            The rotation (columns: the body axes).

        Returns
        -------
        SuperQuadric
            The object.
        """
        from .native import native

        c, R = np.asarray(centre, dtype=float), np.asarray(R, dtype=float)
        if self.paper_object:
            return native().SuperQuadric(self.lam, self.r_s, c, R)
        return native().SuperQuadric(np.asarray(self.shape_axes, dtype=float), self.shape_lam_h, self.shape_lam_v, c, R)

    @property
    def object_volume(self) -> float:
        """``V_obj``: ``8 Γ(1+1/λ)³ / Γ(1+3/λ) r_s³`` for the paper's object, in general
        ``abc · 4 Γ(1+1/λh)²/Γ(1+2/λh) · 2 Γ(1+1/λv) Γ(1+2/λv)/Γ(1+3/λv)``."""
        if self.paper_object:
            lam = self.lam
            return 8.0 * math.gamma(1.0 + 1.0 / lam) ** 3 / math.gamma(1.0 + 3.0 / lam) * self.r_s**3
        return superellipsoid_volume(self.shape_axes, self.shape_lam_h, self.shape_lam_v)

    @property
    def object_reach(self) -> float:
        """The largest distance from the object's centre to its surface: ``r_s 3^(1/2 - 1/λ)``
        for the paper's object (the corner direction; ``r_s`` for the sphere, ``→ r_s √3`` for
        the cube), in general the maximum over the surface (:func:`superellipsoid_reach`)."""
        if self.paper_object:
            return self.r_s * 3.0 ** (0.5 - 1.0 / self.lam)
        return superellipsoid_reach(self.shape_axes, self.shape_lam_h, self.shape_lam_v)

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
        """``(z_min, z_max)`` of the object in its initial pose: ``z0 ∓ h(e_z)``, the support
        function ``r_s ‖R₀ᵀ e_z‖_q`` with ``q = λ/(λ−1)`` for the paper's object (the dual norm of
        the λ-norm), the nested dual norm in general (:func:`superellipsoid_support`).

        Returns
        -------
        tuple of float
            ``(z_min, z_max)`` [r_s].
        """
        u = np.abs(self.initial_rotation()[2])  # e_z in body coordinates
        if self.paper_object:
            q = self.lam / (self.lam - 1.0)
            half = self.r_s * float(np.sum(u**q) ** (1.0 / q))
        else:
            half = superellipsoid_support(self.shape_axes, self.shape_lam_h, self.shape_lam_v, u)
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
        specs = self.film_specs
        below = []
        for i, spec in enumerate(specs):
            if z_min > spec.flat_above:
                below.append(False)
            elif z_max < spec.flat_below:
                below.append(True)
            else:
                what = "the film" if self.films == 1 else f"film {spec.index}"
                # The starts just above and just below this film, each within its bubble: under the
                # film above it (or the z0 range's top) and over the film below it (or the range's foot).
                above, below_it = self.z0 - z_min + spec.flat_above, self.z0 - z_max + spec.flat_below
                ceiling = self.h - self.object_reach if i == 0 else self.z0 - z_max + specs[i - 1].flat_below
                floor = self.object_reach if i == len(specs) - 1 else self.z0 - z_min + specs[i + 1].flat_above
                options = []
                if above < ceiling:
                    options.append(f"> {above:.6g}" if i == 0 else f"between {above:.6g} and {ceiling:.6g}")
                if below_it > floor:
                    options.append(f"< {below_it:.6g}" if i == len(specs) - 1 else
                                   f"between {floor:.6g} and {below_it:.6g}")
                where = (f"for the object to start clear of {what} at z = {spec.flat_above:.6g} (its bottom is at "
                         f"{z_min:.6g}, its top at {z_max:.6g}), got {_fmt(self.z0)}")
                if not options:
                    raise ValueError(f"z0 cannot be chosen {where}: the object, {z_max - z_min:.4g} tall in this "
                                     f"orientation, fits in neither bubble next to {what}")
                raise ValueError(f"z0 must be {options[0]}" + (f" (or {options[1]})" if len(options) > 1 else "")
                                 + f" {where}")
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
        w = np.abs(self.initial_rotation().T @ u)  # the directions in the body frame
        if self.paper_object:
            q = self.lam / (self.lam - 1.0)
            support = self.r_s * np.sum(w**q, axis=0) ** (1.0 / q)
        else:
            support = superellipsoid_support(*self.shape, w.T)
        return float(np.max(self.x0 * u[0] + self.y0 * u[1] + support))

    def initial_rotation(self) -> np.ndarray:
        """``R_0 = R_z(ψ₀) R_y(θ₀) R_x(φ₀)``, (3, 3) float64; its columns are the body axes.

        Returns
        -------
        ndarray, shape (3, 3)
            ``R0``.
        """
        return rotation_zyx(self.phi0, self.theta0, self.psi0)

    def initial_centre(self) -> np.ndarray:
        """``(x0, y0, z0)``, (3,) float64.

        Returns
        -------
        ndarray, shape (3,)
            The initial centre [r_s].
        """
        return np.array([self.x0, self.y0, self.z0], dtype=float)

    # ------------------------------------------------------------------ (de)serialisation
    @classmethod
    def field_names(cls) -> tuple:
        """The names of the fields, in order.

        Returns
        -------
        tuple of str
            ``("lam", "r_s", ...)``.
        """
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Config":
        """A Config from a mapping of field names; unknown keys raise ``ValueError``.

        Angle fields may be strings (``"0.3pi"``, ``"pi/4"``). Two fields absent from ``data``
        follow from the others (as a TOML file or the command line give them): ``h`` is
        ``(films + 1) bubble_length`` when ``bubble_length`` is given, and ``z0`` starts the object
        above the top film (:func:`~sqfilm.core.foam.default_start`: 6.2 for the default tube) when
        any of ``h``, ``films``, ``bubble_length`` is given.

        Parameters
        ----------
        data : mapping
            Field name -> value; missing fields take their defaults.

        Returns
        -------
        Config
            The validated config.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"a config must be a table of parameters, got {type(data).__name__}")
        if not all(isinstance(key, str) for key in data):
            raise ValueError(f"config keys must be names, got {sorted(repr(k) for k in data)}")
        known = set(cls.field_names())
        unknown = sorted(str(key) for key in data if key not in known)
        if unknown:
            names = ", ".join(repr(k) for k in unknown)
            raise ValueError(f"unknown config key(s) {names}; known keys: {', '.join(cls.field_names())}")
        values = {str(k): v for k, v in data.items()}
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
            if all(plain) and isinstance(films, numbers.Integral) and films >= 1 and lam > 1 and \
                    all(math.isfinite(float(v)) for v in (h, lam, r_s)):
                values["z0"] = default_start(films, float(h), float(r_s) * 3.0 ** (0.5 - 1.0 / float(lam)))
        return cls(**values)

    @classmethod
    def preset(cls, name: str, **changes: Any) -> "Config":
        """The Config of a named preset (:data:`PRESETS`), with some fields changed.

        Parameters
        ----------
        name : str
            ``"default"`` or ``"accurate"``.
        **changes
            Field name -> value, over the preset's (as :meth:`from_dict` takes them).

        Returns
        -------
        Config
            The validated config.
        """
        if not isinstance(name, str) or name not in PRESETS:
            raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {name!r}")
        return cls.from_dict({**PRESETS[name], **changes})

    @classmethod
    def from_toml(cls, path: Union[str, Path]) -> "Config":
        """A Config from a TOML file (top-level keys or a ``[sqfilm]`` table).

        Parameters
        ----------
        path : str or Path
            The TOML file.

        Returns
        -------
        Config
            The validated config.
        """
        return cls.from_dict(read_toml(path))

    def to_dict(self) -> dict:
        """Every field as a plain Python value (``None`` for unset optional fields).

        Returns
        -------
        dict
            Field name -> value.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_json(self, **kwargs: Any) -> str:
        """The fields as a JSON object (as stored in the ``config`` attribute of a run file).

        Parameters
        ----------
        **kwargs
            Passed to :func:`json.dumps` (``indent``, ...).

        Returns
        -------
        str
            The JSON text.
        """
        return json.dumps(self.to_dict(), **kwargs)

    def to_toml(self) -> str:
        """The fields as TOML text readable by :meth:`from_toml` (unset optional fields omitted).

        Returns
        -------
        str
            The TOML text.
        """
        import tomli_w

        return tomli_w.dumps({name: value for name, value in self.to_dict().items() if value is not None})

    def replace(self, **changes: Any) -> "Config":
        """A copy with some fields changed, validated like a new Config.

        Parameters
        ----------
        **changes
            Field name -> new value.

        Returns
        -------
        Config
            The changed, validated copy.
        """
        unknown = sorted(key for key in changes if key not in self.field_names())
        if unknown:
            raise ValueError(f"unknown config key(s) {', '.join(repr(k) for k in unknown)}")
        return dataclasses.replace(self, **changes)


def parameter_table(markdown: bool = True) -> str:
    """The table of :data:`PARAMETERS`: name, meaning, unit, default, allowed range. Markdown (the
    table of docs/model.md) or plain text (the one in :class:`Config`'s docstring).

    Parameters
    ----------
    markdown : bool, optional
        Markdown (True) or plain text.

    Returns
    -------
    str
        The table.
    """
    if markdown:
        lines = ["| name | meaning | unit | default | allowed range |", "|---|---|---|---|---|"]
        for p in PARAMETERS:
            cells = (f"`{p.name}`", p.meaning, p.unit or "1", p.default_text(), p.range_text())
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        return "\n".join(lines) + "\n"
    lines = []
    for p in PARAMETERS:
        unit = f" [{p.unit}]" if p.unit else ""
        lines.append(f"        {p.name}: {p.meaning}{unit}; default {p.default_text()}; {p.range_text()}")
    return "\n".join(lines) + "\n"


def _parameters_section() -> str:
    """Config's numpydoc Parameters section, from :data:`PARAMETERS`: each field's type, meaning,
    unit, default and range (the range verbatim, as inline literal text)."""
    types = {"real": "float", "int": "int", "even": "int", "angle": "float or str", "axes": "tuple of float",
             "choice": "str", "switch": "bool"}
    lines = ["    Parameters", "    ----------"]
    for p in PARAMETERS:
        meaning = (p.meaning[0].upper() + p.meaning[1:]).replace("|", "\\|").replace("*", "\\*")
        lines.append(f"    {p.name} : {types[p.kind]}{' or None' if p.optional else ''}")
        lines.append(f"        {meaning} [{p.unit or '1'}]; default {p.default_text()}; ``{p.range_text()}``.")
    return "\n".join(lines) + "\n"


if Config.__doc__:
    Config.__doc__ = Config.__doc__.replace("{parameters}", _parameters_section())

