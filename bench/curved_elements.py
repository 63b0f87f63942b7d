"""What curved (quadratic, P2) triangles would gain over our flat (P1) ones, measured on the exact
film: the interpolation excess of each element type on the same meshes.

The centred sphere at z0 = 4.5 has an exact film (sqfilm.reference.axisymmetric). For each edge
length, the film sqfilm builds and equilibrates gives a mesh; its vertices are moved to their
closest points on the exact film, and

* P1: the flat triangles through those vertices (our discretisation);
* P2: the isoparametric quadratic triangles through the same vertices and, at each edge, the
  closest point of the exact film to the edge's midpoint (on the contact line and the wall these
  lie on the exact boundary circles, so curved edges follow the curved contact line).

For each triangle T the excess of its discrete Lagrangian over the exact film's patch that T
covers (T's closest-point image on the exact surface of revolution) is

    e_T = (A_T - A_T*) - dp dV_T,   dV_T: the volume between T and its patch,

by a 10 x 10 collapsed Gauss rule on the reference triangle: the patch's area, and dV_T as the
integral over the patch of T's height above it along the exact normal (its error is
O(height^2 x curvature) per unit area, 1e-3 of dV_T for P1 at the default edge, less for P2),
both in the exact surface's parametrisation (meridian arc length s, azimuth) through the
closest-point map's Jacobian. Nothing depends on where z = 0 lies, and no exact quantity is
differenced. Printed per edge: faces,
P2 nodes (vertices + edges: the unknowns a quadratic film would solve for), the P1 excess (whose
derivative along the pose is our force error, docs/validation.md section 3.2) against the
core's estimate `interpolation_excess`, the P2 excess, the ratio, the observed orders in the
edge, and the largest gap between a P2 contact edge and the exact contact circle (the chord's sag
for P1).

    PYTHONPATH=python python bench/curved_elements.py [--edges 0.16,0.08,0.04,0.02] [--far 4]

An interpolation excess is what a discretisation's best film errs by at a fixed mesh; the
equilibrium errs by about as much (for P1 on the default mesh: area error 1.07e-3 against the
sampled exact film's excess 1.081e-3, docs/validation.md section 3.2).
"""

import argparse
import math

import numpy as np
from scipy.spatial import cKDTree

import sqfilm
from sqfilm import _core as C
from sqfilm.core import equilibria
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric

Z0 = 4.5


def gauss_triangle(n: int = 10):
    """(u, v, w): points and weights of the collapsed Gauss-Legendre rule on u, v >= 0, u + v <= 1."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    xi, eta = np.meshgrid(x, x, indexing="ij")
    wx, wy = np.meshgrid(w, w, indexing="ij")
    u = xi.ravel()
    v = (eta * (1.0 - xi)).ravel()
    return u, v, (wx * wy * (1.0 - xi)).ravel()


def shape_functions(u, v):
    """Quadratic shape functions and their u, v derivatives at the points, (6, q) each; nodes 0-2
    the corners (0,0), (1,0), (0,1), nodes 3-5 the midpoints of edges 01, 12, 20."""
    w = 1.0 - u - v
    N = np.array([w * (2 * w - 1), u * (2 * u - 1), v * (2 * v - 1), 4 * u * w, 4 * u * v, 4 * v * w])
    Nu = np.array([-(4 * w - 1), 4 * u - 1, 0 * u, 4 * (w - u), 4 * v, -4 * v])
    Nv = np.array([-(4 * w - 1), 0 * u, 4 * v - 1, -4 * u, 4 * u, 4 * (w - v)])
    return N, Nu, Nv


class Meridian:
    """Closest points on the exact film's meridian, with the data the patch Jacobian needs."""

    def __init__(self, truth):
        self.t = truth
        self.tree = cKDTree(np.column_stack([truth.r, truth.z]))
        self.ds = truth.length / truth.steps

    def closest(self, r, z):
        """s, (r*, z*), unit tangent, second derivative and the offset (r, z) - (r*, z*); s clamped to
        the meridian (points beyond its ends go to the contact or wall circle)."""
        _, k = self.tree.query(np.column_stack([r, z]))
        s = k * self.ds
        for _ in range(30):
            pr, pz, tr, tz, kr, kz = self.t._hermite(s)
            dr, dz = r - pr, z - pz
            g = dr * tr + dz * tz
            h = tr * tr + tz * tz - (dr * kr + dz * kz)
            step = g / h
            s_new = np.clip(s + step, 0.0, self.t.length)
            if np.max(np.abs(s_new - s)) < 1e-15:
                s = s_new
                break
            s = s_new
        pr, pz, tr, tz, kr, kz = self.t._hermite(s)
        at_end = (s <= 0.0) | (s >= self.t.length)
        return s, pr, pz, tr, tz, kr, kz, r - pr, z - pz, at_end


def to_exact(mer: Meridian, X):
    """Closest points of the exact film to the points X (m, 3)."""
    r = np.hypot(X[:, 0], X[:, 1])
    _, pr, pz, *_ = mer.closest(r, X[:, 2])
    return np.column_stack([pr * X[:, 0] / r, pr * X[:, 1] / r, pz])


def excess(mer: Meridian, dp: float, P):
    """Per-face excess e_T of elements with nodes P (nf, 6, 3), by the quadrature rule."""
    u, v, w = gauss_triangle()
    N, Nu, Nv = shape_functions(u, v)
    x = np.einsum("iq,fic->fqc", N, P)
    xu = np.einsum("iq,fic->fqc", Nu, P)
    xv = np.einsum("iq,fic->fqc", Nv, P)
    c = np.cross(xu, xv)
    nf, nq = x.shape[:2]
    flat = x.reshape(-1, 3)
    r = np.hypot(flat[:, 0], flat[:, 1])
    s, pr, pz, tr, tz, kr, kz, dr, dz, at_end = mer.closest(r, flat[:, 2])
    # d(r, z, phi)/du along the element, then ds*/du of the closest point (for a point whose
    # closest point is a meridian end, s* does not move)
    def d_rzphi(d):
        d = d.reshape(-1, 3)
        return ((flat[:, 0] * d[:, 0] + flat[:, 1] * d[:, 1]) / r, d[:, 2],
                (flat[:, 0] * d[:, 1] - flat[:, 1] * d[:, 0]) / r ** 2)
    denom = tr * tr + tz * tz - (dr * kr + dz * kz)
    ru, zu, phu = d_rzphi(xu)
    rv, zv, phv = d_rzphi(xv)
    su = np.where(at_end, 0.0, (ru * tr + zu * tz) / denom)
    sv = np.where(at_end, 0.0, (rv * tr + zv * tz) / denom)
    det = np.abs(su * phv - sv * phu).reshape(nf, nq)
    tn = np.hypot(tr, tz)
    # the element's height above the exact film along its upward normal (-z', r')/|t| (the
    # meridian runs from the contact line out to the wall): the volume between the two surfaces
    # is the integral of it over the exact patch, up to O(d^2 curvature) per unit area
    height = ((-tz * dr + tr * dz) / tn).reshape(nf, nq)
    dA = w * pr.reshape(nf, nq) * tn.reshape(nf, nq) * det
    A_h = np.sum(w * np.linalg.norm(c, axis=2), axis=1)
    return (A_h - dA.sum(axis=1)) - dp * np.sum(height * dA, axis=1)


def element_nodes(mer: Meridian, X, F, curved: bool):
    """(nf, 6, 3) nodes: corners X[F], midpoints on the exact film (curved) or of the chords."""
    a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    mids = [0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)]
    if curved:
        nf = len(F)
        mids = np.split(to_exact(mer, np.concatenate(mids)), 3) if nf else mids
    return np.stack([a, b, c] + list(mids), axis=1)


def contact_gap(mer: Meridian, X, F, tags, curved: bool, r_contact: float, z_contact: float):
    """Largest distance of a contact edge's points from the exact contact circle."""
    gaps = [0.0]
    for k in range(3):
        i, j = F[:, k], F[:, (k + 1) % 3]
        on = (tags[i] == 2) & (tags[j] == 2)
        if not on.any():
            continue
        a, b = X[i[on]], X[j[on]]
        m = 0.5 * (a + b)
        if curved:
            m = to_exact(mer, m)
        for t in np.linspace(0.0, 1.0, 11)[1:-1]:
            # the element's edge curve: quadratic through a, m, b
            p = (1 - t) * (1 - 2 * t) * a + 4 * t * (1 - t) * m + t * (2 * t - 1) * b
            d = np.hypot(np.hypot(p[:, 0], p[:, 1]) - r_contact, p[:, 2] - z_contact)
            gaps.append(float(d.max()))
    return max(gaps)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--edges", default="0.16,0.08,0.04,0.02")
    ap.add_argument("--far", type=float, default=4.0, help="edge_far / edge (4: one mesh family)")
    args = ap.parse_args()
    truth = solve_axisymmetric(SphereMeridian(1.0, Z0))
    mer = Meridian(truth)
    rows = []
    print("edge   faces vertices P2 nodes   P1 excess  (core estimate)   P2 excess   P1/P2   contact gap P1 / P2")
    for edge in [float(e) for e in args.edges.split(",")]:
        cfg = sqfilm.Config(lam=2, edge=edge, edge_far=args.far * edge, z0=Z0)
        obj = equilibria.make_object(cfg, cfg.initial_centre(), np.eye(3))
        film, _ = equilibria.build_film(cfg, obj, attached=True)
        equilibria.solve(cfg, film)
        F = np.asarray(film.faces)
        tags = np.asarray(film.tags)
        X = to_exact(mer, np.asarray(film.vertices))
        n_edges = (3 * len(F) + int(np.sum(tags != 0))) // 2  # boundary vertices = boundary edges
        opp = C.face_opposite_vertices(F, len(X))
        estimate = C.interpolation_excess(np.ascontiguousarray(X), F, opp)[0]
        inner = np.all(opp >= 0, axis=1)  # the faces without a boundary edge, as the estimate's
        e1 = excess(mer, truth.dp, element_nodes(mer, X, F[inner], False)).sum()
        e2 = excess(mer, truth.dp, element_nodes(mer, X, F[inner], True)).sum()
        g1 = contact_gap(mer, X, F, tags, False, truth.r_contact, truth.z_contact)
        g2 = contact_gap(mer, X, F, tags, True, truth.r_contact, truth.z_contact)
        rows.append((edge, len(F), e1, e2))
        print(f"{edge:.3f} {len(F):7d} {len(X):8d} {len(X) + n_edges:8d}   {e1:+.3e}  ({estimate:+.3e})    {e2:+.3e}  "
              f"{e1 / e2:7.0f}   {g1:.1e} / {g2:.1e}")
    for (h0, n0, a0, b0), (h1, n1, a1, b1) in zip(rows, rows[1:]):
        o1 = math.log(abs(a0 / a1)) / math.log(h0 / h1)
        o2 = math.log(abs(b0 / b1)) / math.log(h0 / h1)
        print(f"orders {h0:.3f} -> {h1:.3f}: P1 {o1:.2f}, P2 {o2:.2f}")


if __name__ == "__main__":
    main()
