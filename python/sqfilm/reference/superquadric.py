"""The object, Barr's super-ellipsoid: level function and normal, volume (closed form and an
independent cube-map quadrature), support function and a closed cube-sphere triangulation of its
surface.

Body coordinates p = R^T (x - c) (the columns of R are the body axes); surface F(p) = 1 with
``F = ((|p1/a|^lam_h + |p2/b|^lam_h)^(lam_v/lam_h) + |p3/c|^lam_v)^(1/lam_v)``, degree-one
homogeneous.  The level set is ``phi = N(p) - s`` with ``N = s F`` and the length ``s`` of
:class:`Shape` (``r_s`` for the paper's family ``||p||_lam = r_s``, ``(abc)^(1/3)`` otherwise).

Every function takes the shape as ``(lam, r_s)``: the paper's even exponent and size, or a
:class:`Shape` as ``lam`` (``r_s`` is then unused: pass None).
"""
from __future__ import annotations

import math
from typing import NamedTuple, Tuple

import numpy as np

from ..core.rotations import rotation_x, rotation_y, rotation_z, rotation_zyx  # noqa: F401 (re-exported)


def _check_lam(lam):
    if lam < 2 or int(lam) != lam or int(lam) % 2:
        raise ValueError(f"lam must be an even integer >= 2, got {lam!r}")
    return int(lam)


class Shape(NamedTuple):
    """A super-ellipsoid: semi-axes ``(a, b, c)`` and exponents ``lam_h``, ``lam_v`` (>= 2)."""

    axes: Tuple[float, float, float]
    lam_h: float
    lam_v: float

    @classmethod
    def paper(cls, lam, r_s=1.0):
        """The paper's object ``||p||_lam = r_s``.

        Parameters
        ----------
        lam : int
            The even exponent.
        r_s : float, optional
            The size.

        Returns
        -------
        Shape
            ``a = b = c = r_s``, ``lam_h = lam_v = lam``.
        """
        lam = _check_lam(lam)
        return cls((float(r_s),) * 3, float(lam), float(lam))

    @property
    def paper_lam(self):
        """The paper's exponent (int) for ``a = b = c`` and ``lam_h = lam_v`` even, else 0."""
        a, b, c = self.axes
        lam = self.lam_h
        if a == b == c and lam == self.lam_v and lam == int(lam) and int(lam) % 2 == 0:
            return int(lam)
        return 0

    @property
    def scale(self):
        """The level set's length s: ``r_s`` for the paper's family, ``(abc)^(1/3)`` otherwise."""
        a, b, c = self.axes
        return float(a) if self.paper_lam else float(np.cbrt(a * b * c))


def as_shape(lam, r_s=None):
    """The :class:`Shape` of a ``(lam, r_s)`` argument pair (see the module docstring).

    Parameters
    ----------
    lam : int or Shape
        The paper's exponent, or a shape.
    r_s : float or None
        The paper's size (unused for a Shape).

    Returns
    -------
    Shape
        The shape.
    """
    if isinstance(lam, Shape):
        return lam
    return Shape.paper(lam, 1.0 if r_s is None else r_s)


def _norm2(x, y, q):
    """||(x, y)||_q elementwise for x, y >= 0, by the larger first."""
    m = np.maximum(x, y)
    safe = np.where(m > 0, m, 1.0)
    return np.where(m > 0, safe * ((x / safe) ** q + (y / safe) ** q) ** (1.0 / q), 0.0)


def shape_norm(p, shape):
    """N(p) = s F(p) along the last axis (``||p||_lam`` for the paper's family).

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Body-frame vectors.
    shape : Shape
        The object.

    Returns
    -------
    ndarray, shape (...)
        N(p).
    """
    if shape.paper_lam:
        return lam_norm(p, shape.paper_lam)
    q = np.abs(np.asarray(p, dtype=float)) / np.asarray(shape.axes, dtype=float)
    H = _norm2(q[..., 0], q[..., 1], shape.lam_h)
    return shape.scale * _norm2(H, q[..., 2], shape.lam_v)


def shape_norm_gradient(p, shape):
    """grad N(p) in the body frame, shape like p (the chain rule through ``H = ||(q1, q2)||_lam_h``:
    ``dF/dq_i = (H/F)^(lam_v-1) sgn q_i |q_i/H|^(lam_h-1)`` for i = 1, 2 and
    ``sgn q3 |q3/F|^(lam_v-1)``, q = (p1/a, p2/b, p3/c)).

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Body-frame vectors (not 0).
    shape : Shape
        The object.

    Returns
    -------
    ndarray, shape (..., 3)
        The gradient.
    """
    p = np.asarray(p, dtype=float)
    if shape.paper_lam:
        lam = shape.paper_lam
        nrm = lam_norm(p, lam)[..., None]
        return np.sign(p) * (np.abs(p) / nrm) ** (lam - 1)
    ax = np.asarray(shape.axes, dtype=float)
    q = p / ax
    lh, lv = shape.lam_h, shape.lam_v
    H = _norm2(np.abs(q[..., 0]), np.abs(q[..., 1]), lh)
    F = _norm2(H, np.abs(q[..., 2]), lv)
    Hs = np.where(H > 0, H, 1.0)[..., None]
    yh = np.where((H > 0)[..., None], q[..., :2] / Hs, np.array([1.0, 0.0]))
    g = np.empty_like(q)
    g[..., :2] = ((H / F) ** (lv - 1))[..., None] * np.sign(yh) * np.abs(yh) ** (lh - 1)
    g[..., 2] = np.sign(q[..., 2]) * (np.abs(q[..., 2]) / F) ** (lv - 1)
    return shape.scale * g / ax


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
    """phi(x) = N(R^T (x - c)) - s (negative inside; ``||p||_lam - r_s`` for the paper's family).

    Parameters
    ----------
    x : array_like, shape (..., 3)
        Points in world coordinates.
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
    c : array_like, shape (3,)
        The object's centre.
    R : array_like, shape (3, 3)
        Its orientation.

    Returns
    -------
    ndarray, shape (...)
        phi(x).
    """
    shape = as_shape(lam, r_s)
    p = (np.asarray(x, dtype=float) - np.asarray(c, dtype=float)) @ np.asarray(R, dtype=float)
    return shape_norm(p, shape) - shape.scale


def level_gradient(x, lam, r_s, c, R):
    """grad phi(x) in world coordinates, shape like x.

    Parameters
    ----------
    x : array_like, shape (..., 3)
        Points in world coordinates.
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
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
    return shape_norm_gradient(p, as_shape(lam, r_s)) @ R.T


def outward_normal(x, lam, r_s, c, R):
    """Unit outward normal ``n = grad phi / |grad phi|`` at x (any point, not only on the surface).

    Parameters
    ----------
    x : array_like, shape (..., 3)
        Points in world coordinates.
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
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
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float, optional
        The size.

    Returns
    -------
    float
        The volume.
    """
    lam = _check_lam(lam)
    return 8.0 * math.gamma(1.0 + 1.0 / lam) ** 3 / math.gamma(1.0 + 3.0 / lam) * r_s ** 3


def superellipsoid_volume(axes, lam_h, lam_v):
    """Closed form ``abc A(lam_h) B(lam_v)``: the area ``A = 4 Gamma(1+1/lh)^2 / Gamma(1+2/lh)`` of
    the unit super-ellipse ``|u|^lh + |v|^lh <= 1`` (scaled by ``r^2`` at section radius r) times
    ``int_{-1}^{1} (1 - |t|^lv)^(2/lv) dt = 2 Gamma(1+1/lv) Gamma(1+2/lv) / Gamma(1+3/lv)`` (a Beta
    function, by ``s = t^lv``).

    Parameters
    ----------
    axes : array_like, shape (3,)
        The semi-axes.
    lam_h, lam_v : float
        The exponents.

    Returns
    -------
    float
        The volume.
    """
    a, b, c = (float(v) for v in axes)
    g = math.gamma
    area = 4.0 * g(1.0 + 1.0 / lam_h) ** 2 / g(1.0 + 2.0 / lam_h)
    height = 2.0 * g(1.0 + 1.0 / lam_v) * g(1.0 + 2.0 / lam_v) / g(1.0 + 3.0 / lam_v)
    return a * b * c * area * height


def superellipsoid_volume_slices(axes, lam_h, lam_v, n=64, panels=16):
    """Volume by an independent quadrature: ``8 int_0^a int_0^b z(x, y) dy dx`` over the quarter of
    the base super-ellipse, ``z = c (1 - (|x/a|^lh + |y/b|^lh)^(lv/lh))^(1/lv)``.  Both the base's
    edge ``y_max(x)`` and z vanish like a root at the rim, so each variable is substituted
    ``x = a (1 - (1-u)^k)`` (k = 4, a zero of order k-1 of dx/du at the rim) before composite
    Gauss-Legendre panels (``panels`` of ``n`` nodes per direction).

    Parameters
    ----------
    axes : array_like, shape (3,)
        The semi-axes.
    lam_h, lam_v : float
        The exponents.
    n, panels : int, optional
        Nodes per panel and panels per direction.

    Returns
    -------
    float
        The volume.
    """
    a, b, c = (float(v) for v in axes)
    g, w = np.polynomial.legendre.leggauss(n)
    edges = np.linspace(0.0, 1.0, panels + 1)
    u = np.concatenate([0.5 * (hi - lo) * g + 0.5 * (lo + hi) for lo, hi in zip(edges[:-1], edges[1:])])
    wu = np.concatenate([0.5 * (hi - lo) * w for lo, hi in zip(edges[:-1], edges[1:])])
    k = 4.0
    t = 1.0 - (1.0 - u) ** k  # in [0, 1), dense at 1
    dt = k * (1.0 - u) ** (k - 1.0)
    X = t  # x / a
    Ymax = (1.0 - X ** lam_h) ** (1.0 / lam_h)  # y_max / b
    Y = Ymax[:, None] * t[None, :]
    Hl = X[:, None] ** lam_h + Y ** lam_h
    Z = np.clip(1.0 - np.clip(Hl, 0.0, 1.0) ** (lam_v / lam_h), 0.0, None) ** (1.0 / lam_v)
    inner = (Z * (wu * dt)[None, :]).sum(axis=1) * Ymax
    return 8.0 * a * b * c * float((inner * wu * dt).sum())


def support_function(lam, r_s, R, v):
    """h(v) = max over the object of v.(x - c): the nested dual norm
    ``||( ||(a w1, b w2)||_{lh*}, c |w3| )||_{lv*}``, ``w = R^T v``, ``q* = q/(q-1)``.

    Parameters
    ----------
    lam : int or Shape
        The paper's exponent, or the shape.
    r_s : float or None
        The paper's size.
    R : array_like, shape (3, 3)
        The orientation.
    v : array_like, shape (3,)
        The direction (any length).

    Returns
    -------
    float
        The support value.
    """
    shape = as_shape(lam, r_s)
    w = np.abs(np.asarray(v, dtype=float) @ np.asarray(R, dtype=float)) * np.asarray(shape.axes, dtype=float)
    eh, ev = shape.lam_h / (shape.lam_h - 1.0), shape.lam_v / (shape.lam_v - 1.0)
    return float(_norm2(_norm2(w[0], w[1], eh), w[2], ev))


def surface_parametrisation(shape, theta, phi):
    """Points of the body-frame surface in the positive octant, ``theta, phi`` in [0, pi/2]:
    ``p = (a C(theta)^(2/lh) C(phi)^(2/lv), b S(theta)^(2/lh) C(phi)^(2/lv), c S(phi)^(2/lv))``
    (C = cos, S = sin; then F(p) = 1 by cos^2 + sin^2 = 1 at both levels).

    Parameters
    ----------
    shape : Shape
        The object.
    theta, phi : array_like
        The angles (broadcast together).

    Returns
    -------
    ndarray, shape (..., 3)
        The points.
    """
    a, b, c = shape.axes
    ct, st = np.abs(np.cos(theta)), np.abs(np.sin(theta))
    cp, sp = np.abs(np.cos(phi)), np.abs(np.sin(phi))
    eh, ev = 2.0 / shape.lam_h, 2.0 / shape.lam_v
    r = cp ** ev
    return np.stack(np.broadcast_arrays(a * ct ** eh * r, b * st ** eh * r, c * sp ** ev), axis=-1)


def maximise_on_surface(shape, f, grid=200, rounds=6):
    """max of a function ``f(p)`` (vectorised over (..., 3) body points) over the surface's positive
    octant, by a grid in (theta, phi) refined around the best point ``rounds`` times.  An
    optimiser independent of the closed forms (slow), for checking them.

    Parameters
    ----------
    shape : Shape
        The object.
    f : callable
        (..., 3) -> (...).
    grid : int, optional
        Points per angle and round.
    rounds : int, optional
        Refinements.

    Returns
    -------
    float
        The maximum found.
    """
    lo_t, hi_t, lo_p, hi_p = 0.0, 0.5 * np.pi, 0.0, 0.5 * np.pi
    best = -np.inf
    for _ in range(rounds + 1):
        T, P = np.meshgrid(np.linspace(lo_t, hi_t, grid), np.linspace(lo_p, hi_p, grid), indexing="ij")
        vals = f(surface_parametrisation(shape, T, P))
        i, j = np.unravel_index(np.argmax(vals), vals.shape)
        best = max(best, float(vals[i, j]))
        dt, dp = 2.0 * (hi_t - lo_t) / grid, 2.0 * (hi_p - lo_p) / grid
        lo_t, hi_t = max(0.0, T[i, j] - dt), min(0.5 * np.pi, T[i, j] + dt)
        lo_p, hi_p = max(0.0, P[i, j] - dp), min(0.5 * np.pi, P[i, j] + dp)
    return best


def superquadric_volume_numeric(lam, r_s=1.0, n=24, panels=8):
    """Volume by an independent quadrature of the cone volume over the cube map.

    On the cube face u = (1, s, t) the volume element of the cone from the centre is
    ``r_s^3/3 ds dt / (1 + |s|^lam + |t|^lam)^(3/lam)``.  The integrand is even in s and t, so the
    face integral is 4x the integral over [0,1]^2, done with ``panels`` x ``panels`` Gauss-Legendre
    panels of ``n`` x ``n`` nodes; the 6 faces are equal by symmetry.

    Parameters
    ----------
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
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
    lam : int or Shape
        The paper's even exponent, or the shape (:class:`~sqfilm.reference.superquadric.Shape`).
    r_s : float or None
        The paper's object size (unused for a Shape).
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
    shape = as_shape(lam, r_s)
    Q, F = cube_sphere(n)
    P = shape.scale * Q / shape_norm(Q, shape)[:, None]
    X = np.asarray(c, dtype=float)[None, :] + P @ np.asarray(R, dtype=float).T
    return X, F


def radial_point(lam, r_s, c, R, U):
    """Surface points ``x = c + rho(u) u/|u|`` along directions U (k, 3) from the centre, with the
    closed-form radial function rho(u) = s / N(R^T u) for unit u (``r_s / ||R^T u||_lam``).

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
    U : array_like, shape (k, 3)
        Directions from the centre (any length).

    Returns
    -------
    ndarray, shape (k, 3)
        The surface points.
    """
    U = np.atleast_2d(np.asarray(U, dtype=float))
    U = U / np.linalg.norm(U, axis=1)[:, None]
    shape = as_shape(lam, r_s)
    rho = shape.scale / shape_norm(U @ np.asarray(R, dtype=float), shape)
    return np.asarray(c, dtype=float)[None, :] + rho[:, None] * U


def project(lam, r_s, c, R, X, tol=1e-15):
    """Points of the surface near X (k, 3): Newton on phi along grad phi from each point (from its
    radial projection first when ``|phi| > 0.1 s``), the C++ SuperQuadric::project rule.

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
    X : array_like, shape (k, 3)
        The points.
    tol : float, optional
        Newton's tolerance on ``|phi|`` relative to r_s.

    Returns
    -------
    ndarray, shape (k, 3)
        The points on the surface.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float)).copy()
    c = np.asarray(c, dtype=float)
    s = as_shape(lam, r_s).scale
    phi = level(X, lam, r_s, c, R)
    far = np.abs(phi) > 0.1 * s
    if far.any():
        X[far] = radial_point(lam, r_s, c, R, X[far] - c)
        phi = level(X, lam, r_s, c, R)
    for _ in range(50):
        active = np.abs(phi) > tol * s
        if not active.any():
            break
        g = level_gradient(X[active], lam, r_s, c, R)
        X[active] -= (phi[active] / (g * g).sum(axis=1))[:, None] * g
        phi = level(X, lam, r_s, c, R)
    return X
