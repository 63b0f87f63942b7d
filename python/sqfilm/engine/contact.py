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
from typing import Callable, Dict, Tuple

import numpy as np

from ..core.native import native

__all__ = ["ContactOptions", "ContactStep", "TubeContact", "support_point", "wall_contact", "base_contact",
           "constrained_step", "CONTACT_KINDS"]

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
    """Where the object is closest to the wall or the base: the gap, the object's closest point
    and the tube's unit normal there, pointing out of the tube."""

    kind: str
    gap: float
    point: np.ndarray
    normal: np.ndarray

    def jacobian(self, centre) -> np.ndarray:
        """(6,): the gradient of the gap with respect to (centre, rotation angles), which is also
        the generalised force (force, torque about the centre) of a unit push at the point."""
        arm = self.point - np.asarray(centre, float)
        return -np.concatenate([self.normal, np.cross(arm, self.normal)])


@dataclass(frozen=True)
class ContactStep:
    """The tube's reaction during one step: ``force`` and ``torque`` (about the centre) on the
    object, and the normal reactions ``wall`` and ``base`` (≥ 0; 0 when the step is free), all in
    units of force (γ r_s) and torque (γ r_s²)."""

    force: np.ndarray
    torque: np.ndarray
    wall: float = 0.0
    base: float = 0.0
    iterations: int = 0

    @property
    def reactions(self) -> Dict[str, float]:
        return {"wall": self.wall, "base": self.base}


def support_point(lam: int, r_s: float, R, v) -> Tuple[float, np.ndarray]:
    """``(h, p)``: the support function ``h(v) = max over the object of v·(x − c)`` and the
    offset ``p = x − c`` of the point where it is reached, for the super-quadric of exponent
    ``lam`` and size ``r_s`` turned by ``R`` (Hölder: ``h = r_s ‖Rᵀv‖_q``, q = λ/(λ − 1), reached
    at ``R ∇‖w‖_q``)."""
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


def _wall_direction(lam: int, r_s: float, c, R) -> float:
    """The azimuth of the horizontal direction u that maximises c·u + h(u): where the object
    reaches furthest from the axis (a scan, then golden-section refinement)."""
    def reach(a):
        u = np.array([np.cos(a), np.sin(a), 0.0])
        return c[0] * u[0] + c[1] * u[1] + support_point(lam, r_s, R, u)[0]

    angles = np.linspace(0.0, 2 * np.pi, 360, endpoint=False)
    R = np.asarray(R, float)
    W = R.T @ np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
    q = lam / (lam - 1.0)
    values = c[0] * np.cos(angles) + c[1] * np.sin(angles) + r_s * np.sum(np.abs(W) ** q, axis=0) ** (1.0 / q)
    best = int(np.argmax(values))
    a, b = angles[best] - 2 * np.pi / 360, angles[best] + 2 * np.pi / 360
    ratio = 0.5 * (np.sqrt(5.0) - 1.0)
    for _ in range(64):
        x1, x2 = b - ratio * (b - a), a + ratio * (b - a)
        if reach(x1) > reach(x2):
            b = x2
        else:
            a = x1
    return 0.5 * (a + b)


def wall_contact(lam: int, r_s: float, r_c: float, c, R) -> TubeContact:
    """The object's closest approach to the wall: gap ``r_c − max radius`` (the core's value),
    the closest point and the wall's outward (radial) normal there."""
    c = np.asarray(c, float)
    gap = r_c - native().SuperQuadric(lam, r_s, c, np.asarray(R, float)).max_radius()
    a = _wall_direction(lam, r_s, c, R)
    u = np.array([np.cos(a), np.sin(a), 0.0])
    _, p = support_point(lam, r_s, R, u)
    x = c + p
    radial = np.array([x[0], x[1], 0.0])
    return TubeContact("wall", float(gap), x, radial / np.linalg.norm(radial))


def base_contact(lam: int, r_s: float, c, R) -> TubeContact:
    """The object's closest approach to the base z = 0: gap ``z_min``, the lowest point, normal −e_z."""
    c = np.asarray(c, float)
    down = np.array([0.0, 0.0, -1.0])
    gap = native().SuperQuadric(lam, r_s, c, np.asarray(R, float)).z_min()
    _, p = support_point(lam, r_s, R, down)
    return TubeContact("base", float(gap), c + p, down)


def _gaps(lam, r_s, r_c, c, R) -> np.ndarray:
    obj = native().SuperQuadric(lam, r_s, np.asarray(c, float), np.asarray(R, float))
    return np.array([r_c - obj.max_radius(), obj.z_min()])


def constrained_step(lam: int, r_s: float, r_c: float, centre, R, force, torque, eps: float,
                     pose_after: Callable, options: ContactOptions) -> ContactStep:
    """The tube's reaction during the step from (``centre``, ``R``) under ``force`` and ``torque``
    (the module docstring has the model).

    ``pose_after(force, torque)`` is the fall's step, returning the next ``(centre, R)``; the step
    with the returned reaction added, ``pose_after(force + r.force, torque + r.torque)``, leaves
    both gaps ≥ ``options.gap`` and the gap of each contact with λ > 0 within ``2 options.tol`` above
    it. A free step (both gaps ≥ ``options.gap`` after it) returns zero reaction exactly. The
    reactions act at the object's closest points to the wall and the base at the start of the step,
    along the tube's normals there; their sizes are found by Newton's method on the gaps after the
    step (a finite-difference Jacobian: the gaps are smooth in the sizes for fixed directions).
    """
    force = np.asarray(force, float)
    torque = np.asarray(torque, float)
    target = options.gap + options.tol
    g = _gaps(lam, r_s, r_c, *pose_after(force, torque))
    if np.all(g >= options.gap):
        return ContactStep(np.zeros(3), np.zeros(3))
    J = np.stack([wall_contact(lam, r_s, r_c, centre, R).jacobian(centre),
                  base_contact(lam, r_s, centre, R).jacobian(centre)])

    def gaps_after(sizes):
        Q = sizes @ J
        return _gaps(lam, r_s, r_c, *pose_after(force + Q[:3], torque + Q[3:]))

    sizes = np.zeros(2)
    active = g < options.gap
    for it in range(1, options.max_iterations + 1):
        idx = np.flatnonzero(active)
        # the Jacobian of the active gaps in the active sizes; eps J J^T is its first-order value
        # and the scale of the difference step
        jac = np.empty((len(idx), len(idx)))
        for col, j in enumerate(idx):
            d = 1e-7 * max(1.0, abs(sizes[j]))
            bumped = sizes.copy()
            bumped[j] += d
            jac[:, col] = (gaps_after(bumped)[idx] - g[idx]) / d
        new = sizes.copy()
        new[idx] += np.linalg.solve(jac, target - g[idx])
        pulling = new < 0.0  # a contact that would have to pull drops out
        new[pulling] = 0.0
        active &= ~pulling
        sizes = new
        g = gaps_after(sizes)
        touching = np.abs(g - target) <= options.tol
        if np.all(g >= options.gap) and np.all(touching[active]):
            Q = sizes @ J
            return ContactStep(Q[:3].copy(), Q[3:].copy(), wall=float(sizes[0]), base=float(sizes[1]),
                               iterations=it)
        active |= g < options.gap
    raise RuntimeError(f"the step cannot be held off the tube: gaps {g[0]:.3e} (wall), {g[1]:.3e} (base) after "
                       f"{options.max_iterations} Newton steps on the reactions (d_c = {options.gap:g})")
