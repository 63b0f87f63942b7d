"""The wetted area ``|S_lower|`` from the contact loop, its gradient, and the surface conormal along
the contact curve: numpy twins of the C++ geometry/wetted_area.

For a gauge F of degree one (the surface F = 1; here ``F(y) = N(R^T y) / s``, ``||R^T y||_lam / r_s``
for the paper's object) the surface
area element over the solid angle is ``dA = |grad F(u)| F(u)^-3 dOmega``, so the density
``g(y) = |grad F(y)| F(y)^-3`` (degree -3) makes g(y) y divergence-free and ``|S_lower|`` its flux through
any surface spanning the cone from c over S_lower. This twin takes a fan of flat triangles from
the pole inside the smaller cap, each by a composite tensor Gauss-Legendre rule on uniform panels
(not the C++ graded ones, and not split where the density changes fast), and the whole surface
as the same flux through the 48 triangles of the faces of the cube ``|p / axes|_inf = 1`` cut by
the planes ``|p_i / a_i| = |p_j / a_j|``. The shape is the paper's ``(lam, r_s)`` or a
:class:`~sqfilm.reference.superquadric.Shape` in place of lam (r_s then unused).
"""
from __future__ import annotations

import numpy as np

from .superquadric import as_shape, level_gradient, outward_normal, shape_norm

__all__ = ["wetted_area_density", "wetted_area", "object_surface_area", "wetted_area_gradient",
           "surface_conormal"]


def wetted_area_density(lam, r_s, R, Y):
    """``g(y) = s^2 |grad phi(c + y)| / N(R^T y)^3`` at offsets Y (..., 3) from the centre.

    Parameters
    ----------
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
    R : array_like, shape (3, 3)
        Its orientation.
    Y : ndarray, shape (..., 3)
        Offsets from the centre.

    Returns
    -------
    ndarray, shape (...)
        The density.
    """
    Y = np.asarray(Y, dtype=float)
    shape = Y.shape[:-1]
    Y2 = Y.reshape(-1, 3)
    sh = as_shape(lam, r_s)
    N = shape_norm(Y2 @ np.asarray(R, dtype=float), sh)
    g = level_gradient(Y2, sh, None, np.zeros(3), R)
    return (sh.scale ** 2 * np.linalg.norm(g, axis=1) / N ** 3).reshape(shape)


def _triangle_flux(lam, r_s, R, A, B, C, panels, points):
    """det(A, B, C) int_0^1 int_0^1 tau g(A + tau (w(s) - A)) dtau ds, w = (1 - s) B + s C, by
    ``panels`` x ``panels`` uniform panels of ``points`` Gauss points each way."""
    x, w = np.polynomial.legendre.leggauss(points)
    edges = np.linspace(0.0, 1.0, panels + 1)
    t = ((edges[:-1, None] + edges[1:, None]) / 2 + (edges[1:, None] - edges[:-1, None]) / 2 * x[None, :]).ravel()
    wt = np.repeat(np.diff(edges) / 2, points) * np.tile(w, panels)
    S, T = np.meshgrid(t, t, indexing="ij")          # s, tau
    W = np.outer(wt, wt)
    Wp = (1 - S)[..., None] * B + S[..., None] * C
    Y = A + T[..., None] * (Wp - A)
    det = float(np.dot(A, np.cross(B, C)))
    return det * float((W * T * wetted_area_density(lam, r_s, R, Y)).sum())


def object_surface_area(lam, r_s, R=np.eye(3), panels=24, points=8):
    """The object's whole surface area (flux through the 48 cube-face triangles).

    Parameters
    ----------
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
    R : array_like, shape (3, 3), optional
        Its orientation (the area does not depend on it).
    panels, points : int, optional
        The composite rule of each triangle, per direction.

    Returns
    -------
    float
        The area.
    """
    R = np.asarray(R, dtype=float)
    ax = np.asarray(as_shape(lam, r_s).axes, dtype=float)
    ring = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]
    total = 0.0
    for axis in range(3):
        for sign in (1.0, -1.0):
            e = sign * np.eye(3)[axis]
            u, v = np.eye(3)[(axis + 1) % 3], np.eye(3)[(axis + 2) % 3]
            pts = [(e + a * u + b * v) * ax for a, b in ring]
            for k in range(8):
                total += abs(_triangle_flux(lam, r_s, R, R @ (e * ax), R @ pts[k], R @ pts[(k + 1) % 8], panels,
                                            points))
    return total


def wetted_area(lam, r_s, c, R, loop, panels=6, points=8, surface_area=None):
    """``|S_lower|`` of the loop by the pole fan.

    Parameters
    ----------
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.
    loop : ndarray, shape (m, 3)
        The contact loop's points on the object, counter-clockwise seen from the upper side.
    panels, points : int, optional
        The composite rule of each fan triangle, per direction.
    surface_area : float, optional
        The object's whole area (computed when needed and not given).

    Returns
    -------
    float
        The wetted area.
    """
    c = np.asarray(c, dtype=float)
    R = np.asarray(R, dtype=float)
    a = np.asarray(loop, dtype=float) - c
    b = np.roll(a, -1, axis=0)
    n_up = np.cross(a, b).sum(axis=0)
    up = n_up / np.linalg.norm(n_up)
    cu = a @ up / np.linalg.norm(a, axis=1)
    pole_up = cu.min() > (-cu).min()
    d = up if pole_up else -up
    sh = as_shape(lam, r_s)
    P = sh.scale * d / shape_norm(d @ R, sh)
    fan = sum(_triangle_flux(lam, r_s, R, P, a[i], b[i], panels, points) for i in range(len(a)))
    if not pole_up:
        return -fan
    whole = object_surface_area(lam, r_s, R) if surface_area is None else surface_area
    return whole - fan


def wetted_area_gradient(lam, r_s, c, R, loop, points=8):
    """``d|S_lower| / d loop points`` (m, 3): row i is (a_i x a_{i+1}) int (1 - s) g(w) ds plus
    (a_{i-1} x a_i) int s g(w) ds along the previous chord.

    Parameters
    ----------
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.
    loop : ndarray, shape (m, 3)
        The contact loop's points on the object.
    points : int, optional
        Gauss points per chord.

    Returns
    -------
    ndarray, shape (m, 3)
        The gradient.
    """
    a = np.asarray(loop, dtype=float) - np.asarray(c, dtype=float)
    b = np.roll(a, -1, axis=0)
    x, w = np.polynomial.legendre.leggauss(points)
    s, w = 0.5 * (x + 1.0), 0.5 * w
    W = (1 - s)[None, :, None] * a[:, None, :] + s[None, :, None] * b[:, None, :]
    g = wetted_area_density(lam, r_s, R, W)
    g0 = (w * (1 - s) * g).sum(axis=1)
    g1 = (w * s * g).sum(axis=1)
    axb = np.cross(a, b)
    return g0[:, None] * axb + np.roll(g1[:, None] * axb, 1, axis=0)


def surface_conormal(lam, r_s, c, R, loop, points=4):
    """(int mu ds, int (x - c) x mu ds) along the contact curve of
    :func:`sqfilm.reference.loop.network_force`, mu = n x t the conormal of S_lower pointing out
    of it (t the unit tangent in loop order).

    Parameters
    ----------
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.
    loop : ndarray, shape (m, 3)
        The contact loop's points on the object.
    points : int, optional
        Gauss points per chord.

    Returns
    -------
    force, torque : ndarray, shape (3,)
        The two integrals.
    """
    loop = np.asarray(loop, dtype=float)
    c = np.asarray(c, dtype=float)
    nxt = np.roll(loop, -1, axis=0)
    force, torque = np.zeros(3), np.zeros(3)
    # The arc points and their weighted arc elements; the tangent's direction from the chord's
    # projected derivative (the same five-point difference).
    h = 1e-2
    from .superquadric import project
    x, w = np.polynomial.legendre.leggauss(points)
    x, w = 0.5 * (x + 1.0), 0.5 * w

    def at(t):
        return project(lam, r_s, c, R, loop + t * (nxt - loop))

    for sk, wk in zip(x, w):
        d = (at(sk - 2 * h) - 8 * at(sk - h) + 8 * at(sk + h) - at(sk + 2 * h)) / (12 * h)
        P = at(sk)
        mu_ds = wk * np.cross(outward_normal(P, lam, r_s, c, R), d)
        force += mu_ds.sum(axis=0)
        torque += np.cross(P - c, mu_ds).sum(axis=0)
    return force, torque
