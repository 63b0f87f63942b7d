"""The narrowest neck of a film around its contact loop (numpy twin of the C++ narrowest_neck).

The curves measured are the level curves ``d = s`` of the graph distance ``d`` from the loop
along the mesh's edges: for ``0 < s < min(d on the other boundary)`` each separates the loop from
that boundary, so the shortest of them bounds how narrow the film is between the two. This twin
takes the plain route: Dijkstra with a heap, the level curve's length at a level by marching
through every face, and, since that length is linear in ``s`` between consecutive vertex
distances, the end values of each such piece extrapolated from two levels inside it.
"""
from __future__ import annotations

import heapq

import numpy as np

__all__ = ["edge_distance", "level_curve_length", "merge_close_levels", "narrowest_neck"]


def edge_distance(X, F, sources):
    """Graph distance along the mesh's edges from the vertices ``sources`` (inf out of reach).

    Parameters
    ----------
    X : array_like, shape (n, 3)
        Vertex positions.
    F : array_like, shape (m, 3)
        Faces (vertex indices).
    sources : sequence of int
        The vertices at distance 0.

    Returns
    -------
    ndarray, shape (n,)
        The distances.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F, dtype=int)
    neighbours = [set() for _ in range(len(X))]
    for f in F:
        for j in range(3):
            neighbours[f[j]].update((f[(j + 1) % 3], f[(j + 2) % 3]))
    d = np.full(len(X), np.inf)
    heap = []
    for s in sources:
        d[s] = 0.0
        heap.append((0.0, int(s)))
    heapq.heapify(heap)
    while heap:
        dv, v = heapq.heappop(heap)
        if dv > d[v]:
            continue
        for w in neighbours[v]:
            dw = dv + float(np.linalg.norm(X[w] - X[v]))
            if dw < d[w]:
                d[w] = dw
                heapq.heappush(heap, (dw, w))
    return d


def merge_close_levels(d, rel=1e-9):
    """``d`` with the values within ``rel`` times the largest finite one of the smallest of a run
    set to that smallest (a run starts at the smallest value not yet taken): rounding leaves
    distances 1e-16 apart that are one level.

    Parameters
    ----------
    d : array_like, shape (n,)
        The distances (inf allowed).
    rel : float, optional
        The tolerance relative to the largest finite distance.

    Returns
    -------
    ndarray, shape (n,)
        The merged distances.
    """
    d = np.array(d, dtype=float)
    finite = np.flatnonzero(np.isfinite(d))
    if len(finite) == 0:
        return d
    tol = rel * float(np.max(d[finite]))
    first = -np.inf
    for v in finite[np.argsort(d[finite], kind="stable")]:
        if d[v] > first + tol:
            first = d[v]
        d[v] = first
    return d


def level_curve_length(X, F, d, s):
    """The length of the curve ``d = s`` with ``d`` linear in each face, at a level ``s`` that no
    vertex has (each face the curve crosses it along one segment between two of its edges).

    Parameters
    ----------
    X : array_like, shape (n, 3)
        Vertex positions.
    F : array_like, shape (m, 3)
        Faces.
    d : array_like, shape (n,)
        The vertex values.
    s : float
        The level.

    Returns
    -------
    float
        The length.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F, dtype=int)
    d = np.asarray(d, dtype=float)
    total = 0.0
    for f in F:
        if not np.all(np.isfinite(d[f])):
            continue
        points = []
        for j in range(3):
            p, q = f[j], f[(j + 1) % 3]
            if (d[p] - s) * (d[q] - s) < 0:
                t = (s - d[p]) / (d[q] - d[p])
                points.append(X[p] + t * (X[q] - X[p]))
        if len(points) == 2:
            total += float(np.linalg.norm(points[1] - points[0]))
    return total


def narrowest_neck(X, F, loop, others):
    """The shortest level curve of the edge distance from ``loop`` below the nearest vertex of
    ``others`` (every level up to the largest distance if ``others`` is empty, where the curve
    shrinks to nothing unless the farthest vertices form a whole ring).

    Parameters
    ----------
    X : array_like, shape (n, 3)
        Vertex positions.
    F : array_like, shape (m, 3)
        Faces.
    loop : sequence of int
        The vertices at distance 0 (the film's contact loop).
    others : sequence of int
        The vertices of the boundary to be separated from (the wall's rim).

    Returns
    -------
    (float, float)
        The length of the shortest level curve (inf if there is none) and its level.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F, dtype=int)
    if len(loop) == 0:
        return np.inf, 0.0
    d = merge_close_levels(edge_distance(X, F, loop))
    finite = d[np.isfinite(d)]
    top = float(np.min(d[list(others)])) if len(others) else float(np.max(finite))
    levels = np.unique(finite)
    best, where = np.inf, 0.0
    for s0, s1 in zip(levels[:-1], levels[1:]):
        if s1 > top:
            break
        # Linear on the open piece: its ends from two levels inside.
        t0, t1 = s0 + (s1 - s0) / 3.0, s0 + 2.0 * (s1 - s0) / 3.0
        L0, L1 = level_curve_length(X, F, d, t0), level_curve_length(X, F, d, t1)
        slope = (L1 - L0) / (t1 - t0)
        for s, value in ((s0, L0 - slope * (t0 - s0)), (s1, L1 + slope * (s1 - t1))):
            if value < best:
                best, where = value, float(s)
    return best, where
