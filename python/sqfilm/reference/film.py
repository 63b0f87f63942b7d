"""Film quantities on a triangle mesh: area, column volume, their gradients and per-triangle
Hessians, and the chord/arc wall-gap corrections.

Conventions (shared with the C++ core): ``X`` is (n, 3) float64, ``F`` is (m, 3) int, faces
counter-clockwise seen from above (normal up, towards the upper bubble).
"""
from __future__ import annotations

import numpy as np

FD_STEP = 1e-6  # step of the central finite differences used for the reference Hessians


# ----------------------------------------------------------------------------- area
def _face_vectors(X, F):
    X = np.asarray(X, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    return X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]


def film_area(X, F):
    """Sum over faces of ``1/2 |(x2-x1) x (x3-x1)|``.

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    F : ndarray of int, shape (m, 3)
        Triangles (0-based vertex indices).

    Returns
    -------
    float
        The area.
    """
    x1, x2, x3 = _face_vectors(X, F)
    N = np.cross(x2 - x1, x3 - x1)
    return 0.5 * float(np.linalg.norm(N, axis=1).sum())


def triangle_area_gradient(x1, x2, x3):
    """(3, 3): rows dA/dx_i = 1/2 n x e_i, e_i the (ccw) edge opposite vertex i.

    Parameters
    ----------
    x1, x2, x3 : ndarray, shape (3,)
        The triangle's vertices, counter-clockwise.

    Returns
    -------
    ndarray, shape (3, 3)
        Row i is dA/dx_i.
    """
    x1, x2, x3 = (np.asarray(v, dtype=float) for v in (x1, x2, x3))
    N = np.cross(x2 - x1, x3 - x1)
    n = N / np.linalg.norm(N)
    return 0.5 * np.array([np.cross(n, x3 - x2), np.cross(n, x1 - x3), np.cross(n, x2 - x1)])


def film_area_gradient(X, F):
    """(n, 3) gradient of :func:`film_area`.

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    F : ndarray of int, shape (m, 3)
        Triangles (0-based vertex indices).

    Returns
    -------
    ndarray, shape (n, 3)
        dA/dX.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    x1, x2, x3 = _face_vectors(X, F)
    N = np.cross(x2 - x1, x3 - x1)
    n = N / np.linalg.norm(N, axis=1)[:, None]
    G = np.zeros_like(X)
    np.add.at(G, F[:, 0], 0.5 * np.cross(n, x3 - x2))
    np.add.at(G, F[:, 1], 0.5 * np.cross(n, x1 - x3))
    np.add.at(G, F[:, 2], 0.5 * np.cross(n, x2 - x1))
    return G


# ------------------------------------------------------------------- column volume
def film_column_volume(X, F):
    """Sum over faces of (z1+z2+z3)/6 * [(x2-x1) x (x3-x1)]_z (volume under the film, above z=0,
    for an up-oriented film).

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    F : ndarray of int, shape (m, 3)
        Triangles (0-based vertex indices).

    Returns
    -------
    float
        The column volume.
    """
    x1, x2, x3 = _face_vectors(X, F)
    Nz = (x2[:, 0] - x1[:, 0]) * (x3[:, 1] - x1[:, 1]) - (x2[:, 1] - x1[:, 1]) * (x3[:, 0] - x1[:, 0])
    return float(((x1[:, 2] + x2[:, 2] + x3[:, 2]) / 6.0 * Nz).sum())


def triangle_column_volume_gradient(x1, x2, x3):
    """(3, 3) gradient of (z1+z2+z3)/6 * N_z for one triangle.

    Parameters
    ----------
    x1, x2, x3 : ndarray, shape (3,)
        The triangle's vertices, counter-clockwise.

    Returns
    -------
    ndarray, shape (3, 3)
        Row i is dV/dx_i.
    """
    x1, x2, x3 = (np.asarray(v, dtype=float) for v in (x1, x2, x3))
    P = np.array([x1, x2, x3])
    S = P[:, 2].sum() / 6.0
    Nz = (x2[0] - x1[0]) * (x3[1] - x1[1]) - (x2[1] - x1[1]) * (x3[0] - x1[0])
    G = np.empty((3, 3))
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        G[i, 0] = S * (P[j, 1] - P[k, 1])   # dNz/dx_i = y_j - y_k (i, j, k cyclic)
        G[i, 1] = S * (P[k, 0] - P[j, 0])   # dNz/dy_i = x_k - x_j
        G[i, 2] = Nz / 6.0
    return G


def film_column_volume_gradient(X, F):
    """(n, 3) gradient of :func:`film_column_volume`.

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    F : ndarray of int, shape (m, 3)
        Triangles (0-based vertex indices).

    Returns
    -------
    ndarray, shape (n, 3)
        dV/dX.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    P = [X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]]
    S = (P[0][:, 2] + P[1][:, 2] + P[2][:, 2]) / 6.0
    Nz = ((P[1][:, 0] - P[0][:, 0]) * (P[2][:, 1] - P[0][:, 1])
          - (P[1][:, 1] - P[0][:, 1]) * (P[2][:, 0] - P[0][:, 0]))
    G = np.zeros_like(X)
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        gi = np.stack([S * (P[j][:, 1] - P[k][:, 1]), S * (P[k][:, 0] - P[j][:, 0]), Nz / 6.0], axis=1)
        np.add.at(G, F[:, i], gi)
    return G


# ------------------------------------------------------------------------ Hessians
def _fd_hessian(grad, x1, x2, x3, step=FD_STEP):
    """9x9 Hessian (vertex-major xyz blocks) by central differences of an analytic gradient."""
    x0 = np.concatenate([np.asarray(v, dtype=float) for v in (x1, x2, x3)])
    H = np.empty((9, 9))
    for a in range(9):
        xp = x0.copy()
        xm = x0.copy()
        xp[a] += step
        xm[a] -= step
        gp = grad(xp[0:3], xp[3:6], xp[6:9]).ravel()
        gm = grad(xm[0:3], xm[3:6], xm[6:9]).ravel()
        H[:, a] = (gp - gm) / (2.0 * step)
    return H


def triangle_area_hessian(x1, x2, x3, step=FD_STEP):
    """9x9 Hessian of one triangle's area, by central FD (step 1e-6) of the analytic gradient.

    Parameters
    ----------
    x1, x2, x3 : ndarray, shape (3,)
        The triangle's vertices, counter-clockwise.
    step : float, optional
        The finite-difference step.

    Returns
    -------
    ndarray, shape (9, 9)
        The Hessian in the order (x1, x2, x3).
    """
    return _fd_hessian(triangle_area_gradient, x1, x2, x3, step)


def triangle_column_volume_hessian(x1, x2, x3, step=FD_STEP):
    """9x9 Hessian of one triangle's column volume, by central FD of the analytic gradient.

    Parameters
    ----------
    x1, x2, x3 : ndarray, shape (3,)
        The triangle's vertices, counter-clockwise.
    step : float, optional
        The finite-difference step.

    Returns
    -------
    ndarray, shape (9, 9)
        The Hessian in the order (x1, x2, x3).
    """
    return _fd_hessian(triangle_column_volume_gradient, x1, x2, x3, step)


# ------------------------------------------------------------------------ wall gap
def wall_gap(X, E, r):
    """Chord/arc gap corrections of the wall boundary edges ``E`` (k, 2) (vertex u -> v).

    Per edge: ``dtheta = atan2(|xu yv - yu xv|, xu xv + yu yv)``; seg = r^2/2 (dtheta - sin dtheta);
    area = seg * sqrt(1 + (dz / (r dtheta))^2), dz = zv - zu; volume = seg (zu + zv) / 2.
    Returns ``(area, volume, grad_area (n,3), grad_volume (n,3))`` with analytic gradients
    (``r`` is a fixed parameter, the gradients treat dtheta as a function of the xy coordinates).

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    E : ndarray of int, shape (k, 2)
        The wall's boundary edges (u, v).
    r : float
        The wall's radius.

    Returns
    -------
    area, volume : float
        The gaps' area and volume.
    grad_area, grad_volume : ndarray, shape (n, 3)
        Their gradients.
    """
    X = np.asarray(X, dtype=float)
    E = np.asarray(E, dtype=np.int64).reshape(-1, 2)
    ga = np.zeros_like(X)
    gv = np.zeros_like(X)
    if len(E) == 0:
        return 0.0, 0.0, ga, gv
    u, v = X[E[:, 0]], X[E[:, 1]]
    w = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    d = u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1]
    aw = np.abs(w)
    th = np.arctan2(aw, d)
    seg = 0.5 * r * r * (th - np.sin(th))
    dz = v[:, 2] - u[:, 2]
    zm = 0.5 * (u[:, 2] + v[:, 2])

    # d theta / d(xu, yu, xv, yv)
    q = w * w + d * d
    dth_dw = np.sign(w) * d / q
    dth_dd = -aw / q
    dth = np.stack([dth_dw * v[:, 1] + dth_dd * v[:, 0],      # xu
                    -dth_dw * v[:, 0] + dth_dd * v[:, 1],     # yu
                    -dth_dw * u[:, 1] + dth_dd * u[:, 0],     # xv
                    dth_dw * u[:, 0] + dth_dd * u[:, 1]], axis=1)  # yv
    dseg_dth = 0.5 * r * r * (1.0 - np.cos(th))

    # area factor g = sqrt(1 + (dz/(r th))^2); for th -> 0, seg ~ r^2 th^3/12 so seg*g -> 0.
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(th > 0, dz / (r * th), 0.0)
    g = np.sqrt(1.0 + s * s)
    area_e = seg * g
    # d(area)/d th = dseg * g + seg * dg/dth ;  dg/dth = -(s^2/g)/th ; dg/ddz = s/(g r th)
    with np.errstate(divide="ignore", invalid="ignore"):
        seg_over_th = np.where(th > 0, seg / th, 0.0)
    dA_dth = dseg_dth * g - seg_over_th * s * s / g
    dA_ddz = seg_over_th * s / (g * r)

    gA_xy = dA_dth[:, None] * dth
    gV_xy = (dseg_dth * zm)[:, None] * dth
    np.add.at(ga, (E[:, 0], 0), gA_xy[:, 0])
    np.add.at(ga, (E[:, 0], 1), gA_xy[:, 1])
    np.add.at(ga, (E[:, 1], 0), gA_xy[:, 2])
    np.add.at(ga, (E[:, 1], 1), gA_xy[:, 3])
    np.add.at(ga, (E[:, 0], 2), -dA_ddz)
    np.add.at(ga, (E[:, 1], 2), dA_ddz)
    np.add.at(gv, (E[:, 0], 0), gV_xy[:, 0])
    np.add.at(gv, (E[:, 0], 1), gV_xy[:, 1])
    np.add.at(gv, (E[:, 1], 0), gV_xy[:, 2])
    np.add.at(gv, (E[:, 1], 1), gV_xy[:, 3])
    np.add.at(gv, (E[:, 0], 2), 0.5 * seg)
    np.add.at(gv, (E[:, 1], 2), 0.5 * seg)
    return float(area_e.sum()), float((seg * zm).sum()), ga, gv


# -------------------------------------------------------------------------- meshes
def boundary_edges(F):
    """(k, 2) directed boundary edges (u, v) in face order (ccw faces -> ccw boundary loop).

    Parameters
    ----------
    F : ndarray of int, shape (m, 3)
        Triangles.

    Returns
    -------
    ndarray, shape (k, 2)
        The boundary edges.
    """
    F = np.asarray(F, dtype=np.int64)
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    fwd = {(int(a), int(b)) for a, b in e}
    return np.array([(a, b) for a, b in e if (int(b), int(a)) not in fwd], dtype=np.int64).reshape(-1, 2)


def disk_mesh(r_c, n_rings, z=0.0):
    """A triangulated flat disk of radius ``r_c`` at height ``z``.

    One centre vertex and rings k = 1..n_rings at radius r_c k/n_rings with 6k vertices each
    (the outer ring lies exactly on the circle).  Returns ``(X, F, tags)``: faces ccw seen from
    above, ``tags`` 0 for interior vertices and 1 for the wall ring.

    Parameters
    ----------
    r_c : float
        The radius.
    n_rings : int
        The number of rings.
    z : float, optional
        The height.

    Returns
    -------
    X : ndarray, shape (n, 3)
        Vertices.
    F : ndarray, shape (m, 3)
        Triangles.
    tags : ndarray, shape (n,)
        0 interior, 1 wall.
    """
    if n_rings < 1:
        raise ValueError("n_rings must be >= 1")
    pts = [np.array([0.0, 0.0, z])]
    start = [0]
    for k in range(1, n_rings + 1):
        start.append(1 + 3 * k * (k - 1))
        ang = 2.0 * np.pi * np.arange(6 * k) / (6 * k)
        rr = r_c * k / n_rings
        pts.append(np.stack([rr * np.cos(ang), rr * np.sin(ang), np.full(6 * k, float(z))], axis=1))
    X = np.vstack([pts[0][None, :]] + pts[1:])
    faces = []
    for k in range(1, n_rings + 1):
        n_in = 1 if k == 1 else 6 * (k - 1)
        n_out = 6 * k
        s_in, s_out = start[k - 1], start[k]
        if k == 1:
            for j in range(n_out):
                faces.append((0, s_out + j, s_out + (j + 1) % n_out))
            continue
        # zipper walk around the two rings by angle
        i = j = 0
        while i < n_in or j < n_out:
            a_in = 2 * np.pi * (i + 1) / n_in
            a_out = 2 * np.pi * (j + 1) / n_out
            if j < n_out and (i >= n_in or a_out <= a_in):
                faces.append((s_in + i % n_in, s_out + j, s_out + (j + 1) % n_out))
                j += 1
            else:
                faces.append((s_in + i % n_in, s_out + j % n_out, s_in + (i + 1) % n_in))
                i += 1
    F = np.array(faces, dtype=np.int64)
    # enforce ccw seen from above
    x1, x2, x3 = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    Nz = (x2[:, 0] - x1[:, 0]) * (x3[:, 1] - x1[:, 1]) - (x2[:, 1] - x1[:, 1]) * (x3[:, 0] - x1[:, 0])
    F[Nz < 0] = F[Nz < 0][:, ::-1]
    tags = np.zeros(len(X), dtype=np.int64)
    tags[start[n_rings]:] = 1
    return X, F, tags


def perturbed_disk_mesh(r_c, seed, n_rings=4, z=5.0, dz=0.3, dr=0.05, dang=0.03, wall_on_circle=True):
    """disk_mesh with seeded random heights, interior radii and wall angles (a test fixture).

    Wall vertices stay on the circle of radius r_c unless ``wall_on_circle`` is False.
    Returns (X, F, tags) like disk_mesh.

    Parameters
    ----------
    r_c : float
        The radius.
    seed : int
        The random seed.
    n_rings : int, optional
        The number of rings.
    z : float, optional
        The mean height.
    dz, dr, dang : float, optional
        Amplitudes of the random heights, radii (relative) and wall angles (rad).
    wall_on_circle : bool, optional
        Whether the wall vertices stay on the circle.

    Returns
    -------
    X : ndarray, shape (n, 3)
        Vertices.
    F : ndarray, shape (m, 3)
        Triangles.
    tags : ndarray, shape (n,)
        0 interior, 1 wall.
    """
    X, F, tags = disk_mesh(r_c, n_rings, z)
    rng = np.random.default_rng(seed)
    Y = X.copy()
    Y[:, 2] += dz * rng.standard_normal(len(X))
    ang = np.arctan2(Y[:, 1], Y[:, 0])
    rad = np.hypot(Y[:, 0], Y[:, 1])
    wall = tags == 1
    ang[wall] += dang * rng.standard_normal(wall.sum())
    rad[~wall] *= 1.0 + dr * rng.standard_normal((~wall).sum())
    if not wall_on_circle:
        rad[wall] *= 1.0 + dr * rng.standard_normal(wall.sum())
    Y[:, 0] = rad * np.cos(ang)
    Y[:, 1] = rad * np.sin(ang)
    return Y, F, tags


def curvature_sizes(X, F, angle, min_edge):
    """Per-vertex edge-length limit from the film's curvature: angle / kappa_v, at least min_edge,
    +inf where kappa_v = 0 (or angle <= 0). kappa_v is the largest, over the vertex's interior edges,
    of the angle between the two faces' unit normals over the mean of their heights above the edge.

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    F : ndarray of int, shape (m, 3)
        Triangles (0-based vertex indices).
    angle : float
        The largest turning across one edge [rad].
    min_edge : float
        The smallest limit.

    Returns
    -------
    ndarray, shape (n,)
        The limit at each vertex.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    size = np.full(len(X), np.inf)
    if not angle > 0:
        return size
    faces_of = {}
    for f, (a, b, c) in enumerate(F):
        for u, v in ((a, b), (b, c), (c, a)):
            faces_of.setdefault((min(u, v), max(u, v)), []).append(f)
    cross = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    twice_area = np.linalg.norm(cross, axis=1)
    normal = cross / twice_area[:, None]
    kappa = np.zeros(len(X))
    for (u, v), fs in faces_of.items():
        if len(fs) != 2:
            continue
        n1, n2 = normal[fs[0]], normal[fs[1]]
        turn = np.arctan2(np.linalg.norm(np.cross(n1, n2)), n1 @ n2)
        spacing = 0.5 * (twice_area[fs[0]] + twice_area[fs[1]]) / np.linalg.norm(X[u] - X[v])
        k = turn / max(spacing, 1e-300)
        kappa[u] = max(kappa[u], k)
        kappa[v] = max(kappa[v], k)
    bent = kappa > 0
    size[bent] = np.maximum(angle / kappa[bent], min_edge)
    return size
