// Mesh quality figures and the CGAL self-intersection test used by validity checks.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <cmath>

#include "sqfilm/film/quality.hpp"

namespace sqfilm {

MeshQuality mesh_quality(const Film& film) {
  MeshQuality q;
  q.min_angle_deg = 180.0;
  q.max_angle_deg = 0.0;
  q.min_edge_ratio = 1e300;
  q.max_edge_ratio = 0.0;
  const RowMatX3i& F = film.faces();
  const RowMatX3d& X = film.X();
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    for (int j = 0; j < 3; ++j) {
      const Vec3 p = X.row(F(k, j)), a = X.row(F(k, (j + 1) % 3)), b = X.row(F(k, (j + 2) % 3));
      const Vec3 u = a - p, v = b - p;
      const double ang = std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / M_PI;
      q.min_angle_deg = std::min(q.min_angle_deg, ang);
      q.max_angle_deg = std::max(q.max_angle_deg, ang);
      const double len = (a - p).norm();
      const double t = film.sizing().at(0.5 * (a + p), film.object());
      q.min_edge_ratio = std::min(q.min_edge_ratio, len / t);
      q.max_edge_ratio = std::max(q.max_edge_ratio, len / t);
    }
  }
  return q;
}

double min_angle_deg(const Film& film) {
  double m = 180.0;
  const RowMatX3i& F = film.faces();
  const RowMatX3d& X = film.X();
  for (Eigen::Index k = 0; k < F.rows(); ++k)
    for (int j = 0; j < 3; ++j) {
      const Vec3 p = X.row(F(k, j)), a = X.row(F(k, (j + 1) % 3)), b = X.row(F(k, (j + 2) % 3));
      const Vec3 u = a - p, v = b - p;
      m = std::min(m, std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / M_PI);
    }
  return m;
}

bool self_intersects(const Film& film) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SM = CGAL::Surface_mesh<K::Point_3>;
  SM sm;
  std::vector<SM::Vertex_index> vid(film.n_vertices());
  for (int v = 0; v < film.n_vertices(); ++v)
    vid[v] = sm.add_vertex(K::Point_3(film.X()(v, 0), film.X()(v, 1), film.X()(v, 2)));
  const RowMatX3i& F = film.faces();
  for (Eigen::Index k = 0; k < F.rows(); ++k) sm.add_face(vid[F(k, 0)], vid[F(k, 1)], vid[F(k, 2)]);
  return CGAL::Polygon_mesh_processing::does_self_intersect(sm);
}

}  // namespace sqfilm
