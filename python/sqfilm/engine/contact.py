"""The object against the tube: frictionless unilateral contact with the wall and the base.

The paper's fall has no contact model; ours (docs/model.md, "Contact with the tube") is this. The
object may not come closer than ``d_c`` to the wall or the base (the separation at which it meets
the film). A step of the fall moves the object by ``ε Φ``, ``Φ = (F, τ)`` its force and torque
(the generalised force; the fall's mobility is ε for translation and rotation alike). A step that
would bring it closer is replaced by ``ε (Φ + Σ_i λ_i J_i)``: each contact i (wall, base) adds a
normal reaction ``λ_i ≥ 0`` along

    J_i = (−ν_i, −(p_i − c) × ν_i),

the generalised force of a unit push on the object at its closest point p_i, against ν_i, the
unit normal of the tube there pointing out of the tube (the wall's radial direction at p_i, or
−e_z at the base). ``J_i`` is also the gradient of the gap g_i with respect to the pose, so the
reactions are the multipliers of the constraints ``g_i ≥ d_c`` (complementarity: λ_i > 0 only
where the object stays at the gap d_c); they remove the part of the step that goes into the tube
(inward-normal translation and the rotation about the contact point that would push the object
in) and leave the sliding along it. The reaction is computed from the removed part of the step:
with ``M_ij = ε J_i·J_j``, ``λ`` solves ``M λ = d_c − g(after the free step)`` on the active
contacts, which is ≥ 0 by construction (negative multipliers drop their contact). The gaps are
nonlinear in the pose (the wall is round, the step turns the object), so the contact points,
normals and λ are updated at the end pose until the gaps equal d_c to :attr:`ContactOptions.tol`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, List, Tuple

import numpy as np

from ..core.native import native

__all__ = ["ContactOptions", "ContactStep", "TubeContact", "support_point", "wall_contact", "wall_contacts",
           "base_contact", "constrained_step", "CONTACT_KINDS"]

#: The two contacts, in the order of :attr:`ContactStep.reactions`.
CONTACT_KINDS = ("wall", "base")


@dataclass(frozen=True)
class ContactOptions:
    """How a step is held off the tube.

    ``gap``: the smallest distance kept (d_c); ``tol``: the gaps of the contacts reach
    ``gap`` to within this (the target is ``gap + tol``, so the object is never closer than
    ``gap``); ``max_iterations``: updates of the contact points and reactions.
    """

    gap: float
    tol: float = 1e-12
    max_iterations: int = 50


@dataclass(frozen=True)
class TubeContact:
    """Where the object is (locally) closest to the wall or the base: the gap, the object's closest
    point and the tube's unit normal there, pointing out of the tube; for the wall also the azimuth
    of the point's direction of reach (a local maximum of the object's distance from the axis)."""

    kind: str
    gap: float
    point: np.ndarray
    normal: np.ndarray
    azimuth: float = float("nan")

    def jacobian(self, centre) -> np.ndarray:
        """(6,): the gradient of the gap with respect to (centre, rotation angles), which is also
        the generalised force (force, torque about the centre) of a unit push at the point."""
        arm = self.point - np.asarray(centre, float)
        return -np.concatenate([self.normal, np.cross(arm, self.normal)])


@dataclass(frozen=True)
class ContactStep:
    """The tube's reaction during one step: ``force`` and ``torque`` (about the centre) on the
    object, and the normal reactions ``wall`` (summed over the wall's contact points) and ``base``
    (≥ 0; 0 when the step is free), in units of force (γ r_s) and torque (γ r_s²);
    ``points``: how many contact points pushed."""

    force: np.ndarray
    torque: np.ndarray
    wall: float = 0.0
    base: float = 0.0
    points: int = 0
    iterations: int = 0

    @property
    def reactions(self) -> Dict[str, float]:
        return {"wall": self.wall, "base": self.base}


def support_point(lam: int, r_s: float, R, v) -> Tuple[float, np.ndarray]:
    """``(h, p)``: the support function ``h(v) = max over the object of v·(x − c)`` and the
    offset ``p = x − c`` of the point where it is reached, for the super-quadric of exponent
    ``lam`` and size ``r_s`` turned by ``R`` (Hölder: ``h = r_s ‖Rᵀv‖_q``, q = λ/(λ − 1), reached
    at ``R ∇‖w‖_q``; for v along a body axis that is the centre of the face, as it should be for
    a face pressed flat on the base)."""
    R = np.asarray(R, float)
    w = R.T @ np.asarray(v, float)
    q = lam / (lam - 1.0)
    m = float(np.abs(w).max())
    if m == 0.0:
        return 0.0, np.zeros(3)
    u = np.abs(w) / m
    norm = float(np.sum(u**q) ** (1.0 / q))
    p_body = r_s * np.sign(w) * (u / norm) ** (q - 1.0)
    return r_s * m * norm, R @ p_body


#: Azimuths of the scan for the object's directions of furthest reach from the axis.
_SCAN = 720
_CELL = 2 * np.pi / _SCAN


def _reach(lam: int, r_s: float, c, R, azimuths) -> np.ndarray:
    """The object's reach from the axis along each horizontal direction: c·u + h(u)."""
    a = np.asarray(azimuths, float)
    W = np.asarray(R, float).T @ np.stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    q = lam / (lam - 1.0)
    return c[0] * np.cos(a) + c[1] * np.sin(a) + r_s * np.sum(np.abs(W) ** q, axis=0) ** (1.0 / q)


def _refine(lam: int, r_s: float, c, R, a: float, b: float) -> Tuple[float, float]:
    """(azimuth, reach) of the largest reach in [a, b]: a grid of 33 azimuths, zoomed in four times
    on its best point (the maximum is quadratic, so the reach is exact to round-off once the
    azimuth is within 1e-8)."""
    for _ in range(4):
        grid = np.linspace(a, b, 33)
        values = _reach(lam, r_s, c, R, grid)
        i = int(np.argmax(values))
        step = grid[1] - grid[0]
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, 32)]
        if i in (0, 32):  # at the window's edge: keep its width so the caller can move on
            a, b = grid[i] - step, grid[i] + step
    grid = np.linspace(a, b, 33)
    values = _reach(lam, r_s, c, R, grid)
    i = int(np.argmax(values))
    return float(grid[i]), float(values[i])


def _wall_point(lam: int, r_s: float, r_c: float, c, R, azimuth: float, gap: float) -> TubeContact:
    u = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    _, p = support_point(lam, r_s, R, u)
    x = np.asarray(c, float) + p
    radial = np.array([x[0], x[1], 0.0])
    return TubeContact("wall", float(gap), x, radial / np.linalg.norm(radial), float(azimuth))


def wall_contacts(lam: int, r_s: float, r_c: float, c, R, within: float = 0.0) -> List[TubeContact]:
    """The object's points of locally closest approach to the wall whose gap is within ``within``
    of the smallest, the closest first. A body may touch a round wall at more than one point (a
    flat cube leaning on it with two corners of a face); each is a contact of its own."""
    c = np.asarray(c, float)
    azimuths = np.arange(_SCAN) * _CELL
    values = _reach(lam, r_s, c, R, azimuths)
    peaks = np.flatnonzero((values >= np.roll(values, 1)) & (values >= np.roll(values, -1)))
    found = []
    for i in peaks:
        if values[i] < values.max() - within - 1e-3 * r_s:
            continue
        a, v = _refine(lam, r_s, c, R, azimuths[i] - _CELL, azimuths[i] + _CELL)
        if all(abs(np.angle(np.exp(1j * (a - b)))) > 2 * _CELL for b, _ in found):
            found.append((a, v))
    top = max(v for _, v in found)
    found = sorted(((a, v) for a, v in found if v >= top - within), key=lambda av: -av[1])
    return [_wall_point(lam, r_s, r_c, c, R, a, r_c - v) for a, v in found]


def wall_contact(lam: int, r_s: float, r_c: float, c, R) -> TubeContact:
    """The object's closest approach to the wall: gap ``r_c − max radius``, the closest point and
    the wall's outward (radial) normal there."""
    return wall_contacts(lam, r_s, r_c, c, R)[0]


def _wall_gap_near(lam: int, r_s: float, r_c: float, c, R, azimuth: float) -> float:
    """The gap to the wall of the object's locally closest point near ``azimuth`` (the local
    maximum of the reach found by climbing from there, a scan cell at a time)."""
    c = np.asarray(c, float)
    a = azimuth
    for _ in range(_SCAN):
        best, value = _refine(lam, r_s, c, R, a - _CELL, a + _CELL)
        if abs(best - a) < 0.99 * _CELL:  # inside the window: the local maximum
            return r_c - value
        a = best
    return r_c - value


def base_contact(lam: int, r_s: float, c, R) -> TubeContact:
    """The object's closest approach to the base z = 0: gap ``z_min``, the lowest point, normal −e_z."""
    c = np.asarray(c, float)
    down = np.array([0.0, 0.0, -1.0])
    gap = native().SuperQuadric(lam, r_s, c, np.asarray(R, float)).z_min()
    _, p = support_point(lam, r_s, R, down)
    return TubeContact("base", float(gap), c + p, down)


def _gaps(lam, r_s, r_c, c, R) -> np.ndarray:
    """(wall, base) gaps of the object, the core's values."""
    obj = native().SuperQuadric(lam, r_s, np.asarray(c, float), np.asarray(R, float))
    return np.array([r_c - obj.max_radius(), obj.z_min()])


def _contact_gaps(contacts, lam, r_s, r_c, c, R) -> np.ndarray:
    base = None
    out = []
    for ct in contacts:
        if ct.kind == "wall":
            out.append(_wall_gap_near(lam, r_s, r_c, c, R, ct.azimuth))
        else:
            if base is None:
                base = native().SuperQuadric(lam, r_s, np.asarray(c, float), np.asarray(R, float)).z_min()
            out.append(base)
    return np.array(out)


def constrained_step(lam: int, r_s: float, r_c: float, centre, R, force, torque, eps: float,
                     pose_after: Callable, options: ContactOptions) -> ContactStep:
    """The tube's reaction during the step from (``centre``, ``R``) under ``force`` and ``torque``
    (the module docstring has the model).

    ``pose_after(force, torque)`` is the fall's step, returning the next ``(centre, R)``; the step
    with the returned reaction added, ``pose_after(force + r.force, torque + r.torque)``, leaves
    both gaps ≥ ``options.gap`` and the gap of each contact point with λ > 0 within ``2 options.tol``
    above it. A free step (both gaps ≥ ``options.gap`` after it) returns zero reaction exactly.
    The reactions act at the object's closest points to the wall (each local one that the step
    can bring within d_c) and to the base at the start of the step, along the tube's normals
    there; their sizes are found by Newton's method on the gaps after the step (a
    finite-difference Jacobian: the gaps are smooth in the sizes for fixed directions).
    """
    force = np.asarray(force, float)
    torque = np.asarray(torque, float)
    centre = np.asarray(centre, float)
    target = options.gap + options.tol
    g_free = _gaps(lam, r_s, r_c, *pose_after(force, torque))
    if np.all(g_free >= options.gap):
        return ContactStep(np.zeros(3), np.zeros(3))
    # every point of the object that the step can move into the layer d_c: the step moves a point
    # by at most eps (|F| + |tau| reach) (three times that, for the reactions' own moves)
    reach = r_s * np.sqrt(3.0)
    travel = 3.0 * eps * (np.linalg.norm(force) + np.linalg.norm(torque) * reach)
    gaps_now = _gaps(lam, r_s, r_c, centre, R)
    contacts: List[TubeContact] = []
    if g_free[0] < options.gap:
        contacts += wall_contacts(lam, r_s, r_c, centre, R, within=max(0.0, options.gap + travel - gaps_now[0]))
    if g_free[1] < options.gap:
        contacts.append(base_contact(lam, r_s, centre, R))
    for it in range(1, options.max_iterations + 1):
        J = np.stack([ct.jacobian(centre) for ct in contacts])

        def gaps_after(sizes):
            Q = sizes @ J
            return _contact_gaps(contacts, lam, r_s, r_c, *pose_after(force + Q[:3], torque + Q[3:]))

        sizes, active = _reactions(gaps_after, len(contacts), target, options)
        Q = sizes @ J
        c1, R1 = pose_after(force + Q[:3], torque + Q[3:])
        g = _gaps(lam, r_s, r_c, c1, R1)
        if np.all(g >= options.gap):
            wall = float(sum(s for s, ct in zip(sizes, contacts) if ct.kind == "wall"))
            base = float(sum(s for s, ct in zip(sizes, contacts) if ct.kind == "base"))
            return ContactStep(Q[:3].copy(), Q[3:].copy(), wall=wall, base=base, points=int(active.sum()),
                               iterations=it)
        # a part of the object not among the contacts reaches into the layer: add it
        known = [ct.azimuth for ct in contacts if ct.kind == "wall"]
        if g[0] < options.gap:
            for ct in wall_contacts(lam, r_s, r_c, centre, R, within=options.gap + 10 * travel):
                if all(abs(np.angle(np.exp(1j * (ct.azimuth - a)))) > 2 * _CELL for a in known):
                    contacts.append(ct)
        if g[1] < options.gap and not any(ct.kind == "base" for ct in contacts):
            contacts.append(base_contact(lam, r_s, centre, R))
    raise RuntimeError(f"the step cannot be held off the tube: gaps {g[0]:.3e} (wall), {g[1]:.3e} (base) after "
                       f"{options.max_iterations} rounds of contact points (d_c = {options.gap:g})")


def _reactions(gaps_after: Callable, n: int, target: float, options: ContactOptions):
    """Sizes λ ≥ 0 of the ``n`` reactions that put the gaps of the pushing contacts at ``target``
    and leave the others ≥ ``options.gap`` (Newton's method on the active set; a contact whose λ
    would turn negative, i.e. pull, drops out). Returns (sizes, active)."""
    sizes = np.zeros(n)
    g = gaps_after(sizes)
    active = g < options.gap
    for _ in range(options.max_iterations):
        touching = np.abs(g - target) <= options.tol
        if np.all(g >= options.gap) and np.all(touching[active]):
            return sizes, active
        active |= g < options.gap
        idx = np.flatnonzero(active)
        jac = np.empty((len(idx), len(idx)))
        for col, j in enumerate(idx):
            bumped = sizes.copy()
            d = 1e-7 * max(1.0, abs(sizes[j]))
            bumped[j] += d
            jac[:, col] = (gaps_after(bumped)[idx] - g[idx]) / d
        new = sizes.copy()
        new[idx] += np.linalg.lstsq(jac, target - g[idx], rcond=None)[0]
        pulling = new < 0.0
        new[pulling] = 0.0
        active &= ~pulling
        sizes = new
        g = gaps_after(sizes)
    raise RuntimeError(f"the contact reactions did not converge: gaps {np.array2string(g, precision=3)} after "
                       f"{options.max_iterations} Newton steps (d_c = {options.gap:g})")
