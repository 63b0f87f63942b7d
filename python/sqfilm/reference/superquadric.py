"""The super-quadric object: level function and normal, volume (closed form and an
independent cube-map quadrature) and a closed cube-sphere triangulation of its surface.

Body coordinates p = R^T (x - c) (the columns of R are the body axes); surface ||p||_lam = r_s.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.rotations import rotation_x, rotation_y, rotation_z, rotation_zyx  # noqa: F401 (re-exported)


def _check_lam(lam):
    if lam < 2 or int(lam) != lam or int(lam) % 2:
        raise ValueError(f"lam must be an even integer >= 2, got {lam!r}")
    return int(lam)


def lam_norm(p, lam):
    """||p||_lam along the last axis (computed with a max-scaling, safe for large lam).

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Vectors.
    lam : int
        The exponent.

    Returns
    -------
    ndarray, shape (...)
        The norms.
    """
    p = np.abs(np.asarray(p, dtype=float))
    m = p.max(axis=-1, keepdims=True)
    m = np.where(m > 0, m, 1.0)
    return m[..., 0] * ((p / m) ** lam).sum(axis=-1) ** (1.0 / lam)


def level(x, lam, r_s, c, R):
    """phi(x) = ||R^T (x - c)||_lam - r_s (negative inside).

    Parameters
    ----------
    x : array_like, shape (..., 3)
        Points in world coordinates.
    lam : int
        The shape exponent.
    r_s : float
        The object size.
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.

    Returns
    -------
    ndarray, shape (...)
        phi(x).
    """
    p = (np.asarray(x, dtype=float) - np.asarray(c, dtype=float)) @ np.asarray(R, dtype=float)
    return lam_norm(p, lam) - r_s


def level_gradient(x, lam, r_s, c, R):
    """grad phi(x) in world coordinates, shape like x.

    Parameters
    ----------
    x : array_like, shape (..., 3)
        Points in world coordinates.
    lam : int
        The shape exponent.
    r_s : float
        The object size.
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.

    Returns
    -------
    ndarray, shape (..., 3)
        The gradient.
    """
    R = np.asarray(R, dtype=float)
    p = (np.asarray(x, dtype=float) - np.asarray(c, dtype=float)) @ R
    nrm = lam_norm(p, lam)[..., None]
    gp = np.sign(p) * (np.abs(p) / nrm) ** (lam - 1)
    return gp @ R.T


def outward_normal(x, lam, r_s, c, R):
    """Unit outward normal ``n = grad phi / |grad phi|`` at x (any point, not only on the surface).

    Parameters
    ----------
    x : array_like, shape (..., 3)
        Points in world coordinates.
    lam : int
        The shape exponent.
    r_s : float
        The object size.
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.

    Returns
    -------
    ndarray, shape (..., 3)
        Unit normals.
    """
    g = level_gradient(x, lam, r_s, c, R)
    return g / np.linalg.norm(g, axis=-1, keepdims=True)


def superquadric_volume(lam, r_s=1.0):
    """Closed form 8 Gamma(1+1/lam)^3 / Gamma(1+3/lam) r_s^3.

    Parameters
    ----------
    lam : int
        The shape exponent.
    r_s : float, optional
        The size.

    Returns
    -------
    float
        The volume.
    """
    lam = _check_lam(lam)
    return 8.0 * math.gamma(1.0 + 1.0 / lam) ** 3 / math.gamma(1.0 + 3.0 / lam) * r_s ** 3


def superquadric_volume_numeric(lam, r_s=1.0, n=24, panels=8):
    """Volume by an independent quadrature of the cone volume over the cube map.

    On the cube face u = (1, s, t) the volume element of the cone from the centre is
    ``r_s^3/3 ds dt / (1 + |s|^lam + |t|^lam)^(3/lam)``.  The integrand is even in s and t, so the
    face integral is 4x the integral over [0,1]^2, done with ``panels`` x ``panels`` Gauss-Legendre
    panels of ``n`` x ``n`` nodes; the 6 faces are equal by symmetry.

    Parameters
    ----------
    lam : int
        The shape exponent.
    r_s : float, optional
        The size.
    n : int, optional
        Gauss-Legendre nodes per panel and direction.
    panels : int, optional
        Panels per direction.

    Returns
    -------
    float
        The volume.
    """
    lam = _check_lam(lam)
    g, w = np.polynomial.legendre.leggauss(n)
    edges = np.linspace(0.0, 1.0, panels + 1)
    s = np.concatenate([0.5 * (b - a) * g + 0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:])])
    ws = np.concatenate([0.5 * (b - a) * w for a, b in zip(edges[:-1], edges[1:])])
    S, T = np.meshgrid(s, s, indexing="ij")
    f = (1.0 + S ** lam + T ** lam) ** (-3.0 / lam)
    face = 4.0 * float(ws @ f @ ws)
    return 6.0 * face * r_s ** 3 / 3.0


def cube_sphere(n):
    """Closed cube surface [-1,1]^3 split into 6 n x n quads -> 12 n^2 triangles.

    Returns ``(Q, F)``: shared vertices Q on the cube (each appears once) and faces oriented
    outward.

    Parameters
    ----------
    n : int
        Quads per cube edge.

    Returns
    -------
    Q : ndarray, shape (6 n^2 + 2, 3)
        Points on the cube.
    F : ndarray, shape (12 n^2, 3)
        Outward triangles.
    """
    if n < 1:
        raise ValueError("n must be >= 1")
    lin = np.arange(n + 1)
    keys = []
    faces_keys = []
    for axis in range(3):
        b, c2 = (axis + 1) % 3, (axis + 2) % 3
        for side in (0, n):
            I, J = np.meshgrid(lin, lin, indexing="ij")
            K = np.empty((n + 1, n + 1, 3), dtype=np.int64)
            K[..., axis] = side
            K[..., b] = I
            K[..., c2] = J
            keys.append(K.reshape(-1, 3))
            idx = (I * (n + 1) + J)
            a00, a10 = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
            a11, a01 = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
            tri = np.concatenate([np.stack([a00, a10, a11], 1), np.stack([a00, a11, a01], 1)])
            # (e_b x e_c) = +e_axis: ccw seen from outside on the + side, flip on the - side
            if side == 0:
                tri = tri[:, ::-1]
            faces_keys.append(K.reshape(-1, 3)[tri])
    m = n + 1
    code = lambda K: (K[..., 0] * m + K[..., 1]) * m + K[..., 2]  # noqa: E731
    allk = np.concatenate(keys)
    fk = np.concatenate(faces_keys)  # (12 n^2, 3, 3) integer cube coordinates
    uniq_codes, first = np.unique(code(allk), return_index=True)
    uniq = allk[first]
    F = np.searchsorted(uniq_codes, code(fk))
    Q = -1.0 + 2.0 * uniq / n
    return Q, F.astype(np.int64)


def triangulate_superquadric(lam, r_s, c, R, n):
    """Closed outward triangulation of the object surface (cube-sphere, 12 n^2 triangles).

    Each cube point q maps radially to p = r_s q / ||q||_lam in the body frame, x = c + R p.
    Returns ``(X, F)``.

    Parameters
    ----------
    lam : int
        The shape exponent.
    r_s : float
        The object size.
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.
    n : int
        Quads per cube edge.

    Returns
    -------
    X : ndarray, shape (6 n^2 + 2, 3)
        Points on the surface.
    F : ndarray, shape (12 n^2, 3)
        Outward triangles.
    """
    lam = _check_lam(lam)
    Q, F = cube_sphere(n)
    P = r_s * Q / lam_norm(Q, lam)[:, None]
    X = np.asarray(c, dtype=float)[None, :] + P @ np.asarray(R, dtype=float).T
    return X, F


def radial_point(lam, r_s, c, R, U):
    """Surface points ``x = c + rho(u) u/|u|`` along directions U (k, 3) from the centre, with the
    closed-form radial function rho(u) = r_s / ||R^T u||_lam for unit u.

    Parameters
    ----------
    lam : int
        The shape exponent.
    r_s : float
        The object size.
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.
    U : array_like, shape (k, 3)
        Directions from the centre (any length).

    Returns
    -------
    ndarray, shape (k, 3)
        The surface points.
    """
    U = np.atleast_2d(np.asarray(U, dtype=float))
    U = U / np.linalg.norm(U, axis=1)[:, None]
    rho = r_s / lam_norm(U @ np.asarray(R, dtype=float), lam)
    return np.asarray(c, dtype=float)[None, :] + rho[:, None] * U
