"""A triangle mesh of the object's surface, for pictures and mesh files (the solver needs none).

The mesh is a cube-sphere: each face of the cube [-1, 1]^3 carries an n x n grid, equal-angle
(q = tan(pi/4 u), so the sphere's triangles are nearly even), and every grid point q is moved
along its ray from the centre onto the surface, p = r_s q / ||q||_lam for the paper's object and
p = q / F(q) for a general super-ellipsoid (the surface is star-shaped about its centre,
docs/model.md "The object"), then placed at x = c + R p.
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from .shape import superellipsoid_F

__all__ = ["object_surface"]


def _cube_grid(n: int) -> Tuple[np.ndarray, np.ndarray]:
    """Integer points (-n..n in steps of 2) of the cube's surface and its outward triangles."""
    keys, faces = [], []
    ticks = np.arange(-n, n + 1, 2)
    a, b = np.meshgrid(ticks, ticks, indexing="ij")
    m = len(ticks)
    index = np.arange(m * m).reshape(m, m)
    quads = np.stack([index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]], axis=-1).reshape(-1, 4)
    for axis in range(3):
        for sign in (-1, 1):
            points = np.empty((m * m, 3), dtype=np.int64)
            others = [k for k in range(3) if k != axis]
            points[:, axis] = sign * n
            points[:, others[0]] = a.ravel()
            points[:, others[1]] = b.ravel()
            base = sum(len(k) for k in keys)
            keys.append(points)
            tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]) + base
            faces.append(tri)
    points = np.concatenate(keys)
    faces = np.concatenate(faces)
    # the cube's edges and corners belong to two or three faces: one vertex each
    unique, inverse = np.unique(points, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)[faces]


def object_surface(lam: int, r_s: float, centre, R, n: int = 12, shape=None) -> Tuple[np.ndarray, np.ndarray]:
    """The closed, outward-oriented surface of the object (the paper's ``|p|_lam = r_s``, or the
    super-ellipsoid ``shape``) at a pose.

    Parameters
    ----------
    lam : int
        The shape exponent λ (even, 2 for the sphere).
    r_s : float
        The object size (length units).
    centre : array_like, shape (3,)
        The object's centre c.
    R : array_like, shape (3, 3)
        Its orientation; column k is the body axis N_k.
    n : int, optional
        Grid intervals along each edge of the cube (default 12: 864 vertices, 1728 triangles).
    shape : tuple, optional
        ``(axes, lam_h, lam_v)`` of a general super-ellipsoid (:attr:`sqfilm.Config.shape`); then
        ``p = q / F(q)`` and ``lam``, ``r_s`` are not used.

    Returns
    -------
    vertices : ndarray, shape (6 n^2 + 2, 3)
        Points on the surface, ``x = c + R p`` with ``||p||_lam = r_s``.
    faces : ndarray of int64, shape (12 n^2, 3)
        Triangles, counter-clockwise seen from outside (normals point out of the object).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if isinstance(lam, bool) or not isinstance(lam, (int, np.integer)) or lam < 2 or lam % 2:
        raise ValueError(f"lam must be an even integer >= 2, got {lam!r}")
    keys, faces = _cube_grid(int(n))
    q = np.tan(0.25 * math.pi * keys / n)  # equal-angle: exactly +-1 on the cube's edges
    # the lam-norm by its largest component first (|q|^lam for lam = 40 stays in range)
    if shape is not None:
        p = q / superellipsoid_F(q, *shape)[:, None]
    else:
        top = np.abs(q).max(axis=1)
        norm = top * np.sum((np.abs(q) / top[:, None]) ** lam, axis=1) ** (1.0 / lam)
        p = r_s * q / norm[:, None]
    # outward: the cube's triangles turn either way by face; the surface is star-shaped about its
    # centre, so a triangle faces out when its normal points away from the centre
    a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) < 0
    faces[inward] = faces[inward][:, [0, 2, 1]]
    vertices = np.asarray(centre, dtype=float)[None, :] + p @ np.asarray(R, dtype=float).T
    return vertices, faces.astype(np.int64)
