"""The object against the tube: frictionless unilateral contact with the wall and the base.

The paper's fall has no contact model; ours (docs/model.md, "Contact with the tube") is this. The
object may not come closer than ``d_c`` to the wall or the base (the separation at which it meets
the film). A step of the fall moves the object by ``ε Φ``, ``Φ = (F, τ)`` its force and torque
(the generalised force; the fall's mobility is ε for translation and rotation alike). A step that
would bring it closer is replaced by ``ε (Φ + Σ_i λ_i J_i)``: each contact point i adds a normal
reaction ``λ_i ≥ 0`` along

    J_i = (−ν_i, −(p_i − c) × ν_i),

the generalised force of a unit push on the object at the point p_i, against ν_i, the unit normal
of the tube there pointing out of the tube (the wall's radial direction at p_i, or −e_z at the
base). ``J_i`` is also the gradient of the point's gap with respect to the pose, so the reactions
are the multipliers of the constraints ``gap_i ≥ d_c``: each point either pushes (λ_i > 0) and
stays at the gap d_c, or does not (λ_i = 0). They remove the part of the step that goes into the
tube (the inward-normal translation and the rotation that would press the object in) and leave the
sliding along it; being multipliers of one-sided constraints they are ≥ 0 by construction.

The contact points are points of the object (fixed in it while it steps): where it is closest to
the wall (each local closest point: a flat cube leans on the round wall with two corners) or to
the base, and the support points of directions up to 0.1 rad off the tube's normal there, which on
a face of a cube lie near its edges and corners, so that a face pressed on the tube is held at its
edges rather than at one point that jumps across it as the face tilts. The reaction is the
smallest (in the fall's metric: the end pose nearest the free step's) that keeps every contact
point at least d_c from the tube after the step, found by sequential quadratic programming (each
round a least-distance problem of the gaps linearised at the current end pose, solved as a
non-negative least-squares problem); its split into the λ_i ≥ 0 of the points that end at d_c is
another non-negative least-squares problem. If some other part of the object still comes closer
than d_c (the core's own gap functions decide), its closest points join the contact points and the
step is solved again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, List, Tuple

import numpy as np

from ..core.native import native
from ..core.shape import superellipsoid_support

__all__ = ["Body", "ContactOptions", "ContactStep", "TubeContact", "support_point", "wall_contact", "wall_contacts",
           "base_contact", "constrained_step", "CONTACT_KINDS"]

#: The two contacts, in the order of :attr:`ContactStep.reactions`.
CONTACT_KINDS = ("wall", "base")


@dataclass(frozen=True)
class ContactOptions:
    """How a step is held off the tube.

    Parameters
    ----------
    gap : float
        The smallest distance kept (d_c) [r_s].
    tol : float, optional
        The gaps of the contacts reach ``gap`` to within this (the target is ``gap + tol``, so
        the object is never closer than ``gap``) [r_s].
    max_iterations : int, optional
        Rounds of contact points (each a new set of points and reactions).
    """

    gap: float
    tol: float = 1e-12
    max_iterations: int = 50


@dataclass(frozen=True)
class TubeContact:
    """Where the object is (locally) closest to the wall or the base.

    Parameters
    ----------
    kind : str
        ``"wall"`` or ``"base"``.
    gap : float
        The gap there [r_s].
    point : ndarray, shape (3,)
        The object's closest point [r_s].
    normal : ndarray, shape (3,)
        The tube's unit normal there, pointing out of the tube.
    azimuth : float, optional
        For the wall, the azimuth of the point's direction of reach (a local maximum of the
        object's distance from the axis) [rad].
    """

    kind: str
    gap: float
    point: np.ndarray
    normal: np.ndarray
    azimuth: float = float("nan")

    def jacobian(self, centre) -> np.ndarray:
        """The gradient of the gap with respect to (centre, rotation angles), which is also the
        generalised force (force, torque about the centre) of a unit push at the point.

        Parameters
        ----------
        centre : array_like, shape (3,)
            The object's centre [r_s].

        Returns
        -------
        ndarray, shape (6,)
            (force, torque).
        """
        arm = self.point - np.asarray(centre, float)
        return -np.concatenate([self.normal, np.cross(arm, self.normal)])


@dataclass(frozen=True)
class ContactStep:
    """The tube's reaction during one step.

    Parameters
    ----------
    force : ndarray, shape (3,)
        The tube's force on the object [gamma r_s].
    torque : ndarray, shape (3,)
        Its torque about the centre [gamma r_s^2].
    wall : float, optional
        The wall's normal reaction, summed over its contact points (≥ 0; 0 when the step is
        free) [gamma r_s].
    base : float, optional
        The base's normal reaction (≥ 0) [gamma r_s].
    points : int, optional
        How many contact points pushed.
    iterations : int, optional
        Rounds of contact points used.
    """

    force: np.ndarray
    torque: np.ndarray
    wall: float = 0.0
    base: float = 0.0
    points: int = 0
    iterations: int = 0

    @property
    def reactions(self) -> Dict[str, float]:
        """The normal reactions by part of the tube, ``{"wall": ..., "base": ...}``."""
        return {"wall": self.wall, "base": self.base}


@dataclass(frozen=True)
class Body:
    """The object's shape in its body frame, as the contact needs it: Barr's super-ellipsoid
    ``(|x/a|^lam_h + |y/b|^lam_h)^(lam_v/lam_h) + |z/c|^lam_v = 1`` (the paper's object:
    ``a = b = c = r_s``, ``lam_h = lam_v = lam``).

    Parameters
    ----------
    axes : tuple of float
        The semi-axes ``(a, b, c)`` [r_s].
    lam_h, lam_v : float
        The horizontal and vertical exponents (≥ 2).
    lam : int, optional
        The paper's exponent when the object is the paper's (0 otherwise): its core object is then
        built by the paper's constructor, as everywhere else.
    """

    axes: Tuple[float, float, float]
    lam_h: float
    lam_v: float
    lam: int = 0

    @classmethod
    def paper(cls, lam: int, r_s: float) -> "Body":
        """The paper's super-quadric of exponent ``lam`` and size ``r_s``.

        Parameters
        ----------
        lam : int
            The shape exponent.
        r_s : float
            The size [r_s].

        Returns
        -------
        Body
            The shape.
        """
        return cls((float(r_s),) * 3, float(lam), float(lam), int(lam))

    @classmethod
    def of(cls, cfg) -> "Body":
        """The object of a :class:`~sqfilm.core.config.Config`.

        Parameters
        ----------
        cfg : Config
            The run's parameters.

        Returns
        -------
        Body
            Its object's shape.
        """
        if cfg.paper_object:
            return cls.paper(cfg.lam, cfg.r_s)
        axes, lam_h, lam_v = cfg.shape
        return cls(tuple(float(a) for a in axes), float(lam_h), float(lam_v))

    @property
    def size(self) -> float:
        """The largest semi-axis (a bound on how far a turn of the object moves its surface per
        radian, up to the factor of the reach) [r_s]."""
        return max(self.axes)

    def core(self, c, R):
        """The core's object at a pose.

        Parameters
        ----------
        c : array_like, shape (3,)
            The centre [r_s].
        R : array_like, shape (3, 3)
            The orientation.

        Returns
        -------
        sqfilm._core.SuperQuadric
            The object.
        """
        c, R = np.asarray(c, float), np.asarray(R, float)
        if self.lam:
            return native().SuperQuadric(self.lam, self.axes[0], c, R)
        return native().SuperQuadric(np.asarray(self.axes, float), self.lam_h, self.lam_v, c, R)

    def support(self, W) -> np.ndarray:
        """The support function ``max over the object of w·p`` for each column w of the body-frame
        directions ``W`` (3, n): by Hölder level by level, the nested dual norm
        ``||( ||(a w1, b w2)||_eh, c |w3| )||_ev`` with ``e = lam/(lam − 1)``.

        Parameters
        ----------
        W : array_like, shape (3, n)
            Directions in the body frame.

        Returns
        -------
        ndarray, shape (n,)
            The support values [r_s].
        """
        W = np.abs(np.asarray(W, float))
        if self.lam:
            q = self.lam_h / (self.lam_h - 1.0)
            return self.axes[0] * np.sum(W**q, axis=0) ** (1.0 / q)
        return superellipsoid_support(self.axes, self.lam_h, self.lam_v, W.T)

    def support_point(self, R, v) -> Tuple[float, np.ndarray]:
        """``(h, p)``: the support function ``h(v) = max over the object of v·(x − c)`` and the
        offset ``p = x − c`` of the point where it is reached, the object turned by ``R``: ``p =
        R ∇h(Rᵀv)``, the gradient of the nested dual norm (for v along a body axis the centre of
        the face, as it should be for a face pressed flat on the base).

        Parameters
        ----------
        R : array_like, shape (3, 3)
            The orientation.
        v : array_like, shape (3,)
            The direction.

        Returns
        -------
        h : float
            The support function [r_s].
        p : ndarray, shape (3,)
            The offset of the supporting point from the centre [r_s].
        """
        R = np.asarray(R, float)
        w = R.T @ np.asarray(v, float)
        m = float(np.abs(w).max())
        if m == 0.0:
            return 0.0, np.zeros(3)
        a, b, c = self.axes
        eh, ev = self.lam_h / (self.lam_h - 1.0), self.lam_v / (self.lam_v - 1.0)
        u = np.abs(w) / m  # scaled to 1 so that the powers neither overflow nor underflow
        if self.lam:
            norm = float(np.sum(u**eh) ** (1.0 / eh))
            p_body = a * np.sign(w) * (u / norm) ** (eh - 1.0)
            return a * m * norm, R @ p_body
        s1, s2, s3 = a * u[0], b * u[1], c * u[2]
        H = float((s1**eh + s2**eh) ** (1.0 / eh))
        S = float((H**ev + s3**ev) ** (1.0 / ev))
        dH = (H / S) ** (ev - 1.0)  # dS/dH
        p_body = np.sign(w) * np.array([a * (s1 / H) ** (eh - 1.0) * dH if H > 0.0 else 0.0,
                                        b * (s2 / H) ** (eh - 1.0) * dH if H > 0.0 else 0.0,
                                        c * (s3 / S) ** (ev - 1.0)])
        return m * S, R @ p_body


def support_point(body: Body, R, v) -> Tuple[float, np.ndarray]:
    """:meth:`Body.support_point` of ``body``.

    Parameters
    ----------
    body : Body
        The object's shape.
    R : array_like, shape (3, 3)
        Its orientation.
    v : array_like, shape (3,)
        The direction.

    Returns
    -------
    h : float
        The support function [r_s].
    p : ndarray, shape (3,)
        The offset of the supporting point from the centre [r_s].
    """
    return body.support_point(R, v)


#: Azimuths of the scan for the object's directions of furthest reach from the axis.
_SCAN = 720
_CELL = 2 * np.pi / _SCAN


def _reach(body: Body, c, R, azimuths) -> np.ndarray:
    """The object's reach from the axis along each horizontal direction: c·u + h(u)."""
    a = np.asarray(azimuths, float)
    W = np.asarray(R, float).T @ np.stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    return c[0] * np.cos(a) + c[1] * np.sin(a) + body.support(W)


def _refine(body: Body, c, R, a: float, b: float) -> Tuple[float, float]:
    """(azimuth, reach) of the largest reach in [a, b]: a grid of 33 azimuths, zoomed in four times
    on its best point (the maximum is quadratic, so the reach is exact to round-off once the
    azimuth is within 1e-8)."""
    for _ in range(4):
        grid = np.linspace(a, b, 33)
        values = _reach(body, c, R, grid)
        i = int(np.argmax(values))
        step = grid[1] - grid[0]
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, 32)]
        if i in (0, 32):  # at the window's edge: keep its width so the caller can move on
            a, b = grid[i] - step, grid[i] + step
    grid = np.linspace(a, b, 33)
    values = _reach(body, c, R, grid)
    i = int(np.argmax(values))
    return float(grid[i]), float(values[i])


def _wall_point(body: Body, r_c: float, c, R, azimuth: float, gap: float) -> TubeContact:
    u = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    _, p = support_point(body, R, u)
    x = np.asarray(c, float) + p
    radial = np.array([x[0], x[1], 0.0])
    return TubeContact("wall", float(gap), x, radial / np.linalg.norm(radial), float(azimuth))


def wall_contacts(body: Body, r_c: float, c, R, within: float = 0.0) -> List[TubeContact]:
    """The object's points of locally closest approach to the wall whose gap is within ``within``
    of the smallest, the closest first. A body may touch a round wall at more than one point (a
    flat cube leaning on it with two corners of a face); each is a contact of its own.

    Parameters
    ----------
    body : Body
        The object's shape.
    r_c : float
        The tube's radius [r_s].
    c : array_like, shape (3,)
        The object's centre [r_s].
    R : array_like, shape (3, 3)
        Its orientation.
    within : float, optional
        How much larger than the smallest a gap may be [r_s].

    Returns
    -------
    list of TubeContact
        The points, the closest first.
    """
    c = np.asarray(c, float)
    azimuths = np.arange(_SCAN) * _CELL
    values = _reach(body, c, R, azimuths)
    peaks = np.flatnonzero((values >= np.roll(values, 1)) & (values >= np.roll(values, -1)))
    found = []
    for i in peaks:
        if values[i] < values.max() - within - 1e-3 * body.size:
            continue
        a, v = _refine(body, c, R, azimuths[i] - _CELL, azimuths[i] + _CELL)
        if all(abs(np.angle(np.exp(1j * (a - b)))) > 2 * _CELL for b, _ in found):
            found.append((a, v))
    top = max(v for _, v in found)
    found = sorted(((a, v) for a, v in found if v >= top - within), key=lambda av: -av[1])
    return [_wall_point(body, r_c, c, R, a, r_c - v) for a, v in found]


def wall_contact(body: Body, r_c: float, c, R) -> TubeContact:
    """The object's closest approach to the wall: gap ``r_c − max radius``, the closest point and
    the wall's outward (radial) normal there.

    Parameters
    ----------
    body : Body
        The object's shape.
    r_c : float
        The tube's radius [r_s].
    c : array_like, shape (3,)
        The object's centre [r_s].
    R : array_like, shape (3, 3)
        Its orientation.

    Returns
    -------
    TubeContact
        The closest point.
    """
    return wall_contacts(body, r_c, c, R)[0]


def base_contact(body: Body, c, R) -> TubeContact:
    """The object's closest approach to the base z = 0: gap ``z_min``, the lowest point, normal −e_z.

    Parameters
    ----------
    body : Body
        The object's shape.
    c : array_like, shape (3,)
        The object's centre [r_s].
    R : array_like, shape (3, 3)
        Its orientation.

    Returns
    -------
    TubeContact
        The lowest point.
    """
    c = np.asarray(c, float)
    down = np.array([0.0, 0.0, -1.0])
    gap = body.core(c, R).z_min()
    _, p = support_point(body, R, down)
    return TubeContact("base", float(gap), c + p, down)


def _gaps(body: Body, r_c, c, R) -> np.ndarray:
    """(wall, base) gaps of the object, the core's values."""
    obj = body.core(c, R)
    return np.array([r_c - obj.max_radius(), obj.z_min()])


#: A shortfall of the gap below d_c this small (relative to d_c) that new contact points do not
#: halve is closed by raising the points' target.
_ROUND_OFF = 1e-9


#: The unit (rad) of how far off the tube's normal the directions of the extra contact points of a
#: face are; the furthest are 2 FACE_SPREAD off.
FACE_SPREAD = 0.05


#: The tilts (in units of FACE_SPREAD) of those directions towards each of the normal's tangents.
_TILTS = (-2.0, -1.0, -0.4, 0.0, 0.4, 1.0, 2.0)


def _around(normal) -> List[np.ndarray]:
    """Unit directions around ``normal``: tilted towards its two tangents by the angles _TILTS x
    FACE_SPREAD (a grid of 7 x 7, the normal itself at its centre)."""
    normal = np.asarray(normal, float)
    t1 = np.cross(normal, [0.0, 0.0, 1.0] if abs(normal[2]) < 0.9 else [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    out = []
    for a in _TILTS:
        for b in _TILTS:
            d = normal + np.tan(a * FACE_SPREAD) * t1 + np.tan(b * FACE_SPREAD) * t2
            out.append(d / np.linalg.norm(d))
    return out


@dataclass(frozen=True)
class _Point:
    """A contact point fixed in the object: its body coordinates and which part of the tube."""

    kind: str
    body: np.ndarray

    def world(self, c, R) -> np.ndarray:
        return np.asarray(c, float) + np.asarray(R, float) @ self.body

    def normal(self, x) -> np.ndarray:
        if self.kind == "base":
            return np.array([0.0, 0.0, -1.0])
        radial = np.array([x[0], x[1], 0.0])
        return radial / np.linalg.norm(radial)

    def gap(self, r_c: float, c, R) -> float:
        x = self.world(c, R)
        return float(x[2]) if self.kind == "base" else float(r_c - np.hypot(x[0], x[1]))

    def jacobian(self, c, R) -> np.ndarray:
        x = self.world(c, R)
        return TubeContact(self.kind, 0.0, x, self.normal(x)).jacobian(c)


def _candidates(kind: str, body: Body, r_c: float, c, R, within: float) -> List[_Point]:
    """The contact points of the object with the wall or the base at the pose (c, R): its closest
    point(s) and the support points of directions up to 2 FACE_SPREAD off the tube's normal there."""
    R = np.asarray(R, float)
    if kind == "wall":
        closest = wall_contacts(body, r_c, c, R, within=within)
    else:
        closest = [base_contact(body, c, R)]
    points = []
    for ct in closest:
        direction = ct.normal if kind == "base" else np.array([np.cos(ct.azimuth), np.sin(ct.azimuth), 0.0])
        for d in _around(direction):
            _, p = support_point(body, R, d)
            points.append(_Point(kind, R.T @ p))
    return points


def constrained_step(body: Body, r_c: float, centre, R, force, torque, eps: float,
                     pose_after: Callable, options: ContactOptions) -> ContactStep:
    """The tube's reaction during the step from (``centre``, ``R``) under ``force`` and ``torque``
    (the module docstring has the model).

    ``pose_after(force, torque)`` is the fall's step, returning the next ``(centre, R)``; the step
    with the returned reaction added, ``pose_after(force + r.force, torque + r.torque)``, leaves
    both gaps (the core's) ≥ ``options.gap``, and every contact point that pushes at
    ``options.gap + options.tol`` to within ``options.tol``. A free step (both gaps ≥
    ``options.gap`` after it) returns zero reaction exactly.

    Parameters
    ----------
    body : Body
        The object's shape.
    r_c : float
        The tube's radius [r_s].
    centre : array_like, shape (3,)
        The object's centre at the start of the step [r_s].
    R : array_like, shape (3, 3)
        Its orientation there.
    force : array_like, shape (3,)
        The force on the object, its weight included [gamma r_s].
    torque : array_like, shape (3,)
        The torque about its centre [gamma r_s^2].
    eps : float
        The fall's step factor (its mobility).
    pose_after : callable
        ``pose_after(force, torque) -> (centre, R)``, the fall's step.
    options : ContactOptions
        The gap kept and the tolerances.

    Returns
    -------
    ContactStep
        The reaction.

    Raises
    ------
    RuntimeError
        If no reaction keeps the object d_c from the tube within ``options.max_iterations``.
    """
    force = np.asarray(force, float)
    torque = np.asarray(torque, float)
    centre = np.asarray(centre, float)
    R = np.asarray(R, float)
    target = options.gap + options.tol
    g = _gaps(body, r_c, *pose_after(force, torque))
    if np.all(g >= options.gap):
        return ContactStep(np.zeros(3), np.zeros(3))
    # every part of the object the step can move into the layer d_c: a step moves a point by at
    # most eps (|F| + |tau| reach); three times that covers the reactions' own moves
    travel = 3.0 * eps * (np.linalg.norm(force) + np.linalg.norm(torque) * body.size * np.sqrt(3.0))
    now = _gaps(body, r_c, centre, R)
    points: List[_Point] = []
    c_free, R_free = pose_after(force, torque)
    for k, kind in enumerate(CONTACT_KINDS):
        if g[k] < options.gap or now[k] < options.gap + travel:
            points += _candidates(kind, body, r_c, centre, R, within=options.gap + travel)
            # and where the free step would put the object closest: the reaction moves it little
            # from there, so its closest point after the step is near
            points += [_Point(kind, R_free.T @ (ct.point - c_free)) for ct in
                       (wall_contacts(body, r_c, c_free, R_free, within=travel) if kind == "wall"
                        else [base_contact(body, c_free, R_free)])]
    last_short = np.inf
    for it in range(1, options.max_iterations + 1):
        Q = _projection(points, r_c, force, torque, pose_after, target, eps)
        c1, R1 = pose_after(force + Q[:3], torque + Q[3:])
        g = _gaps(body, r_c, c1, R1)
        if np.all(g >= options.gap):
            sizes, pushing = _reactions(points, r_c, c1, R1, Q, target, options)
            wall = float(sum(s for s, p in zip(sizes, points) if p.kind == "wall"))
            base = float(sum(s for s, p in zip(sizes, points) if p.kind == "base"))
            return ContactStep(Q[:3].copy(), Q[3:].copy(), wall=wall, base=base, points=int(pushing.sum()),
                               iterations=it)
        # another part of the object reaches into the layer: its closest points after the step,
        # and those around them, join the points
        short = options.gap - float(g.min())
        if short <= _ROUND_OFF * options.gap and short > 0.5 * last_short:
            # new points no longer help: they are held at the target but the surface between
            # them bulges past it by round-off (a flat face): hold them that much further out
            target += 2.0 * short
        last_short = short
        for k, kind in enumerate(CONTACT_KINDS):
            if g[k] < options.gap:
                points += _candidates(kind, body, r_c, c1, R1, within=0.0)
    raise RuntimeError(f"the step cannot be held off the tube: gaps {g[0]:.3e} (wall), {g[1]:.3e} (base) after "
                       f"{options.max_iterations} rounds of contact points (d_c = {options.gap:g})")


def _point_gaps(points: List[_Point], r_c: float, c, R) -> np.ndarray:
    """The gaps of the contact points at the pose (c, R), all at once."""
    body = np.stack([p.body for p in points])
    x = np.asarray(c, float) + body @ np.asarray(R, float).T
    wall = np.array([p.kind == "wall" for p in points])
    return np.where(wall, r_c - np.hypot(x[:, 0], x[:, 1]), x[:, 2])


def _pushes(points: List[_Point], c, R) -> np.ndarray:
    """(n, 6): the generalised force of a unit push at each contact point at the pose (c, R), which
    is also the gradient of its gap with respect to (centre, rotation angles)."""
    c = np.asarray(c, float)
    body = np.stack([p.body for p in points])
    x = c + body @ np.asarray(R, float).T
    wall = np.array([p.kind == "wall" for p in points])
    radial = np.stack([x[:, 0], x[:, 1], np.zeros(len(x))], axis=1)
    radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-300)
    normal = np.where(wall[:, None], radial, np.array([0.0, 0.0, -1.0]))
    return -np.concatenate([normal, np.cross(x - c, normal)], axis=1)


def _least_distance(G: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The shortest x with G x ≥ h (least-distance programming by non-negative least squares,
    Lawson and Hanson): the multipliers u ≥ 0 minimise |E u − f| with E = [Gᵀ; hᵀ], f = e_last,
    and x = −r[:-1] / r[-1] for the residual r."""
    from scipy.optimize import nnls

    n = G.shape[1]
    E = np.vstack([G.T, h[None, :]])
    f = np.zeros(n + 1)
    f[-1] = 1.0
    u = nnls(E, f, maxiter=50 * E.shape[1])[0]
    r = E @ u - f
    if abs(r[-1]) < 1e-300:
        raise RuntimeError("the contact constraints of the step cannot all be met")
    return -r[:-1] / r[-1]


def _projection(points: List[_Point], r_c: float, force, torque, pose_after: Callable, target: float,
                eps: float) -> np.ndarray:
    """The smallest generalised reaction Q (|Q|: the end pose nearest the free step's in the fall's
    metric) that keeps every contact point at least ``target`` from the tube after the step
    ``pose_after(force + Q[:3], torque + Q[3:])``: sequential quadratic programming, each step the
    least-distance problem of the gaps linearised at the current end pose (their gradient there
    is eps times each point's push)."""
    Q = np.zeros(6)
    for _ in range(50):
        c1, R1 = pose_after(force + Q[:3], torque + Q[3:])
        g = _point_gaps(points, r_c, c1, R1) - target
        A = eps * _pushes(points, c1, R1)
        new = _least_distance(A, A @ Q - g)
        done = np.linalg.norm(new - Q) <= 1e-12 * max(1.0, np.linalg.norm(Q))
        Q = new
        if done:
            break
    return Q


def _reactions(points: List[_Point], r_c: float, c1, R1, Q, target: float, options: ContactOptions):
    """The normal reactions λ ≥ 0 of the contact points that make up the reaction Q: Q = Σ λ_i J_i
    over the points at the gap after the step (``target`` within ``options.tol``, their pushes J_i
    at the end pose), by non-negative least squares. Returns (λ, pushing)."""
    from scipy.optimize import nnls

    gaps = _point_gaps(points, r_c, c1, R1)
    touching = np.flatnonzero(gaps <= target + 1e3 * options.tol)
    sizes = np.zeros(len(points))
    if len(touching):
        J = _pushes([points[k] for k in touching], c1, R1)
        sizes[touching] = nnls(J.T, Q)[0]
    return sizes, sizes > 0.0
