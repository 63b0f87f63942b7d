"""Closed-form facts of the object, Barr's super-ellipsoid, for the config's checks and derived values.

Body frame: ``F(p) = ((|p1/a|^lh + |p2/b|^lh)^(lv/lh) + |p3/c|^lv)^(1/lv) = 1`` (docs/model.md
"The object"). The paper's object is ``a = b = c = r_s``, ``lh = lv = lam``.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

__all__ = ["superellipsoid_volume", "superellipsoid_reach", "superellipsoid_support", "superellipsoid_F"]


def superellipsoid_volume(axes: Sequence[float], lam_h: float, lam_v: float) -> float:
    """``V = abc · 4 Γ(1+1/lh)²/Γ(1+2/lh) · 2 Γ(1+1/lv) Γ(1+2/lv)/Γ(1+3/lv)``: the area of the unit
    super-ellipse ``|u|^lh + |v|^lh ≤ 1`` times ``∫(1 − |t|^lv)^(2/lv) dt`` over [−1, 1] (a Beta
    function); ``8 Γ(1+1/λ)³/Γ(1+3/λ) r_s³`` for the paper's object.

    Parameters
    ----------
    axes : sequence of float
        The semi-axes (a, b, c).
    lam_h, lam_v : float
        The exponents (>= 2).

    Returns
    -------
    float
        The volume.
    """
    a, b, c = (float(v) for v in axes)
    g = math.gamma
    if a == b == c and lam_h == lam_v:
        return 8.0 * g(1.0 + 1.0 / lam_h) ** 3 / g(1.0 + 3.0 / lam_h) * a**3
    area = 4.0 * g(1.0 + 1.0 / lam_h) ** 2 / g(1.0 + 2.0 / lam_h)
    height = 2.0 * g(1.0 + 1.0 / lam_v) * g(1.0 + 2.0 / lam_v) / g(1.0 + 3.0 / lam_v)
    return a * b * c * area * height


def superellipsoid_F(p, axes: Sequence[float], lam_h: float, lam_v: float) -> np.ndarray:
    """``F(p)`` along the last axis of body-frame points (degree-one homogeneous: ``p / F(p)`` is on
    the surface), each level of the nesting by its larger term first (safe for large exponents).

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Body-frame points.
    axes : sequence of float
        The semi-axes.
    lam_h, lam_v : float
        The exponents.

    Returns
    -------
    ndarray, shape (...)
        F(p).
    """
    q = np.abs(np.asarray(p, dtype=float)) / np.asarray(axes, dtype=float)
    return _norm2(_norm2(q[..., 0], q[..., 1], lam_h), q[..., 2], lam_v)


def _norm2(x, y, e):
    """``(x^e + y^e)^(1/e)`` of non-negative x, y (elementwise), scaled by the larger so that the
    powers neither overflow nor underflow."""
    m = np.maximum(x, y)
    safe = np.where(m > 0, m, 1.0)
    return np.where(m > 0, safe * ((x / safe) ** e + (y / safe) ** e) ** (1.0 / e), 0.0)


def superellipsoid_support(axes: Sequence[float], lam_h: float, lam_v: float, w):
    """``max w·p`` over the object in its body frame: the nested dual norm
    ``||( ||(a w1, b w2)||_{lh*}, c |w3| )||_{lv*}``, ``q* = q/(q−1)`` (Hölder level by level).

    Parameters
    ----------
    axes : sequence of float
        The semi-axes.
    lam_h, lam_v : float
        The exponents.
    w : array_like, shape (..., 3)
        Directions in the body frame.

    Returns
    -------
    float or ndarray, shape (...)
        The support values (a float for one direction).
    """
    a, b, c = (float(v) for v in axes)
    eh, ev = lam_h / (lam_h - 1.0), lam_v / (lam_v - 1.0)
    u = np.abs(np.asarray(w, dtype=float))
    h = _norm2(_norm2(a * u[..., 0], b * u[..., 1], eh), c * u[..., 2], ev)
    return float(h) if h.ndim == 0 else h


def superellipsoid_reach(axes: Sequence[float], lam_h: float, lam_v: float) -> float:
    """The largest distance from the centre to the surface (any orientation fits in a ball of
    this radius): ``r_s 3^(1/2 − 1/λ)`` for the paper's object; otherwise the maximum of ``|p|``
    over the parametrisation ``p = (a C(t)^(2/lh) C(f)^(2/lv), b S(t)^(2/lh) C(f)^(2/lv),
    c S(f)^(2/lv))``, on a grid refined around its best point (relative accuracy ~1e-12).

    Parameters
    ----------
    axes : sequence of float
        The semi-axes.
    lam_h, lam_v : float
        The exponents.

    Returns
    -------
    float
        The reach.
    """
    a, b, c = (float(v) for v in axes)
    if a == b == c and lam_h == lam_v:
        return a * 3.0 ** (0.5 - 1.0 / lam_h)
    eh, ev = 2.0 / lam_h, 2.0 / lam_v
    lo_t, hi_t, lo_f, hi_f = 0.0, 0.5 * math.pi, 0.0, 0.5 * math.pi
    best = max(a, b, c)
    n = 64
    for _ in range(8):
        t, f = np.meshgrid(np.linspace(lo_t, hi_t, n), np.linspace(lo_f, hi_f, n), indexing="ij")
        r = np.abs(np.cos(f)) ** ev
        x = a * np.abs(np.cos(t)) ** eh * r
        y = b * np.abs(np.sin(t)) ** eh * r
        z = c * np.abs(np.sin(f)) ** ev
        d = np.sqrt(x * x + y * y + z * z)
        i, j = np.unravel_index(int(np.argmax(d)), d.shape)
        best = max(best, float(d[i, j]))
        dt, df = 2.0 * (hi_t - lo_t) / n, 2.0 * (hi_f - lo_f) / n
        lo_t, hi_t = max(0.0, t[i, j] - dt), min(0.5 * math.pi, t[i, j] + dt)
        lo_f, hi_f = max(0.0, f[i, j] - df), min(0.5 * math.pi, f[i, j] + df)
    return best
