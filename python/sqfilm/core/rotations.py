"""Rotations of the object: the one set of helpers every layer uses.

Conventions (docs/model.md): ``R``'s columns are the body axes N_1, N_2, N_3 in world coordinates;
the initial orientation is ``R_0 = R_z(ψ₀) R_y(θ₀) R_x(φ₀)``; a step of the fall turns the object
by ``R_j = R_z(ε τ_z) R_y(ε τ_y) R_x(ε τ_x)`` about its centre (right-hand rule).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rotation_x", "rotation_y", "rotation_z", "axis_rotation", "rotation_zyx", "euler_angles",
           "rotation_step", "orthonormalize", "orientation_angles", "uniform_rotations"]


def rotation_x(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the x axis, (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the y axis, (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the z axis, (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axis_rotation(axis: int, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about world axis ``axis`` (0 = x, 1 = y, 2 = z)."""
    return (rotation_x, rotation_y, rotation_z)[axis](angle)


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """``R_z(psi) R_y(theta) R_x(phi)``: the initial orientation from the three angles."""
    return rotation_z(psi) @ rotation_y(theta) @ rotation_x(phi)


def euler_angles(R) -> tuple:
    """``(phi, theta, psi)`` with ``R = R_z(psi) R_y(theta) R_x(phi)``, theta in [-pi/2, pi/2]."""
    R = np.asarray(R, dtype=float)
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    phi = math.atan2(R[2, 1], R[2, 2])
    psi = math.atan2(R[1, 0], R[0, 0])
    return phi, theta, psi


def rotation_step(tau, eps: float) -> np.ndarray:
    """``R_j = R_z(eps tau_z) R_y(eps tau_y) R_x(eps tau_x)``: one step of the fall's turning."""
    t = eps * np.asarray(tau, dtype=float)
    return rotation_zyx(t[0], t[1], t[2])


def orthonormalize(R) -> np.ndarray:
    """The rotation nearest to ``R`` (polar decomposition): keeps the product of thousands of
    steps orthonormal to machine precision instead of letting round-off accumulate."""
    U, _, Vt = np.linalg.svd(np.asarray(R, dtype=float))
    Q = U @ Vt
    if np.linalg.det(Q) < 0:  # not a product of rotations: the nearest proper rotation instead
        U[:, -1] = -U[:, -1]
        Q = U @ Vt
    return Q


def orientation_angles(R) -> np.ndarray:
    """``alpha_k = arccos(R[2, k])``: the angles of the body axes N_k with the z axis, (3,)."""
    return np.arccos(np.clip(np.asarray(R, dtype=float)[2], -1.0, 1.0))


def uniform_rotations(n: int, seed: int) -> np.ndarray:
    """``n`` rotation matrices uniform on SO(3) (Haar measure): unit quaternions from normalised
    4D Gaussians, seeded. (n, 3, 3)."""
    rng = np.random.default_rng(seed)
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=1)
