"""Integrals over S_lower, the part of the object's surface below the contact loop, by the
paper's facet sums on a fine triangulation, plus the cap column volume and the network force.

The loop (m, 3) lies on the object surface, ordered counter-clockwise seen from the upper side:
n_up = normalize(sum_i a_i x a_{i+1}), a_i = loop_i - c.  S_lower is the set of surface points
whose direction u from c lies in the spherical polygon (great-circle arcs between consecutive
loop directions) that does not contain n_up.  Its boundary is where the planes through
(c, a_i, a_{i+1}) cut the surface, so the cone from c over S_lower has planar sides.  On the
lower side of arc i, N_i . u < 0 with N_i = a_i x a_{i+1}.
"""
from __future__ import annotations

import numpy as np

from .film import film_column_volume
from .superquadric import as_shape, outward_normal, project, radial_point, shape_norm, triangulate_superquadric

# Tiny fixed tilt of the crossing-test target, so that the arc u -> n_ref never runs exactly
# through a loop vertex or is antipodal to a mesh vertex (both happen for symmetric meshes).
_TILT = np.array([1.234567e-4, -0.7654321e-4, 0.0])


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


class _Loop:
    """Pre-computed arc data of a loop around centre c."""

    def __init__(self, c, loop):
        self.c = np.asarray(c, dtype=float)
        loop = np.asarray(loop, dtype=float)
        if loop.ndim != 2 or loop.shape[1] != 3 or len(loop) < 3:
            raise ValueError("loop must be an (m, 3) array with m >= 3")
        self.a = loop - self.c
        self.b = np.roll(self.a, -1, axis=0)
        self.N = np.cross(self.a, self.b)
        self.Nhat = _unit(self.N)
        self.n_up = _unit(self.N.sum(axis=0))
        tilt = _TILT - (_TILT @ self.n_up) * self.n_up
        self.n_ref = _unit(self.n_up + tilt)
        self.K = np.cross(self.N, self.a + self.b)
        self.Nn = self.N @ self.n_ref
        # in-plane frame of each arc: a_i at angle 0, a_{i+1} at angle theta_i in (0, pi)
        self.e1 = _unit(self.a)
        self.e2 = np.cross(self.Nhat, self.e1)
        self.theta = np.arctan2(np.einsum("ij,ij->i", self.b, self.e2),
                                np.einsum("ij,ij->i", self.b, self.e1))

    def is_lower(self, U, chunk=4096):
        """Bool per direction (rows of U, from c, any length): odd number of crossings of the
        great-circle arc u -> n_ref with the loop arcs."""
        U = _unit(np.atleast_2d(U))
        out = np.empty(len(U), dtype=bool)
        for s in range(0, len(U), chunk):
            u = U[s:s + chunk]
            Nu = u @ self.N.T                       # side of u w.r.t. plane i
            c1 = (Nu > 0) != (self.Nn > 0)[None, :]
            M = np.cross(u, self.n_ref)             # normal of the plane (u, n_ref)
            c2 = (M @ self.a.T > 0) != (M @ self.b.T > 0)
            # the two great circles meet at +-L, L = N x M; both arcs must contain the same one:
            # sign(L.(u+n_ref)) = sign(N.n_ref) given c1, and L.(a+b) = -M.K
            c3 = (self.Nn[None, :] > 0) == (-(M @ self.K.T) > 0)
            out[s:s + chunk] = ((c1 & c2 & c3).sum(axis=1) % 2) == 1
        return out


def _polygon_integrals(P, n_hat, c):
    """(9,) [cone, vector area (3), moment (3), z content, area] of a planar polygon P (k, 3)
    whose plane has unit normal n_hat; signed w.r.t. n_hat (fan from P[0])."""
    out = np.zeros(9)
    if len(P) < 3:
        return out
    p0 = P[0]
    d1 = P[1:-1] - p0
    d2 = P[2:] - p0
    a = 0.5 * np.cross(d1, d2) @ n_hat
    A = a.sum()
    if A == 0.0:
        return out
    xbar = (a[:, None] * (p0 + P[1:-1] + P[2:]) / 3.0).sum(axis=0) / A
    r = xbar - c
    out[0] = A * (r @ n_hat) / 3.0
    out[1:4] = A * n_hat
    out[4:7] = A * np.cross(r, n_hat)
    out[7] = A * xbar[2] * n_hat[2]
    out[8] = A
    return out


def _clip(P, nrm, c, keep_negative=True):
    """Sutherland-Hodgman clip of polygon P by the plane through c with normal nrm, keeping
    nrm.(x - c) <= 0 (or >= 0)."""
    s = (P - c) @ nrm
    if not keep_negative:
        s = -s
    out = []
    k = len(P)
    for j in range(k):
        p, q = P[j], P[(j + 1) % k]
        sp, sq = s[j], s[(j + 1) % k]
        if sp <= 0:
            out.append(p)
        if (sp <= 0) != (sq <= 0):
            t = sp / (sp - sq)
            out.append(p + t * (q - p))
    return np.array(out).reshape(-1, 3)


def _pair_hits(lp, V, i_idx):
    """For pairs (triangle V[p] given relative to c, arc i_idx[p]): does the cut of the arc's
    plane with the triangle overlap the arc itself (the planar sector between a_i, a_{i+1})?"""
    if len(i_idx) == 0:
        return np.zeros(0, dtype=bool)
    s = np.einsum("pkj,pj->pk", V, lp.Nhat[i_idx])
    pos = s > 0
    strad = (pos[:, 0] != pos[:, 1]) | (pos[:, 1] != pos[:, 2])
    angs = []
    valid = []
    for ea, eb in ((0, 1), (1, 2), (2, 0)):
        ok = pos[:, ea] != pos[:, eb]
        den = np.where(ok, s[:, ea] - s[:, eb], 1.0)
        t = np.where(ok, s[:, ea] / den, 0.0)
        Q = V[:, ea] + t[:, None] * (V[:, eb] - V[:, ea])
        angs.append(np.arctan2(np.einsum("pj,pj->p", Q, lp.e2[i_idx]),
                               np.einsum("pj,pj->p", Q, lp.e1[i_idx])))
        valid.append(ok)
    angs = np.array(angs).T
    valid = np.array(valid).T
    # the two crossing edges: first and last valid one
    first = np.argmax(valid, axis=1)
    last = 2 - np.argmax(valid[:, ::-1], axis=1)
    rows = np.arange(len(angs))
    al1 = angs[rows, first]
    al2 = angs[rows, last]
    d = np.angle(np.exp(1j * (al2 - al1)))
    lo = al1 + np.minimum(0.0, d)
    hi = al1 + np.maximum(0.0, d)
    th = lp.theta[i_idx]
    tol = 1e-12
    hit = np.zeros(len(lo), dtype=bool)
    for k in (-1, 0, 1):
        sh = 2.0 * np.pi * k
        hit |= (lo + sh <= th + tol) & (hi + sh >= -tol)
    return hit & strad


def _facet_arc_crossings(lp, X, F):
    """Sparse (facet, arc) pairs where the arc's boundary curve runs through the facet."""
    S = (X - lp.c) @ lp.Nhat.T > 0                     # (nv, m) side of each vertex
    strad = (S[F[:, 0]] != S[F[:, 1]]) | (S[F[:, 1]] != S[F[:, 2]])
    f_idx, i_idx = np.nonzero(strad)
    hit = _pair_hits(lp, X[F[f_idx]] - lp.c, i_idx)
    return f_idx[hit], i_idx[hit]


def _consecutive(arcs, m):
    """(prev, nxt) if the two arcs are consecutive in the loop, else None."""
    i, j = arcs
    if (j - i) % m == 1:
        return i, j
    if (i - j) % m == 1:
        return j, i
    return None


def _cut_facet(lp, T, nh, arcs, depth, stats):
    """Integrals (9,) of the lower part of the planar triangle T (3, 3), candidate arcs ``arcs``.

    One crossing arc: exact half-space clip.  Two consecutive arcs: exact corner (intersection of
    the two lower half-spaces at a convex corner of S_lower, complement of the intersection of
    the upper ones at a reflex corner).  Otherwise split T into 4 and recurse; at the depth limit
    classify by centroid (counted in stats['n_fallback'])."""
    c = lp.c
    arcs = np.asarray(sorted(arcs), dtype=np.int64)
    if len(arcs):
        hit = _pair_hits(lp, np.repeat((T - c)[None], len(arcs), axis=0), arcs)
        arcs = arcs[hit]
    if len(arcs) == 0:
        low = lp.is_lower((T.mean(axis=0) - c)[None])[0]
        return _polygon_integrals(T, nh, c) if low else np.zeros(9)
    if len(arcs) == 1:
        return _polygon_integrals(_clip(T, lp.Nhat[arcs[0]], c, True), nh, c)
    if len(arcs) == 2:
        pn = _consecutive(arcs.tolist(), len(lp.a))
        if pn is not None:
            prev, nxt = pn
            if lp.N[prev] @ lp.b[nxt] > 0:       # loop turns left: upper convex, lower reflex
                P = _clip(T, lp.Nhat[prev], c, False)
                P = _clip(P, lp.Nhat[nxt], c, False) if len(P) else P
                return _polygon_integrals(T, nh, c) - _polygon_integrals(P, nh, c)
            P = _clip(T, lp.Nhat[prev], c, True)
            P = _clip(P, lp.Nhat[nxt], c, True) if len(P) else P
            return _polygon_integrals(P, nh, c)
    if depth <= 0:
        stats["n_fallback"] += 1
        low = lp.is_lower((T.mean(axis=0) - c)[None])[0]
        return _polygon_integrals(T, nh, c) if low else np.zeros(9)
    stats["n_split"] += 1
    m01, m12, m20 = 0.5 * (T[0] + T[1]), 0.5 * (T[1] + T[2]), 0.5 * (T[2] + T[0])
    out = np.zeros(9)
    for sub in ((T[0], m01, m20), (m01, T[1], m12), (m20, m12, T[2]), (m01, m12, m20)):
        out += _cut_facet(lp, np.array(sub), nh, arcs, depth - 1, stats)
    return out


def loop_integrals_facets(lam, r_s, c, R, loop, n, return_info=False, max_depth=10):
    """Facet sums over triangulate_superquadric(lam, r_s, c, R, n) clipped to S_lower.

    Returns a dict with ``cone_volume_lower`` = sum (1/3)(x_k - c).n_k A_k,
    ``vector_area_lower`` = sum A_k n_k, ``moment_lower`` = sum A_k (x_k - c) x n_k and
    ``z_content_lower`` = sum A_k z_k n_k[2], and ``area_lower`` = sum A_k (x_k centroid of the clipped facet, n_k its unit
    outward normal, A_k its area).  Facets cut by one arc plane are clipped exactly by it
    (Sutherland-Hodgman); facets cut by two consecutive arcs are clipped exactly by the corner
    (intersection of the two lower half-spaces at a convex corner of S_lower, complement of the
    intersection of the upper ones at a reflex corner); a facet cut by more arcs (a loop finer
    than the facets) is split into 4 recursively (``n_split``) until each piece is one of these
    cases; at ``max_depth`` a piece is classified by its centroid (``n_fallback``, should be 0).
    ``return_info=True`` adds these counters.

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
    loop : ndarray, shape (k, 3)
        The contact loop's points on the object, in order.
    n : int
        The cube-sphere resolution (12 n^2 facets).
    return_info : bool, optional
        Whether to add the clipping counters to the dict.
    max_depth : int, optional
        The deepest subdivision of a facet the loop crosses.

    Returns
    -------
    dict
        The integrals (and, with ``return_info``, the counters).
    """
    c = np.asarray(c, dtype=float)
    X, F = triangulate_superquadric(lam, r_s, c, R, n)
    lp = _Loop(c, loop)
    m = len(lp.a)
    x1, x2, x3 = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    Av = 0.5 * np.cross(x2 - x1, x3 - x1)
    xbar = (x1 + x2 + x3) / 3.0
    per = np.empty((len(F), 9))
    per[:, 0] = np.einsum("ij,ij->i", xbar - c, Av) / 3.0
    per[:, 1:4] = Av
    per[:, 4:7] = np.cross(xbar - c, Av)
    per[:, 7] = xbar[:, 2] * Av[:, 2]
    per[:, 8] = np.linalg.norm(Av, axis=1)

    f_idx, i_idx = _facet_arc_crossings(lp, X, F)
    cut = np.zeros(len(F), dtype=bool)
    cut[f_idx] = True
    lower = lp.is_lower(xbar - c)
    total = per[lower & ~cut].sum(axis=0)

    arcs_of = {}
    for f, i in zip(f_idx.tolist(), i_idx.tolist()):
        arcs_of.setdefault(f, []).append(i)
    stats = {"n_fallback": 0, "n_split": 0}
    for f, arcs in arcs_of.items():
        total += _cut_facet(lp, X[F[f]], _unit(Av[f]), arcs, max_depth, stats)
    res = {
        "cone_volume_lower": float(total[0]),
        "vector_area_lower": total[1:4].copy(),
        "moment_lower": total[4:7].copy(),
        "z_content_lower": float(total[7]),
        "area_lower": float(total[8]),
    }
    if return_info:
        res["n_cut_facets"] = len(arcs_of)
        res["n_fallback"] = stats["n_fallback"]
        res["n_split"] = stats["n_split"]
        res["n_facets"] = len(F)
        res["n_up"] = lp.n_up
    return res


def sphere_loop_integrals_exact(r_s, c, loop):
    """Exact S_lower integrals for a sphere (lam = 2), S_lower bounded by great-circle arcs.

    The cone from c over S_lower is closed by its planar circular sectors (radius r_s, angle
    theta_i, outward normal ``+N_i/|N_i|``).  Hence cone volume = r_s^3/3 * Omega_lower (solid angle,
    4 pi minus the fan sum of the upper polygon from n_up), vector area = ``-sum sector_i N_i/|N_i|``,
    moment = 0 (n parallel to x - c), area = r_s^2 Omega_lower and z content = cone volume - sum sector_i n_z z_centroid
    (divergence theorem on the cone).

    Parameters
    ----------
    r_s : float
        The sphere's radius.
    c : array_like, shape (3,)
        Its centre.
    loop : ndarray, shape (k, 3)
        The contact loop's points on the object, in order.

    Returns
    -------
    dict
        The integrals, keyed as :func:`loop_integrals_facets`.
    """
    lp = _Loop(c, loop)
    ua, ub = _unit(lp.a), _unit(lp.b)
    n0 = lp.n_up
    det = np.einsum("j,ij->i", n0, np.cross(ua, ub))
    den = 1.0 + ua @ n0 + ub @ n0 + np.einsum("ij,ij->i", ua, ub)
    omega_up = float((2.0 * np.arctan2(det, den)).sum())
    omega_low = 4.0 * np.pi - omega_up
    cone = r_s ** 3 / 3.0 * omega_low
    area_i = 0.5 * r_s ** 2 * lp.theta
    bis = _unit(ua + ub)
    zbar = lp.c[2] + bis[:, 2] * 4.0 * r_s * np.sin(lp.theta / 2.0) / (3.0 * lp.theta)
    vec = -(area_i[:, None] * lp.Nhat).sum(axis=0)
    zc = cone - float((area_i * lp.Nhat[:, 2] * zbar).sum())
    return {"cone_volume_lower": cone, "vector_area_lower": vec, "moment_lower": np.zeros(3),
            "z_content_lower": zc, "area_lower": r_s ** 2 * omega_low,
            "solid_angle_lower": omega_low}


def cap_column_volume(c, loop):
    """Column volume of the fan triangles (loop_i, loop_{i+1}, c), as film_column_volume.

    Parameters
    ----------
    c : array_like, shape (3,)
        The fan's apex (the object's centre).
    loop : ndarray, shape (k, 3)
        The contact loop's points on the object, in order.

    Returns
    -------
    float
        The column volume.
    """
    loop = np.asarray(loop, dtype=float)
    m = len(loop)
    X = np.vstack([loop, np.asarray(c, dtype=float)[None, :]])
    F = np.stack([np.arange(m), (np.arange(m) + 1) % m, np.full(m, m)], axis=1)
    return film_column_volume(X, F)


def network_force(lam, r_s, c, R, loop, points=4):
    """(Fn, taun): Fn = int n ds, taun = int (x - c) x n ds along the contact curve made of the
    chords projected onto the surface along the normal (``project``), by ``points``
    Gauss-Legendre points per chord; the arc element ``|dx/ds|`` by a five-point difference of the
    projection (step 1e-2 of the chord parameter, the C++ rule: error ~1e-8 (kappa l)^4).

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
    loop : ndarray, shape (k, 3)
        The contact loop's points on the object, in order.
    points : int
        Gauss-Legendre points per chord.

    Returns
    -------
    Fn, taun : ndarray, shape (3,)
        The force and the torque about c, for the tension 1.
    """
    loop = np.asarray(loop, dtype=float)
    c = np.asarray(c, dtype=float)
    Fn = np.zeros(3)
    taun = np.zeros(3)
    for P, ds in _arc_points(lam, r_s, c, R, loop, points):
        n = outward_normal(P, lam, r_s, c, R)
        Fn += (ds[:, None] * n).sum(axis=0)
        taun += (ds[:, None] * np.cross(P - c, n)).sum(axis=0)
    return Fn, taun


def network_force_midpoint(lam, r_s, c, R, loop):
    """The chord-midpoint rule Fn = sum_i l_i n(m_i), taun = sum_i l_i (m_i - c) x n(m_i) (l_i
    chord length, m_i its midpoint): equal to network_force for the sphere, O(l^2 kappa^2) off
    where the normal turns fast along a chord.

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
    loop : ndarray, shape (k, 3)
        The contact loop's points on the object, in order.

    Returns
    -------
    Fn, taun : ndarray, shape (3,)
        The force and the torque about c, for the tension 1.
    """
    loop = np.asarray(loop, dtype=float)
    c = np.asarray(c, dtype=float)
    nxt = np.roll(loop, -1, axis=0)
    l = np.linalg.norm(nxt - loop, axis=1)
    mid = 0.5 * (loop + nxt)
    nrm = outward_normal(mid, lam, r_s, c, R)
    return (l[:, None] * nrm).sum(axis=0), (l[:, None] * np.cross(mid - c, nrm)).sum(axis=0)


def arc_length(lam, r_s, c, R, loop, points=4):
    """Total length of the contact curve of network_force (same points and arc element).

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
    loop : ndarray, shape (k, 3)
        The contact loop's points on the object, in order.
    points : int
        Gauss-Legendre points per chord.

    Returns
    -------
    float
        The length.
    """
    return sum(ds.sum() for _, ds in _arc_points(lam, r_s, c, R, np.asarray(loop, dtype=float), points))


def _arc_points(lam, r_s, c, R, loop, points, h=1e-2):
    """For each Gauss point s_k on every chord (a_i, a_{i+1}): the projected points (m, 3) and
    their weights times the arc element (m,), by the five-point difference quotient."""
    nxt = np.roll(loop, -1, axis=0)
    x, w = np.polynomial.legendre.leggauss(points)
    x, w = 0.5 * (x + 1.0), 0.5 * w

    def at(t):
        return project(lam, r_s, c, R, loop + t * (nxt - loop))

    out = []
    for sk, wk in zip(x, w):
        d = (at(sk - 2 * h) - 8 * at(sk - h) + 8 * at(sk + h) - at(sk + 2 * h)) / (12 * h)
        out.append((at(sk), wk * np.linalg.norm(d, axis=1)))
    return out


def horizontal_loop(lam, r_s, c, R, z, m, phase=0.0):
    """m points of the object surface at height z, at azimuths 2 pi (k + phase)/m about the
    vertical through c, ordered counter-clockwise seen from above (radius found by bisection).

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
    z : float
        The height.
    m : int
        The number of points.
    phase : float, optional
        The azimuth offset, in units of 2 pi / m.

    Returns
    -------
    ndarray, shape (m, 3)
        The loop.
    """
    c = np.asarray(c, dtype=float)
    phi = 2.0 * np.pi * (np.arange(m) + phase) / m
    d = np.stack([np.cos(phi), np.sin(phi), np.zeros(m)], axis=1)
    base = np.array([c[0], c[1], float(z)])
    from .superquadric import level
    if level(base, lam, r_s, c, R) >= 0:
        raise ValueError("height z does not cut the object")
    shape = as_shape(lam, r_s)
    lo = np.zeros(m)
    hi = np.full(m, 2.0 * max(shape.axes) * 3 ** 0.5)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        inside = level(base + mid[:, None] * d, lam, r_s, c, R) < 0
        lo = np.where(inside, mid, lo)
        hi = np.where(inside, hi, mid)
        if np.all(hi - lo < 1e-15 * shape.scale):
            break
    return base + (0.5 * (lo + hi))[:, None] * d


def cone_volume_change(lam, r_s, c, R, ref, loop, n_along=16, n_across=12):
    """cone_volume_lower(loop) - cone_volume_lower(ref) for two loops of equal length, loop[i]
    moved from ref[i].  The object volume in the cone from c over a surface is the flux of the
    divergence-free field F(y) = s^3 N(R^T y)^-3 y / 3 (y = x - c) through it, so the
    change is minus the flux through the strip of bilinear patches (a_i, a_{i+1}, r_{i+1}, r_i)
    swept from ref to loop.  Tensor Gauss-Legendre rule of n_along x n_across points per patch.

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
    ref : ndarray, shape (k, 3)
        The reference loop.
    loop : ndarray, shape (k, 3)
        The contact loop's points on the object, in order.
    n_along, n_across : int, optional
        Gauss points along and across each patch.

    Returns
    -------
    float
        The change of the cone volume.
    """
    c = np.asarray(c, dtype=float)
    R = np.asarray(R, dtype=float)
    shape = as_shape(lam, r_s)
    a = np.asarray(loop, dtype=float) - c
    r = np.asarray(ref, dtype=float) - c
    if a.shape != r.shape or a.ndim != 2 or a.shape[1] != 3:
        raise ValueError("ref and loop must be (m, 3) arrays of the same shape")
    an, rn = np.roll(a, -1, axis=0), np.roll(r, -1, axis=0)
    xu, wu = np.polynomial.legendre.leggauss(n_along)
    xv, wv = np.polynomial.legendre.leggauss(n_across)
    u, v = 0.5 * (xu + 1.0), 0.5 * (xv + 1.0)
    W = 0.25 * np.outer(wv, wu)                     # (nv, nu) weights on [0, 1]^2
    U, V = u[None, :, None], v[:, None, None]       # broadcast to (nv, nu, 1)
    total = 0.0
    for i in range(len(a)):
        X = (1 - V) * ((1 - U) * a[i] + U * an[i]) + V * ((1 - U) * r[i] + U * rn[i])
        Xu = (1 - V) * (an[i] - a[i]) + V * (rn[i] - r[i])
        Xv = (1 - U) * (r[i] - a[i]) + U * (rn[i] - an[i])
        N = shape_norm(X @ R, shape)
        flux = np.einsum("vuk,vuk->vu", X, np.cross(Xu, Xv)) / N ** 3
        total += float((W * flux).sum())
    return -shape.scale ** 3 / 3.0 * total
