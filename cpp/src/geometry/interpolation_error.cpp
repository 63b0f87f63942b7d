#include "sqfilm/geometry/interpolation_error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace sqfilm {

RowMatX3i face_opposite_vertices(const RowMatX3i& F, int n_vertices) {
  RowMatX3i opp = RowMatX3i::Constant(F.rows(), 3, -1);
  // Faces around each vertex (CSR); the twin of the directed edge (u, v) is the face around v
  // that holds the directed edge (v, u).
  std::vector<int> start(static_cast<size_t>(n_vertices) + 1, 0), list(static_cast<size_t>(3 * F.rows()));
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int j = 0; j < 3; ++j) {
      const int v = F(k, j);
      if (v < 0 || v >= n_vertices) throw Error("face_opposite_vertices: a face index is out of range");
      ++start[v + 1];
    }
  for (int v = 0; v < n_vertices; ++v) start[v + 1] += start[v];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int j = 0; j < 3; ++j) list[fill[F(k, j)]++] = static_cast<int>(k);
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int j = 0; j < 3; ++j) {
      const int u = F(k, (j + 1) % 3), v = F(k, (j + 2) % 3);
      for (int p = start[v]; p < start[v + 1] && opp(k, j) < 0; ++p) {
        const int g = list[p];
        for (int i = 0; i < 3; ++i)
          if (F(g, i) == v && F(g, (i + 1) % 3) == u) opp(k, j) = F(g, (i + 2) % 3);
      }
    }
  return opp;
}

namespace {

// Edge k faces corner k: its end points are corners i, j.
constexpr int kPair[3][2] = {{1, 2}, {2, 0}, {0, 1}};

// The fit's conditioning rho = |det A| / (product of A's row sums of |a|), at which a face's term
// is faded out by the weight 1 / (1 + (kFitFade / rho)^8).  Where the three opposite vertices lie
// so that the quadratic through the six points is nearly undetermined, the heights' departure
// from a quadratic is amplified: the term grows as 1/rho^2.  One such face (rho 7e-4, on the
// curvature-refined film of a tilted cube's rounded edge) makes the film's excess 40 times its
// sum over the other 2000 faces, and its derivative along the pose a force correction 6 times
// the force.  Over the equilibrated films of four descents (92k faces) rho is 0.153 at the median
// and above 0.047 for all but 1e-4 of them, where the weight is 1 - 9e-8 and 1 - 1e-3: a well
// determined fit keeps its term.  A cut instead of the fade would make the excess jump where a
// face crosses it, which the correction's difference quotients would divide by their step.
constexpr double kFitFade = 0.02;

}  // namespace

double interpolation_excess(const RowMatX3d& X, const RowMatX3i& F, const RowMatX3i& opposite, VecXd* per_face) {
  if (opposite.rows() != F.rows()) throw Error("interpolation_excess: opposite must have one row per face");
  if (per_face) per_face->setZero(F.rows());
  double total = 0.0;
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    if (opposite(k, 0) < 0 || opposite(k, 1) < 0 || opposite(k, 2) < 0) continue;
    const Vec3 v0 = X.row(F(k, 0)), v1 = X.row(F(k, 1)), v2 = X.row(F(k, 2));
    // T's frame: v0 at the origin, v1 = (a, 0), v2 = (b, c), normal n.
    const Vec3 d1 = v1 - v0, d2 = v2 - v0;
    const double a = d1.norm();
    const Vec3 cr = d1.cross(d2);
    const double a2 = cr.norm();
    if (!(a > 0) || !(a2 > 0)) continue;
    const Vec3 e1 = d1 / a, n = cr / a2, e2 = n.cross(e1);
    const double b = d2.dot(e1), c = d2.dot(e2);
    // Barycentric coordinates of (x, y): l2 = y / c, l1 = (x - b l2) / a, l0 = 1 - l1 - l2.
    // Row r: the opposite vertex o_r at height h_r = -1/2 sum_m beta_m l_i(o_r) l_j(o_r).
    double A[3][3], h[3];
    for (int r = 0; r < 3; ++r) {
      const Vec3 d = X.row(opposite(k, r)).transpose() - v0;
      const double x = d.dot(e1), y = d.dot(e2);
      const double l2 = y / c, l1 = (x - b * l2) / a, l[3] = {1.0 - l1 - l2, l1, l2};
      for (int m = 0; m < 3; ++m) A[r][m] = -0.5 * l[kPair[m][0]] * l[kPair[m][1]];
      h[r] = d.dot(n);
    }
    // Cramer's rule, on fits conditioned well enough to fade (kFitFade) rather than skip.
    const double c00 = A[1][1] * A[2][2] - A[1][2] * A[2][1];
    const double c01 = A[1][2] * A[2][0] - A[1][0] * A[2][2];
    const double c02 = A[1][0] * A[2][1] - A[1][1] * A[2][0];
    const double det = A[0][0] * c00 + A[0][1] * c01 + A[0][2] * c02;
    double scale = 1.0;
    for (int r = 0; r < 3; ++r) scale *= std::abs(A[r][0]) + std::abs(A[r][1]) + std::abs(A[r][2]);
    if (!(std::abs(det) > 1e-6 * scale)) continue;
    const double rho = std::abs(det) / scale;
    const double c10 = A[0][2] * A[2][1] - A[0][1] * A[2][2];
    const double c11 = A[0][0] * A[2][2] - A[0][2] * A[2][0];
    const double c12 = A[0][1] * A[2][0] - A[0][0] * A[2][1];
    const double c20 = A[0][1] * A[1][2] - A[0][2] * A[1][1];
    const double c21 = A[0][2] * A[1][0] - A[0][0] * A[1][2];
    const double c22 = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    const double beta[3] = {(c00 * h[0] + c10 * h[1] + c20 * h[2]) / det,
                            (c01 * h[0] + c11 * h[1] + c21 * h[2]) / det,
                            (c02 * h[0] + c12 * h[1] + c22 * h[2]) / det};
    // 1/2 int_T |grad q|^2 with q = -1/2 sum_k beta_k l_i l_j; grad(l_i l_j) = l_i g_j + l_j g_i,
    // int l_p l_q = area (1 + delta_pq) / 12.
    const double g[3][2] = {{-1.0 / a, (b - a) / (a * c)}, {1.0 / a, -b / (a * c)}, {0.0, 1.0 / c}};
    double gg[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) gg[i][j] = g[i][0] * g[j][0] + g[i][1] * g[j][1];
    const double area = 0.5 * a * std::abs(c);
    auto I = [](int p, int q) { return p == q ? 2.0 : 1.0; };  // times area / 12
    double sum = 0.0;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        const int i = kPair[p][0], j = kPair[p][1], u = kPair[q][0], w = kPair[q][1];
        sum += beta[p] * beta[q] *
               (I(i, u) * gg[j][w] + I(i, w) * gg[j][u] + I(j, u) * gg[i][w] + I(j, w) * gg[i][u]);
      }
    const double q = kFitFade / rho, q2 = q * q, q4 = q2 * q2;
    const double t = 0.125 * sum * area / 12.0 / (1.0 + q4 * q4);
    total += t;
    if (per_face) (*per_face)[k] = t;
  }
  return total;
}

}  // namespace sqfilm
