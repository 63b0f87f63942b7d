#include "sqfilm/film/curvature_sizing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sqfilm {

std::vector<double> curvature_sizes(const HalfedgeMesh& m, const RowMatX3d& X, double angle, double min_edge) {
  const int n = static_cast<int>(X.rows());
  std::vector<double> size(n, std::numeric_limits<double>::infinity());
  if (!(angle > 0)) return size;
  std::vector<double> kappa(n, 0.0);
  auto face_normal_area2 = [&](Face f, Vec3& normal) {  // unit normal; returns twice the area
    const std::array<Vertex, 3> v = m.face_vertices(f);
    const Vec3 a = X.row(v[0].idx()), b = X.row(v[1].idx()), c = X.row(v[2].idx());
    const Vec3 cr = (b - a).cross(c - a);
    const double a2 = cr.norm();
    normal = cr / std::max(a2, 1e-300);
    return a2;
  };
  // kappa_e: the angle between the normals of the two faces of an interior edge, over the mean of
  // the faces' heights above the edge (the spacing of the two faces across it): the normal
  // curvature across the edge, 1/r for the generator edges of a fine cylinder.
  for (Edge e : m.edges()) {
    if (m.is_boundary(e)) continue;
    const Halfedge h = HalfedgeMesh::halfedge(e, 0), t = HalfedgeMesh::halfedge(e, 1);
    const int u = m.tail(h).idx(), v = m.head(h).idx();
    const double len = (X.row(u) - X.row(v)).norm();
    Vec3 n1, n2;
    const double a1 = face_normal_area2(m.face(h), n1), a2 = face_normal_area2(m.face(t), n2);
    const double turn = std::atan2(n1.cross(n2).norm(), n1.dot(n2));
    const double spacing = 0.5 * (a1 + a2) / std::max(len, 1e-300);
    const double k = turn / std::max(spacing, 1e-300);
    kappa[u] = std::max(kappa[u], k);
    kappa[v] = std::max(kappa[v], k);
  }
  for (int v = 0; v < n; ++v)
    if (kappa[v] > 0) size[v] = std::max(angle / kappa[v], min_edge);
  return size;
}

std::vector<double> curvature_sizes(const Film& film) {
  const Sizing& s = film.sizing();
  return curvature_sizes(film.mesh(), film.X(), s.curvature_angle, s.min_edge());
}

}  // namespace sqfilm
