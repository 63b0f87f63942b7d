#include "sqfilm/geometry/functionals.hpp"

#include <cmath>

namespace sqfilm {

namespace {
inline Mat3 cross_matrix(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
}  // namespace

double film_area(const RowMatX3d& X, const RowMatX3i& F, RowMatX3d* grad) {
  double area = 0.0;
  if (grad) grad->setZero(X.rows(), 3);
  const double* x = X.data();
  const int* f = F.data();
  const Eigen::Index m = F.rows();
  for (Eigen::Index k = 0; k < m; ++k) {
    const int i0 = f[3 * k], i1 = f[3 * k + 1], i2 = f[3 * k + 2];
    const Vec3 a(x + 3 * i0), b(x + 3 * i1), c(x + 3 * i2);
    const Vec3 u = (b - a).cross(c - a);
    const double nu = u.norm();
    area += 0.5 * nu;
    if (grad && nu > 0.0) {
      // dA/dx_i = 1/2 n x e_i with e_i the edge opposite vertex i (counter-clockwise).
      const Vec3 n = u / (2.0 * nu);
      double* g = grad->data();
      const Vec3 g0 = n.cross(c - b), g1 = n.cross(a - c), g2 = n.cross(b - a);
      for (int d = 0; d < 3; ++d) {
        g[3 * i0 + d] += g0[d];
        g[3 * i1 + d] += g1[d];
        g[3 * i2 + d] += g2[d];
      }
    }
  }
  return area;
}

double film_column_volume(const RowMatX3d& X, const RowMatX3i& F, RowMatX3d* grad) {
  double vol = 0.0;
  if (grad) grad->setZero(X.rows(), 3);
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    const int i[3] = {F(k, 0), F(k, 1), F(k, 2)};
    const Vec3 a = X.row(i[0]), b = X.row(i[1]), c = X.row(i[2]);
    // Projected doubled area s = (b-a) x (c-a) . e_z and mean height.
    const double s = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    const double zs = a.z() + b.z() + c.z();
    vol += zs * s / 6.0;
    if (grad) {
      // ds/dx_i = (y_{i+1} - y_{i+2}), ds/dy_i = (x_{i+2} - x_{i+1}) (cyclic).
      const Vec3 p[3] = {a, b, c};
      for (int j = 0; j < 3; ++j) {
        const Vec3& pn = p[(j + 1) % 3];
        const Vec3& pp = p[(j + 2) % 3];
        (*grad)(i[j], 0) += zs * (pn.y() - pp.y()) / 6.0;
        (*grad)(i[j], 1) += zs * (pp.x() - pn.x()) / 6.0;
        (*grad)(i[j], 2) += s / 6.0;
      }
    }
  }
  return vol;
}

Mat9 triangle_area_hessian(const Vec3& x1, const Vec3& x2, const Vec3& x3) {
  // A = |u|/2, u = x1 x x2 + x2 x x3 + x3 x x1; du/dx_i = [e_i]x with e_i = x_{i+2} - x_{i+1}.
  const Vec3 p[3] = {x1, x2, x3};
  const Vec3 u = (x2 - x1).cross(x3 - x1);
  const double nu = u.norm();
  Mat9 H = Mat9::Zero();
  if (nu == 0.0) return H;
  const Vec3 n = u / nu;
  const Mat3 P = Mat3::Identity() - n * n.transpose();
  Mat3 E[3];
  for (int i = 0; i < 3; ++i) E[i] = cross_matrix(p[(i + 2) % 3] - p[(i + 1) % 3]);
  const Mat3 N = cross_matrix(n);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Mat3 B = E[i].transpose() * P * E[j] / (2.0 * nu);
      // d/dx_j of (1/2) n x e_i at fixed n: e_i = x_{i+2} - x_{i+1}.
      if (j == (i + 2) % 3) B += 0.5 * N;
      if (j == (i + 1) % 3) B -= 0.5 * N;
      H.block<3, 3>(3 * i, 3 * j) = B;
    }
  return H;
}

Mat9 triangle_column_volume_hessian(const Vec3& x1, const Vec3& x2, const Vec3& x3) {
  // V = zs * s / 6, zs = z1+z2+z3, s bilinear in (x, y).  Second derivatives:
  //  d2V/dz_i dz_j = 0;  d2V/dz_i d(x|y)_j = ds/d(x|y)_j / 6;  d2V/d(xy)_i d(xy)_j = zs/6 d2s.
  const Vec3 p[3] = {x1, x2, x3};
  const double zs = x1.z() + x2.z() + x3.z();
  Mat9 H = Mat9::Zero();
  for (int j = 0; j < 3; ++j) {
    const Vec3& pn = p[(j + 1) % 3];
    const Vec3& pp = p[(j + 2) % 3];
    const double dsx = pn.y() - pp.y(), dsy = pp.x() - pn.x();
    for (int i = 0; i < 3; ++i) {
      H(3 * i + 2, 3 * j + 0) += dsx / 6.0;
      H(3 * i + 2, 3 * j + 1) += dsy / 6.0;
      H(3 * j + 0, 3 * i + 2) += dsx / 6.0;
      H(3 * j + 1, 3 * i + 2) += dsy / 6.0;
    }
    // d2s/dx_j dy_k: ds/dx_j = y_{j+1} - y_{j+2}.
    const int jn = (j + 1) % 3, jp = (j + 2) % 3;
    H(3 * j + 0, 3 * jn + 1) += zs / 6.0;
    H(3 * j + 0, 3 * jp + 1) -= zs / 6.0;
    H(3 * jn + 1, 3 * j + 0) += zs / 6.0;
    H(3 * jp + 1, 3 * j + 0) -= zs / 6.0;
  }
  return H;
}

// u = (x1 - x0) x (x2 - x0) is quadratic in the t_i: du/dt_i = a_i = d_i x (x_{i+1} - x_{i+2}),
// d2u/dt_i dt_{i+1} = d_i x d_{i+1} (indices cyclic), d2u/dt_i^2 = 0.
namespace {
struct TriangleAlong {
  Vec3 u, a[3], U[3];  // U[i] = d2u / dt_i dt_{i+1}
  TriangleAlong(const Vec3 x[3], const Vec3 d[3]) {
    u = (x[1] - x[0]).cross(x[2] - x[0]);
    for (int i = 0; i < 3; ++i) {
      a[i] = d[i].cross(x[(i + 1) % 3] - x[(i + 2) % 3]);
      U[i] = d[i].cross(d[(i + 1) % 3]);
    }
  }
  const Vec3& second(int i, int j) const {  // d2u / dt_i dt_j, i != j
    return (j == (i + 1) % 3) ? U[i] : U[j];
  }
};
}  // namespace

Mat3 triangle_area_hessian_along(const Vec3 x[3], const Vec3 d[3]) {
  // A = |u|/2: d2A = (a_i . a_j - (n . a_i)(n . a_j)) / (2 |u|) + n . d2u / 2.
  const TriangleAlong T(x, d);
  Mat3 H = Mat3::Zero();
  const double nu = T.u.norm();
  if (nu == 0.0) return H;
  const Vec3 n = T.u / nu;
  double na[3];
  for (int i = 0; i < 3; ++i) na[i] = n.dot(T.a[i]);
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      double h = (T.a[i].dot(T.a[j]) - na[i] * na[j]) / (2.0 * nu);
      if (i != j) h += 0.5 * n.dot(T.second(i, j));
      H(i, j) = H(j, i) = h;
    }
  return H;
}

Mat3 triangle_column_volume_hessian_along(const Vec3 x[3], const Vec3 d[3]) {
  // V = zs u_z / 6 with zs = z0 + z1 + z2: d2V = (dz_i a_j,z + dz_j a_i,z + zs d2u_z) / 6.
  const TriangleAlong T(x, d);
  const double zs = x[0].z() + x[1].z() + x[2].z();
  Mat3 H;
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      double h = d[i].z() * T.a[j].z() + d[j].z() * T.a[i].z();
      if (i != j) h += zs * T.second(i, j).z();
      H(i, j) = H(j, i) = h / 6.0;
    }
  return H;
}

GapTerms wall_gap(const RowMatX3d& X, const Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>& E,
                  double r, RowMatX3d* grad_area, RowMatX3d* grad_volume) {
  GapTerms out;
  if (grad_area) grad_area->setZero(X.rows(), 3);
  if (grad_volume) grad_volume->setZero(X.rows(), 3);
  for (Eigen::Index k = 0; k < E.rows(); ++k) {
    const int iu = E(k, 0), iv = E(k, 1);
    const double xu = X(iu, 0), yu = X(iu, 1), zu = X(iu, 2);
    const double xv = X(iv, 0), yv = X(iv, 1), zv = X(iv, 2);
    const double cr = xu * yv - yu * xv;
    const double sg = cr >= 0 ? 1.0 : -1.0;
    const double C = std::abs(cr), D = xu * xv + yu * yv;
    const double dth = std::atan2(C, D);
    if (dth <= 0.0) continue;
    const double seg = 0.5 * r * r * (dth - std::sin(dth));
    const double dz = zv - zu;
    const double s = dz / (r * dth);
    const double root = std::sqrt(1.0 + s * s);
    const double zbar = 0.5 * (zu + zv);
    out.area += seg * root;
    out.volume += seg * zbar;
    if (!grad_area && !grad_volume) continue;
    // d(dtheta) = (D dC - C dD) / (C^2 + D^2)
    const double q = 1.0 / (C * C + D * D);
    const double dC[4] = {sg * yv, -sg * xv, -sg * yu, sg * xu};  // d/d(xu, yu, xv, yv)
    const double dD[4] = {xv, yv, xu, yu};
    double dth_d[4];
    for (int j = 0; j < 4; ++j) dth_d[j] = (D * dC[j] - C * dD[j]) * q;
    const double dseg = 0.5 * r * r * (1.0 - std::cos(dth));
    const double ds_dth = -dz / (r * dth * dth);
    const double ds_dz = 1.0 / (r * dth);
    if (grad_area) {
      const double dA_dth = root * dseg + seg * s / root * ds_dth;
      const double dA_dz = seg * s / root * ds_dz;
      (*grad_area)(iu, 0) += dA_dth * dth_d[0];
      (*grad_area)(iu, 1) += dA_dth * dth_d[1];
      (*grad_area)(iv, 0) += dA_dth * dth_d[2];
      (*grad_area)(iv, 1) += dA_dth * dth_d[3];
      (*grad_area)(iu, 2) -= dA_dz;
      (*grad_area)(iv, 2) += dA_dz;
    }
    if (grad_volume) {
      const double dV_dth = zbar * dseg;
      (*grad_volume)(iu, 0) += dV_dth * dth_d[0];
      (*grad_volume)(iu, 1) += dV_dth * dth_d[1];
      (*grad_volume)(iv, 0) += dV_dth * dth_d[2];
      (*grad_volume)(iv, 1) += dV_dth * dth_d[3];
      (*grad_volume)(iu, 2) += 0.5 * seg;
      (*grad_volume)(iv, 2) += 0.5 * seg;
    }
  }
  return out;
}

}  // namespace sqfilm
