"""The leading error of a piecewise-linear surface (numpy twin of the C++ interpolation_error).

Over a triangle T of a mesh whose vertices lie on a smooth surface, the surface's height above
T's plane is, to second order, the quadratic q_T that vanishes at T's vertices and passes
through the three vertices opposite T across its edges.  The discrete Lagrangian A_h - mu V_h of
the mesh exceeds the smooth surface's by ``sum_T 1/2 int_T |grad q_T|^2`` to leading order; this
module computes that sum with plain linear algebra per face (a 3 x 3 solve for q_T's second
differences, and the integral from the barycentric gradients).
"""
from __future__ import annotations

import numpy as np

__all__ = ["face_opposite_vertices", "interpolation_excess", "quadratic_excess_exact"]

# edge k faces corner k; its end points are corners PAIRS[k]
PAIRS = ((1, 2), (2, 0), (0, 1))


def face_opposite_vertices(F):
    """(m, 3): for face k and corner j, the vertex across the edge (F[k, j+1], F[k, j+2]), or -1
    on a boundary edge (a dictionary of directed edges).

    Parameters
    ----------
    F : array_like, shape (m, 3)
        Consistently oriented faces.

    Returns
    -------
    ndarray of int, shape (m, 3)
        The opposite vertices.
    """
    F = np.asarray(F)
    owner = {}
    for k, f in enumerate(F):
        for j in range(3):
            owner[(int(f[(j + 1) % 3]), int(f[(j + 2) % 3]))] = (k, j)
    opp = -np.ones(F.shape, dtype=int)
    for k, f in enumerate(F):
        for j in range(3):
            other = owner.get((int(f[(j + 2) % 3]), int(f[(j + 1) % 3])))
            if other is not None:
                opp[k, j] = F[other[0], other[1]]
    return opp


def _frame(v):
    e1 = v[1] - v[0]
    e1 = e1 / np.linalg.norm(e1)
    n = np.cross(v[1] - v[0], v[2] - v[0])
    n = n / np.linalg.norm(n)
    return e1, np.cross(n, e1), n


def _grad_integral(P2, beta):
    """1/2 int_T |grad q|^2 for q = -1/2 sum_k beta_k l_i l_j on the planar triangle P2 (3, 2),
    with int l_a l_b = area (1 + delta_ab) / 12."""
    M = np.c_[P2, np.ones(3)]
    g = np.linalg.inv(M)[:2, :].T  # row i: grad l_i
    d1, d2 = P2[1] - P2[0], P2[2] - P2[0]
    area = 0.5 * abs(d1[0] * d2[1] - d1[1] * d2[0])

    def I(a, b):
        return area * (2.0 if a == b else 1.0) / 12.0

    G = np.zeros((3, 3))
    for k, (i, j) in enumerate(PAIRS):
        for l, (p, q) in enumerate(PAIRS):
            G[k, l] = (I(i, p) * g[j] @ g[q] + I(i, q) * g[j] @ g[p] + I(j, p) * g[i] @ g[q]
                       + I(j, q) * g[i] @ g[p])
    return 0.125 * beta @ G @ beta


def interpolation_excess(X, F, opposite=None, det_tol=1e-6, fade=0.02):
    """(total, per_face): per face ``1/2 int_T |grad q_T|^2``, zero for faces with a boundary edge
    and for faces whose 3 x 3 fit is singular (rho = ``|det A|`` over the product of the row sums of
    ``|A|`` at most ``det_tol``), times ``1 / (1 + (fade / rho)^8)`` (the C++ rule: where the six
    points leave the quadratic nearly undetermined, the term grows as 1/rho^2 and is faded out).

    Parameters
    ----------
    X : array_like, shape (n, 3)
        The vertices.
    F : array_like, shape (m, 3)
        The faces.
    opposite : array_like, shape (m, 3), optional
        :func:`face_opposite_vertices` of F (computed when not given).
    det_tol : float, optional
        The conditioning below which a face's term is zero.
    fade : float, optional
        The conditioning at which a face's term is halved (0: no fade).

    Returns
    -------
    total : float
        The estimated excess [L^2].
    per_face : ndarray, shape (m,)
        Its terms.
    """
    if not (np.isfinite(fade) and fade >= 0):
        raise ValueError(f"fade must be finite and >= 0, got {fade}")
    X = np.asarray(X, dtype=float)
    F = np.asarray(F)
    opp = face_opposite_vertices(F) if opposite is None else np.asarray(opposite)
    out = np.zeros(len(F))
    for k in range(len(F)):
        if (opp[k] < 0).any():
            continue
        v = X[F[k]]
        e1, e2, n = _frame(v)
        P2 = np.c_[(v - v[0]) @ e1, (v - v[0]) @ e2]
        Minv = np.linalg.inv(np.c_[P2, np.ones(3)])
        A = np.zeros((3, 3))
        h = np.zeros(3)
        for r in range(3):
            d = X[opp[k, r]] - v[0]
            lam = np.array([d @ e1, d @ e2, 1.0]) @ Minv
            for m, (i, j) in enumerate(PAIRS):
                A[r, m] = -0.5 * lam[i] * lam[j]
            h[r] = d @ n
        det, scale = abs(np.linalg.det(A)), np.prod(np.abs(A).sum(axis=1))
        if not det > det_tol * scale:
            continue
        out[k] = _grad_integral(P2, np.linalg.solve(A, h)) / (1.0 + (fade * scale / det) ** 8)
    return out.sum(), out


def quadratic_excess_exact(P2, K, n=64):
    """``1/2 int_T |grad(q - I q)|^2`` for the quadratic q(x) = 1/2 x^T K x over the planar triangle
    P2 (3, 2), by an n x n midpoint rule on the barycentric grid (independent of the formulas
    above; error O(1/n^2)).

    Parameters
    ----------
    P2 : array_like, shape (3, 2)
        The triangle's corners in its plane.
    K : array_like, shape (2, 2)
        The quadratic's Hessian.
    n : int, optional
        Midpoint-rule cells per side.

    Returns
    -------
    float
        The integral.
    """
    P2 = np.asarray(P2, dtype=float)
    K = np.asarray(K, dtype=float)
    qv = 0.5 * np.einsum("ij,jk,ik->i", P2, K, P2)
    coef = np.linalg.solve(np.c_[P2, np.ones(3)], qv)
    gI = coef[:2]
    pts = []
    for i in range(n):
        for j in range(n - i):
            pts.append(((i + 1 / 3) / n, (j + 1 / 3) / n))
            if i + j < n - 1:
                pts.append(((i + 2 / 3) / n, (j + 2 / 3) / n))
    B = np.array(pts)
    lam = np.c_[1 - B.sum(axis=1), B]
    x = lam @ P2
    d1, d2 = P2[1] - P2[0], P2[2] - P2[0]
    area = 0.5 * abs(d1[0] * d2[1] - d1[1] * d2[0])
    return 0.5 * (((x @ K.T) - gI) ** 2).sum(axis=1).mean() * area
