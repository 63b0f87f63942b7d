"""Rotations of the object: the one set of helpers every layer uses.

Conventions (docs/model.md): ``R``'s columns are the body axes N_1, N_2, N_3 in world coordinates;
the initial orientation is ``R_0 = R_z(ψ₀) R_y(θ₀) R_x(φ₀)``; a step of the fall turns the object
by ``R_j = R_z(ε τ_z) R_y(ε τ_y) R_x(ε τ_x)`` about its centre (right-hand rule).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

__all__ = ["rotation_x", "rotation_y", "rotation_z", "axis_rotation", "rotation_zyx", "euler_angles",
           "rotation_step", "orthonormalize", "orientation_angles", "uniform_rotations"]

#: R = R_z(psi) R_y(theta) R_x(phi) is scipy's intrinsic "ZYX" sequence with angles (psi, theta, phi).
_SEQUENCE = "ZYX"
_EYE = np.eye(3)
_POLAR_STEPS = 6


def _scipy_rotation():
    # Imported where it is used: scipy.spatial takes half a second to import, which every command
    # line would pay, and most never need it.
    from scipy.spatial.transform import Rotation

    return Rotation


def axis_rotation(axis: int, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad, right-hand rule) about world axis ``axis`` (0 = x, 1 = y, 2 = z).

    Parameters
    ----------
    axis : int
        The world axis: 0 = x, 1 = y, 2 = z.
    angle : float
        The angle [rad].

    Returns
    -------
    ndarray, shape (3, 3)
        The rotation matrix.
    """
    if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)) or axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2 (x, y, z), got {axis!r}")
    c, s = math.cos(angle), math.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R = np.eye(3)
    R[i, i] = R[j, j] = c
    R[j, i], R[i, j] = s, -s
    return R


def rotation_x(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the x axis, (3, 3).

    Parameters
    ----------
    angle : float
        The angle [rad], counter-clockwise seen from the positive axis.

    Returns
    -------
    ndarray, shape (3, 3)
        The rotation matrix.
    """
    return axis_rotation(0, angle)


def rotation_y(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the y axis, (3, 3).

    Parameters
    ----------
    angle : float
        The angle [rad], counter-clockwise seen from the positive axis.

    Returns
    -------
    ndarray, shape (3, 3)
        The rotation matrix.
    """
    return axis_rotation(1, angle)


def rotation_z(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the z axis, (3, 3).

    Parameters
    ----------
    angle : float
        The angle [rad], counter-clockwise seen from the positive axis.

    Returns
    -------
    ndarray, shape (3, 3)
        The rotation matrix.
    """
    return axis_rotation(2, angle)


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """``R_z(psi) R_y(theta) R_x(phi)``: the initial orientation from the three angles.

    Parameters
    ----------
    phi, theta, psi : float
        The rotations [rad] about the world x, y and z axes, applied in that order.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R``; its columns are the body axes N_1, N_2, N_3 in world coordinates.
    """
    # The three factors multiplied out: a fall makes this call every step, where scipy's
    # Rotation costs ~0.1 ms for what is a dozen products.
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
                     [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
                     [-st, ct * sf, ct * cf]])


def euler_angles(R) -> tuple:
    """``(phi, theta, psi)`` with ``R = R_z(psi) R_y(theta) R_x(phi)``, theta in [-pi/2, pi/2]
    (at theta = ±pi/2 only phi ± psi is defined; then psi = 0).

    Parameters
    ----------
    R : array_like, shape (3, 3)
        A rotation matrix.

    Returns
    -------
    tuple of float
        ``(phi, theta, psi)`` [rad].
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Gimbal lock detected")
        psi, theta, phi = _scipy_rotation().from_matrix(np.asarray(R, dtype=float)).as_euler(_SEQUENCE)
    return float(phi), float(theta), float(psi)


def rotation_step(tau, eps: float) -> np.ndarray:
    """``R_j = R_z(eps tau_z) R_y(eps tau_y) R_x(eps tau_x)``: one step of the fall's turning.

    Parameters
    ----------
    tau : array_like, shape (3,)
        The total torque on the object [gamma r_s^2].
    eps : float
        The step factor epsilon of the fall.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R_j``, applied on the left: ``R <- R_j R``.
    """
    t = eps * np.asarray(tau, dtype=float)
    return rotation_zyx(t[0], t[1], t[2])


def orthonormalize(R) -> np.ndarray:
    """The rotation nearest to ``R`` (in the Frobenius norm): keeps the product of thousands of
    steps orthonormal to machine precision instead of letting round-off accumulate.

    Parameters
    ----------
    R : array_like, shape (3, 3)
        A matrix close to a rotation.

    Returns
    -------
    ndarray, shape (3, 3)
        The nearest rotation.
    """
    m = np.asarray(R, dtype=float)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise ValueError(f"R must be a finite 3x3 matrix, got shape {m.shape}")
    det = (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]) - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
           + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))
    if not det > 0:
        raise ValueError(f"R must be close to a rotation (det > 0), got det {det:.3g}")
    # The Newton-Schulz iteration for the polar factor, R <- R (3 I - R^T R) / 2, converges
    # quadratically near a rotation: a product of rotations (orthonormal to round-off) needs one
    # step or none. It converges only slowly for a matrix with a small singular value, so one whose
    # R^T R is off by 0.1 or more, or that has not converged in a few steps, goes to the SVD.
    for _ in range(_POLAR_STEPS):
        gram = m.T @ m
        off = np.abs(gram - _EYE).max()
        if off <= 4e-16:
            return m
        if not off < 0.1:
            break
        m = m @ (1.5 * _EYE - 0.5 * gram)
    u, _, vt = np.linalg.svd(np.asarray(R, dtype=float))
    return u @ vt


def orientation_angles(R) -> np.ndarray:
    """``alpha_k = arccos(R[2, k])``: the angles of the body axes N_k with the z axis, (3,).

    Parameters
    ----------
    R : array_like, shape (3, 3)
        The orientation; column k is the body axis N_k.

    Returns
    -------
    ndarray, shape (3,)
        ``alpha_1, alpha_2, alpha_3`` [rad], in [0, pi].
    """
    return np.arccos(np.clip(np.asarray(R, dtype=float)[2], -1.0, 1.0))


def uniform_rotations(n: int, seed: int) -> np.ndarray:
    """``n`` rotation matrices uniform on SO(3) (Haar measure), seeded; (n, 3, 3). The first
    ``m`` of a sample of ``n`` are the sample of ``m`` for the same seed.

    Parameters
    ----------
    n : int
        How many rotations.
    seed : int
        The seed of the random generator.

    Returns
    -------
    ndarray, shape (n, 3, 3)
        The rotation matrices.
    """
    return _scipy_rotation().random(n, random_state=np.random.default_rng(seed)).as_matrix().reshape(n, 3, 3)
