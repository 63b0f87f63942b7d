"""A plain projected-gradient minimiser of a free film (no object) in the cylinder.

Energy = film area + wall-gap area; volume = film column volume + wall-gap volume, held at the
target by projecting the energy gradient orthogonally to the (boundary-projected) volume gradient
(Lagrange multiplier = pressure jump) and by an exact uniform z-shift after every step (the
volume is affine in a uniform shift and the energy is invariant under it).  Wall vertices
(tag 1) slide on the cylinder: their gradients are projected onto the wall tangent plane and they
are re-projected radially after every step.
"""
from __future__ import annotations

import numpy as np

from .film import (boundary_edges, film_area, film_area_gradient, film_column_volume,
                   film_column_volume_gradient, wall_gap)


def _wall_edges(F, tags):
    E = boundary_edges(F)
    if len(E) == 0:
        return E
    return E[(tags[E[:, 0]] == 1) & (tags[E[:, 1]] == 1)]


def film_energy_volume(X, F, E, r_c):
    """(energy, volume, grad_energy, grad_volume) of a free film with wall edges E.

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    F : ndarray of int, shape (m, 3)
        Triangles (0-based vertex indices).
    E : ndarray of int, shape (k, 2)
        The wall edges.
    r_c : float
        The wall's radius.

    Returns
    -------
    energy, volume : float
        Film and gap area, and the volume under the film with the gaps.
    grad_energy, grad_volume : ndarray, shape (n, 3)
        Their gradients.
    """
    ga, gv_, gga, ggv = wall_gap(X, E, r_c)
    e = film_area(X, F) + ga
    v = film_column_volume(X, F) + gv_
    return e, v, film_area_gradient(X, F) + gga, film_column_volume_gradient(X, F) + ggv


def _project_wall(G, X, wall):
    G = G.copy()
    if wall.any():
        rh = X[wall, :2] / np.linalg.norm(X[wall, :2], axis=1)[:, None]
        G[wall, :2] -= (G[wall, :2] * rh).sum(axis=1)[:, None] * rh
    return G


def _snap(X, F, E, r_c, wall, target_volume):
    X = X.copy()
    if wall.any():
        X[wall, :2] *= (r_c / np.linalg.norm(X[wall, :2], axis=1))[:, None]
    for _ in range(2):   # affine in the shift: one pass is exact, the second cleans rounding
        _, v, _, gv = film_energy_volume(X, F, E, r_c)
        X[:, 2] += (target_volume - v) / gv[:, 2].sum()
    return X


def minimize_projected_gradient(X, F, tags, r_c, target_volume, gtol=1e-9, etol=1e-15,
                                max_iter=20000, step0=0.1):
    """Minimise film area + gap area at fixed volume; returns a dict.

    Steps: gradient g (energy), h (volume), both wall-projected; search direction
    -(g - (g.h/h.h) h); step length Barzilai-Borwein with Armijo backtracking on the energy;
    after each step: radial wall re-projection and exact z-shift to the target volume.
    Stops when ``max |projected gradient| < gtol`` and the relative energy change < etol.

    Returns ``X``, ``energy``, ``area`` (film only), ``gap_area``, ``volume``, ``dp`` (the
    Lagrange multiplier dE/dV), ``grad_norm`` (max abs projected gradient), ``iterations``,
    ``converged``.

    Parameters
    ----------
    X : ndarray, shape (n, 3)
        Vertex positions.
    F : ndarray of int, shape (m, 3)
        Triangles (0-based vertex indices).
    tags : ndarray, shape (n,)
        0 interior, 1 wall.
    r_c : float
        The wall's radius.
    target_volume : float
        The volume to hold.
    gtol, etol : float, optional
        The tolerances on the projected gradient and on the relative energy change.
    max_iter : int, optional
        The iteration limit.
    step0 : float, optional
        The first step length.

    Returns
    -------
    dict
        ``X``, ``energy``, ``area``, ``gap_area``, ``volume``, ``dp`` (the volume multiplier),
    ``grad_norm``, ``iterations``, ``converged``.
    """
    X = np.array(X, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    tags = np.asarray(tags)
    wall = tags == 1
    E = _wall_edges(F, tags)
    X = _snap(X, F, E, r_c, wall, target_volume)

    def state(Y):
        e, v, g, h = film_energy_volume(Y, F, E, r_c)
        g = _project_wall(g, Y, wall)
        h = _project_wall(h, Y, wall)
        lam = float((g * h).sum() / (h * h).sum())
        return e, v, g - lam * h, lam

    e, v, gp, lam = state(X)
    alpha = step0
    converged = False
    it = 0
    for it in range(1, max_iter + 1):
        gg = float((gp * gp).sum())
        t = alpha
        while True:
            Xn = _snap(X - t * gp, F, E, r_c, wall, target_volume)
            en, vn, gpn, lamn = state(Xn)
            if en <= e - 1e-4 * t * gg or t < 1e-14:
                break
            t *= 0.5
        s = (Xn - X).ravel()
        y = (gpn - gp).ravel()
        de = e - en
        X, e, v, gp, lam = Xn, en, vn, gpn, lamn
        sy = float(s @ y)
        alpha = float(s @ s) / sy if sy > 0 else step0
        alpha = min(max(alpha, 1e-8), 1e3)
        if np.abs(gp).max() < gtol and abs(de) <= etol * abs(e):
            converged = True
            break
    ga, gvol, _, _ = wall_gap(X, E, r_c)
    return {"X": X, "energy": e, "area": film_area(X, F), "gap_area": ga, "volume": v, "dp": lam,
            "grad_norm": float(np.abs(gp).max()), "iterations": it, "converged": converged}
