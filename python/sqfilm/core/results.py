"""Small result objects returned by the Python layer."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["EquilibriumResult", "EQUILIBRIUM_KEYS", "FilmForces"]

#: The keys of ``sqfilm equilibrium --json`` (the result fields, then the solver status).
EQUILIBRIUM_KEYS = (
    "area",
    "dp",
    "Fn",
    "Fp",
    "taun",
    "taup",
    "volume_lower",
    "contact_length",
    "n_vertices",
    "n_faces",
    "iterations",
    "seconds",
    "attached",
    "converged",
    "reason",
)


def _readonly(array: Any, dtype: Any, shape_name: str, name: str, ncols: int | None = None) -> np.ndarray:
    a = np.ascontiguousarray(array, dtype=dtype)
    if ncols is None:
        ok = a.shape == (3,)
    else:
        ok = a.ndim == 2 and a.shape[1] == ncols
    if not ok:
        raise ValueError(f"{name} must have shape {shape_name}, got {a.shape}")
    view = a.view()
    view.flags.writeable = False
    return view


def _plain_float(value: float) -> float | None:
    """A JSON-safe float: non-finite values become ``None`` (JSON has no NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass(frozen=True, eq=False)
class FilmForces:
    """What the film and the bubbles exert on the object (docs/model.md, "Forces and torques").

    ``Fn``/``taun``: network force and torque (the contact line's pull); ``Fp``/``taup``: pressure
    force and torque; (3,) float64, world frame, torques about the object's centre; forces in units
    of γ r_s, torques of γ r_s². ``dp`` = p_lower − p_upper in units of γ / r_s;
    ``contact_length`` in r_s (0 when the film is free).

    Parameters
    ----------
    Fn, Fp : ndarray, shape (3,)
        Network and pressure force [gamma r_s].
    taun, taup : ndarray, shape (3,)
        Network and pressure torque about the centre [gamma r_s^2].
    dp : float
        ``p_lower - p_upper`` [gamma/r_s].
    contact_length : float
        Length of the contact line [r_s].
    """

    Fn: np.ndarray
    Fp: np.ndarray
    taun: np.ndarray
    taup: np.ndarray
    dp: float
    contact_length: float

    def __post_init__(self) -> None:
        for name in ("Fn", "Fp", "taun", "taup"):
            object.__setattr__(self, name, _readonly(getattr(self, name), np.float64, "(3,)", name))
        object.__setattr__(self, "dp", float(self.dp))
        object.__setattr__(self, "contact_length", float(self.contact_length))

    @property
    def force(self) -> np.ndarray:
        """Fn + Fp: the film's force on the object (without the weight)."""
        return self.Fn + self.Fp

    @property
    def torque(self) -> np.ndarray:
        """taun + taup: the film's torque on the object about its centre."""
        return self.taun + self.taup


@dataclass(frozen=True, eq=False)
class EquilibriumResult:
    """The equilibrated film for one fixed pose of the object.

    Units as in :class:`FilmForces`: ``area`` in r_s², ``dp`` in γ / r_s, forces in γ r_s,
    torques in γ r_s². Vectors are (3,) float64 in world coordinates; ``vertices`` is (N, 3) float64 and
    ``faces`` (M, 3) int64 (indices into ``vertices``). Arrays are read-only views.
    ``Fn``/``taun`` are the network force/torque, ``Fp``/``taup`` the pressure force/torque
    (what the film and bubbles exert on the object; torques about the object's centre).

    Parameters
    ----------
    area : float
        Film area [r_s^2].
    dp : float
        ``p_lower - p_upper`` [gamma/r_s].
    Fn, Fp : ndarray, shape (3,)
        Network and pressure force [gamma r_s].
    taun, taup : ndarray, shape (3,)
        Network and pressure torque about the centre [gamma r_s^2].
    volume_lower : float
        Gas volume of the lower bubble [r_s^3].
    contact_length : float
        Length of the contact line [r_s] (0 for a free film).
    n_vertices, n_faces : int
        Size of the film mesh.
    iterations : int
        Solver iterations.
    seconds : float
        Wall time of the solve [s].
    attached : bool
        Whether the film is attached to the object.
    converged : bool
        Whether the solver met its tolerances.
    reason : str
        Why it stopped, in words.
    vertices : ndarray, shape (N, 3)
        The film's vertices [r_s].
    faces : ndarray of int64, shape (M, 3)
        Its triangles.
    """

    area: float
    dp: float
    Fn: np.ndarray
    Fp: np.ndarray
    taun: np.ndarray
    taup: np.ndarray
    volume_lower: float
    contact_length: float
    n_vertices: int
    n_faces: int
    iterations: int
    seconds: float
    attached: bool
    converged: bool
    reason: str
    vertices: np.ndarray
    faces: np.ndarray

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        for name in ("Fn", "Fp", "taun", "taup"):
            put(name, _readonly(getattr(self, name), np.float64, "(3,)", name))
        put("vertices", _readonly(self.vertices, np.float64, "(N, 3)", "vertices", 3))
        put("faces", _readonly(self.faces, np.int64, "(M, 3)", "faces", 3))
        for name in ("area", "dp", "volume_lower", "contact_length", "seconds"):
            put(name, float(getattr(self, name)))
        for name in ("n_vertices", "n_faces", "iterations"):
            put(name, int(getattr(self, name)))
        put("attached", bool(self.attached))
        put("converged", bool(self.converged))
        put("reason", str(self.reason))

    def to_json_dict(self, include_mesh: bool = False) -> dict:
        """Plain Python types for ``json.dumps``: the keys of :data:`EQUILIBRIUM_KEYS`, vectors
        as lists, non-finite floats as ``None``; with ``include_mesh`` also ``vertices`` and
        ``faces`` as nested lists.

        Parameters
        ----------
        include_mesh : bool, optional
            Whether to include ``vertices`` and ``faces``.

        Returns
        -------
        dict
            JSON-ready values.
        """
        out: dict = {}
        for name in EQUILIBRIUM_KEYS:
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                out[name] = [_plain_float(v) for v in value]
            elif isinstance(value, float):
                out[name] = _plain_float(value)
            else:
                out[name] = value
        if include_mesh:
            out["vertices"] = self.vertices.tolist()
            out["faces"] = self.faces.tolist()
        return out
