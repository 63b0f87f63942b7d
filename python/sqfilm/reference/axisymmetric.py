"""The exact axisymmetric film: an object of revolution on the tube's axis, solved as an ODE.

With the object centred on the axis (and itself a surface of revolution about it) the equilibrium
film is a surface of revolution.  Its meridian (r(s), z(s)), s the arc length from the contact
line outwards, with tangent angle psi (r' = cos psi, z' = sin psi), has constant mean curvature:

    psi' = -dp - sin(psi) / r            (2 gamma = 1, dp = p_lower - p_upper = dA/dV_lower)

It leaves the object at the contact angle and meets the wall r = r_c horizontally (psi = 0,
the wetted wall's 90 degrees).  The contact point (a parameter t_c of the object's meridian),
dp and the meridian's length L are the three unknowns of three conditions: r(L) = r_c,
psi(L) = 0 and V_lower = V_t.  They are found by Newton's method on a fixed-step classical
Runge-Kutta integration over s = L tau, tau in [0, 1], so the solution converges as steps^-4
(its own resolution) and reaches ~1e-12 at the default 4096 steps.

The object is a :class:`Meridian` (the curve t -> (r_o(t), z_o(t)), t from the top pole 0 to the
bottom pole pi) and the contact condition an angle, so that other objects of revolution and
contact angles plug in without touching the solver.

Lower-bubble volume by Green's theorem in the (r, z) half plane (counter-clockwise boundary: base,
wall, film back to the contact line, object meridian down to its bottom pole, axis):

    V_lower = pi r_c^2 z_wall - int_film pi r^2 dz - V_below(t_c),
    V_below(t) = -int_t^pi pi r_o^2 z_o' dt   (the object's volume below its contact parallel).

Forces on the object: the film pulls along its own tangent at the contact line,
Fn_z = 2 pi r_cl sin(psi_cl) (at 90 degrees the object's normal, sqfilm's integral of n ds); the
pressure pushes on the part below the contact parallel, Fp_z = dp pi r_cl^2 (minus dp times the
vector area of S_lower, which is -pi r_cl^2 e_z because S_lower and the disk of the contact
parallel close).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Meridian", "SphereMeridian", "SpheroidMeridian", "AxisymmetricFilm", "solve_axisymmetric",
           "track_axisymmetric", "volume_target"]


class Meridian:
    """An object of revolution about the z axis, given by its meridian t -> (r_o(t), z_o(t)),
    t in [0, pi] from the top pole (r_o = 0) to the bottom pole, with r_o > 0 in between.

    Subclasses give ``point`` and ``derivative`` (numpy-vectorised in t); ``volume_below``
    defaults to a Gauss-Legendre quadrature of -int_t^pi pi r_o^2 z_o' dt and ``volume`` to its
    value at the top pole; both may be overridden by closed forms.
    """

    def point(self, t):
        """(r_o, z_o) at t.

        Parameters
        ----------
        t : float or ndarray
            The meridian parameter, 0 (top pole) to pi (bottom pole).

        Returns
        -------
        r_o, z_o : float or ndarray
            The meridian point [L].
        """
        raise NotImplementedError

    def derivative(self, t):
        """(dr_o/dt, dz_o/dt) at t.

        Parameters
        ----------
        t : float or ndarray
            The meridian parameter, 0 (top pole) to pi (bottom pole).

        Returns
        -------
        dr_o, dz_o : float or ndarray
            The derivatives [L].
        """
        raise NotImplementedError

    def down_tangent(self, t):
        """Unit tangent (T_r, T_z) at t, pointing towards the bottom pole.

        Parameters
        ----------
        t : float or ndarray
            The meridian parameter, 0 (top pole) to pi (bottom pole).

        Returns
        -------
        T_r, T_z : float or ndarray
            The unit tangent.
        """
        dr, dz = self.derivative(t)
        n = np.hypot(dr, dz)
        return dr / n, dz / n

    def outward_normal(self, t):
        """Unit outward normal (n_r, n_z) at t: the down tangent turned counter-clockwise.

        Parameters
        ----------
        t : float or ndarray
            The meridian parameter, 0 (top pole) to pi (bottom pole).

        Returns
        -------
        n_r, n_z : float or ndarray
            The unit normal.
        """
        tr, tz = self.down_tangent(t)
        return -tz, tr

    def volume_below(self, t, nodes: int = 96):
        """The object's volume below its parallel at t, -int_t^pi pi r_o^2 z_o' dt.

        Parameters
        ----------
        t : float
            The parallel's meridian parameter.
        nodes : int, optional
            Gauss-Legendre nodes of the quadrature.

        Returns
        -------
        float
            The volume [L^3].
        """
        x, w = np.polynomial.legendre.leggauss(nodes)
        tt = t + (math.pi - t) * 0.5 * (x + 1.0)
        r, _ = self.point(tt)
        _, dz = self.derivative(tt)
        return float(-0.5 * (math.pi - t) * np.sum(w * math.pi * r * r * dz))

    def volume(self) -> float:
        """The object's volume.

        Returns
        -------
        float
            The volume [L^3].
        """
        return self.volume_below(0.0)

    def area_below(self, t, nodes: int = 96):
        """Surface area of the object below the contact parallel at t.

        Parameters
        ----------
        t : float
            The parallel's meridian parameter.
        nodes : int, optional
            Gauss-Legendre nodes of the quadrature.

        Returns
        -------
        float
            The area [L^2].
        """
        x, w = np.polynomial.legendre.leggauss(nodes)
        tt = t + (math.pi - t) * 0.5 * (x + 1.0)
        r, _ = self.point(tt)
        dr, dz = self.derivative(tt)
        return float(0.5 * (math.pi - t) * np.sum(w * 2.0 * math.pi * r * np.hypot(dr, dz)))

    def z_range(self):
        """(lowest, highest) z of the object (its poles).

        Returns
        -------
        tuple of float
            The two heights [L].
        """
        return float(self.point(math.pi)[1]), float(self.point(0.0)[1])


@dataclass(frozen=True)
class SpheroidMeridian(Meridian):
    """The spheroid (r / a)^2 + ((z - z_centre) / b)^2 = 1 with a vertical axis.

    Parameters
    ----------
    a : float
        The horizontal semi-axis [L].
    b : float
        The vertical semi-axis [L].
    z_centre : float
        The centre's height [L].
    """

    a: float = 1.0
    b: float = 1.0
    z_centre: float = 5.0

    def __post_init__(self):
        if not (self.a > 0 and self.b > 0):
            raise ValueError(f"spheroid semi-axes must be > 0, got a = {self.a!r}, b = {self.b!r}")

    def point(self, t):
        """(r_o, z_o) at t.

        Parameters
        ----------
        t : float or ndarray
            The meridian parameter, 0 (top pole) to pi (bottom pole).

        Returns
        -------
        r_o, z_o : float or ndarray
            The meridian point [L].
        """
        return self.a * np.sin(t), self.z_centre + self.b * np.cos(t)

    def derivative(self, t):
        """(dr_o/dt, dz_o/dt) at t.

        Parameters
        ----------
        t : float or ndarray
            The meridian parameter, 0 (top pole) to pi (bottom pole).

        Returns
        -------
        dr_o, dz_o : float or ndarray
            The derivatives [L].
        """
        return self.a * np.cos(t), -self.b * np.sin(t)

    def volume_below(self, t, nodes: int = 0):
        """The volume below the parallel at t, in closed form.

        Parameters
        ----------
        t : float
            The parallel's meridian parameter.
        nodes : int, optional
            Unused (the closed form needs no quadrature).

        Returns
        -------
        float
            The volume [L^3].
        """
        # -int pi a^2 sin^2 (-b sin) dt = pi a^2 b int_t^pi sin^3
        c = math.cos(t)
        return math.pi * self.a ** 2 * self.b * (2.0 / 3.0 + c - c ** 3 / 3.0)

    def volume(self) -> float:
        """The spheroid's volume, 4/3 pi a^2 b.

        Returns
        -------
        float
            The volume [L^3].
        """
        return 4.0 / 3.0 * math.pi * self.a ** 2 * self.b


class SphereMeridian(SpheroidMeridian):
    """The sphere of radius ``radius`` centred on the axis at height ``z_centre``.

    Parameters
    ----------
    radius : float, optional
        The radius [L].
    z_centre : float, optional
        The centre's height [L].
    """

    def __init__(self, radius: float = 1.0, z_centre: float = 5.0):
        super().__init__(a=radius, b=radius, z_centre=z_centre)

    @property
    def radius(self) -> float:
        """The sphere's radius [L]."""
        return self.a

    def __repr__(self):
        return f"SphereMeridian(radius={self.a!r}, z_centre={self.z_centre!r})"


def volume_target(r_c: float, h: float, object_volume: float) -> float:
    """V_t = (pi r_c^2 h - V_obj) / 2: each bubble holds half the gas.

    Parameters
    ----------
    r_c : float
        The tube radius [L].
    h : float
        The tube height [L].
    object_volume : float
        The object's volume [L^3].

    Returns
    -------
    float
        V_t [L^3].
    """
    return 0.5 * (math.pi * r_c ** 2 * h - object_volume)


@dataclass(frozen=True)
class AxisymmetricFilm:
    """The solved film.  ``r``, ``z``, ``psi`` are the meridian at the ``steps + 1`` nodes of
    s = L tau (contact line first, wall last).

    Parameters
    ----------
    area : float
        The film area [L^2] (2 gamma = 1: the energy).
    dp : float
        p_lower - p_upper [1/L, tension 1].
    Fn_z, Fp_z : float
        Vertical network and pressure force on the object [tension times L].
    r_contact, z_contact : float
        The contact parallel [L].
    z_wall : float
        The height of the film at the wall [L].
    t_contact : float
        The object's meridian parameter of the contact parallel.
    length : float
        The meridian's arc length from the contact line to the wall [L].
    volume_lower : float
        The lower bubble's gas volume [L^3].
    r, z, psi : ndarray
        The meridian at the nodes [L, L, rad]: psi the angle of its tangent to the horizontal.
    steps : int
        RK4 steps over the meridian.
    residual : float
        The norm of Newton's residual at the solution.
    """

    area: float
    dp: float
    Fn_z: float
    Fp_z: float
    r_contact: float
    z_contact: float
    z_wall: float
    t_contact: float
    length: float
    volume_lower: float
    r: np.ndarray
    z: np.ndarray
    psi: np.ndarray
    steps: int
    residual: float

    @property
    def F_z(self) -> float:
        """Vertical film force on the object, Fn_z + Fp_z."""
        return self.Fn_z + self.Fp_z

    @property
    def contact_length(self) -> float:
        """The contact line's length 2 pi r_contact [L]."""
        return 2.0 * math.pi * self.r_contact

    def closest_points(self, r, z):
        """For points (r_k, z_k) of the half plane, the nearest points of the meridian and their
        unit normals (upward side), by Newton on the cubic Hermite interpolant of the nodes (whose
        error is O(ds^4), ~1e-15 at the default steps).

        Parameters
        ----------
        r, z : array_like
            The points [L], of one shape.

        Returns
        -------
        r_star, z_star, n_r, n_z, distance : ndarray
            The nearest meridian points, their unit normals and the signed distances, shaped
            like ``r``.
        """
        r = np.asarray(r, dtype=float)
        z = np.asarray(z, dtype=float)
        shape = r.shape
        r, z = r.ravel(), z.ravel()
        ds = self.length / self.steps
        # nearest node, then Newton on s in the node's interval pair
        d2 = (r[:, None] - self.r[None, :]) ** 2 + (z[:, None] - self.z[None, :]) ** 2 if len(self.r) * len(r) < 4e7 \
            else None
        if d2 is None:
            k = np.array([np.argmin((ri - self.r) ** 2 + (zi - self.z) ** 2) for ri, zi in zip(r, z)])
        else:
            k = np.argmin(d2, axis=1)
        s = k * ds
        for _ in range(30):
            pr, pz, tr, tz, kr, kz = self._hermite(s)
            fr, fz = pr - r, pz - z
            g = fr * tr + fz * tz
            h = tr * tr + tz * tz + fr * kr + fz * kz
            step = g / np.where(np.abs(h) > 1e-300, h, 1.0)
            s = np.clip(s - step, 0.0, self.length)
            if np.max(np.abs(step)) < 1e-15 * self.length:
                break
        pr, pz, tr, tz, _, _ = self._hermite(s)
        nt = np.hypot(tr, tz)
        nr, nz = -tz / nt, tr / nt
        dist = (r - pr) * nr + (z - pz) * nz
        return (pr.reshape(shape), pz.reshape(shape), nr.reshape(shape), nz.reshape(shape), dist.reshape(shape))

    def _hermite(self, s):
        """Position, first and second s-derivatives of the cubic Hermite interpolant at s."""
        ds = self.length / self.steps
        i = np.clip((s / ds).astype(int), 0, self.steps - 1)
        u = s / ds - i
        out = []
        for p, dp in ((self.r, np.cos(self.psi)), (self.z, np.sin(self.psi))):
            p0, p1, m0, m1 = p[i], p[i + 1], dp[i] * ds, dp[i + 1] * ds
            h00 = 2 * u ** 3 - 3 * u ** 2 + 1
            h10 = u ** 3 - 2 * u ** 2 + u
            h01 = -2 * u ** 3 + 3 * u ** 2
            h11 = u ** 3 - u ** 2
            val = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
            d1 = ((6 * u ** 2 - 6 * u) * p0 + (3 * u ** 2 - 4 * u + 1) * m0 + (-6 * u ** 2 + 6 * u) * p1
                  + (3 * u ** 2 - 2 * u) * m1) / ds
            d2 = ((12 * u - 6) * p0 + (6 * u - 4) * m0 + (-12 * u + 6) * p1 + (6 * u - 2) * m1) / ds ** 2
            out.append((val, d1, d2))
        (pr, tr, kr), (pz, tz, kz) = out
        return pr, pz, tr, tz, kr, kz


def _rhs(y, dp, L, L2pi, Lpi):
    """d/du of the state (r, z, psi, area, W), one column per shot (rows are the variables: the
    integration's 4 x 4096 evaluations are numpy calls on short rows, whose count sets its time)."""
    r, psi = y[0], y[2]
    s = np.sin(psi)
    out = np.empty_like(y)
    np.multiply(L, np.cos(psi), out=out[0])
    np.multiply(L, s, out=out[1])
    np.multiply(L, -dp - s / r, out=out[2])
    np.multiply(L2pi, r, out=out[3])
    np.multiply(np.multiply(Lpi, r) * r, s, out=out[4])
    return out


def _shoot(obj: Meridian, theta: float, P: np.ndarray, steps: int, keep: bool = False):
    """Integrate the meridian for each row (t_c, dp, L) of P.  State (r, z, psi, area, W) with
    W = int pi r^2 dz.  Returns the final states (and, with keep, every node of row 0)."""
    t_c, dp, L = P[:, 0], P[:, 1], P[:, 2]
    L2pi, Lpi = L * 2.0 * math.pi, L * math.pi
    r0, z0 = obj.point(t_c)
    tr, tz = obj.down_tangent(t_c)
    nr, nz = obj.outward_normal(t_c)
    dr = math.cos(theta) * tr + math.sin(theta) * nr
    dz = math.cos(theta) * tz + math.sin(theta) * nz
    y = np.stack([r0, z0, np.arctan2(dz, dr), np.zeros_like(t_c), np.zeros_like(t_c)], axis=0)
    h = 1.0 / steps
    nodes = [y[:, 0].copy()] if keep else None
    for _ in range(steps):
        k1 = _rhs(y, dp, L, L2pi, Lpi)
        k2 = _rhs(y + 0.5 * h * k1, dp, L, L2pi, Lpi)
        k3 = _rhs(y + 0.5 * h * k2, dp, L, L2pi, Lpi)
        k4 = _rhs(y + h * k3, dp, L, L2pi, Lpi)
        y = y + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        if keep:
            nodes.append(y[:, 0].copy())
    return y.T.copy(), (np.array(nodes) if keep else None)


def _conditions(obj, r_c, V_t, P, yend):
    V = math.pi * r_c ** 2 * yend[:, 1] - yend[:, 4] - np.array([obj.volume_below(t) for t in P[:, 0]])
    return np.stack([yend[:, 0] - r_c, yend[:, 2], (V - V_t) / (math.pi * r_c ** 2)], axis=1), V


def solve_axisymmetric(obj: Meridian, r_c: float = 4.0, h: float = 10.0, V_t: float | None = None,
                       contact_angle: float = 0.5 * math.pi, steps: int = 4096, tol: float = 1e-13,
                       guess: tuple | None = None) -> AxisymmetricFilm:
    """The equilibrium film around ``obj`` in the tube of radius ``r_c`` and height ``h``.

    ``V_t`` defaults to half the gas volume.  ``contact_angle`` is the angle between the film and
    the object's surface measured inside the lower bubble (pi/2: the wetted object).  ``guess``
    = (t_c, dp, L) starts Newton's method; by default the contact parallel nearest the flat film.
    Raises RuntimeError when Newton's method does not converge (no attached state there).

    Parameters
    ----------
    obj : Meridian
        The object.
    r_c, h : float, optional
        The tube radius and height [L].
    V_t : float, optional
        The lower bubble's gas volume [L^3]; default half the gas.
    contact_angle : float, optional
        The contact angle [rad].
    steps : int, optional
        RK4 steps over the meridian (fourth order in them).
    tol : float, optional
        Newton's tolerance on the residual.
    guess : tuple, optional
        (t_c, dp, L) to start Newton's method from.

    Returns
    -------
    AxisymmetricFilm
        The film.
    """
    if not (r_c > 0 and h > 0):
        raise ValueError(f"r_c and h must be > 0, got r_c = {r_c!r}, h = {h!r}")
    if not (0.0 < contact_angle < math.pi):
        raise ValueError(f"contact_angle must be in (0, pi), got {contact_angle!r}")
    if int(steps) != steps or steps < 16:
        raise ValueError(f"steps must be an integer >= 16, got {steps!r}")
    steps = int(steps)
    if V_t is None:
        V_t = volume_target(r_c, h, obj.volume())
    if guess is None:
        # the height of a flat film holding V_t with half the object below it
        z_flat = (V_t + 0.5 * obj.volume()) / (math.pi * r_c ** 2)
        tt = np.linspace(1e-3, math.pi - 1e-3, 2001)
        t0 = float(tt[np.argmin(np.abs(obj.point(tt)[1] - z_flat))])
        guess = (t0, 0.0, r_c - float(obj.point(t0)[0]))
    P = np.array([guess], dtype=float)
    eps = np.array([1e-7, 1e-7, 1e-7])
    res_norm = np.inf
    for _ in range(60):
        Q = np.repeat(P, 4, axis=0)
        for j in range(3):
            Q[j + 1, j] += eps[j]
        yend, _ = _shoot(obj, contact_angle, Q, steps)
        G, _ = _conditions(obj, r_c, V_t, Q, yend)
        J = ((G[1:] - G[0]) / eps[:, None]).T
        res_norm = float(np.abs(G[0]).max())
        if res_norm < tol:
            break
        d = np.linalg.solve(J, -G[0])
        # damp so that the contact stays on the object and the length positive
        lam = 1.0
        while lam > 1e-4:
            Pn = P[0] + lam * d
            if 0.0 < Pn[0] < math.pi and Pn[2] > 0:
                break
            lam *= 0.5
        P = (P[0] + lam * d)[None, :]
    else:
        raise RuntimeError(f"axisymmetric film: Newton did not converge (residual {res_norm:.2e})")
    if res_norm > 1e-9:
        raise RuntimeError(f"axisymmetric film: Newton did not converge (residual {res_norm:.2e})")
    yend, nodes = _shoot(obj, contact_angle, P, steps, keep=True)
    _, V = _conditions(obj, r_c, V_t, P, yend)
    t_c, dp, L = P[0]
    r_cl, z_cl = (float(v) for v in obj.point(t_c))
    psi_cl = float(nodes[0, 2])
    return AxisymmetricFilm(
        area=float(yend[0, 3]), dp=float(dp), Fn_z=2.0 * math.pi * r_cl * math.sin(psi_cl),
        Fp_z=float(dp) * math.pi * r_cl ** 2, r_contact=r_cl, z_contact=z_cl, z_wall=float(yend[0, 1]),
        t_contact=float(t_c), length=float(L), volume_lower=float(V[0]), r=nodes[:, 0], z=nodes[:, 1],
        psi=nodes[:, 2], steps=steps, residual=res_norm)


def track_axisymmetric(objects, **kw) -> list:
    """Solutions along a sequence of objects (e.g. a sphere at decreasing heights), each Newton
    solve started from the previous solution: the way to reach metastable attached states (a
    sphere below the rest plane) on the branch a descent follows.

    Parameters
    ----------
    objects : iterable of Meridian
        The objects, in the order of the path.
    **kw
        As for :func:`solve_axisymmetric` (``guess`` starts the first solve).

    Returns
    -------
    list of AxisymmetricFilm
        One film per object.
    """
    out, guess = [], kw.pop("guess", None)
    for obj in objects:
        f = solve_axisymmetric(obj, guess=guess, **kw)
        out.append(f)
        guess = (f.t_contact, f.dp, f.length)
    return out
