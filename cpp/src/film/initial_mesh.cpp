#include "sqfilm/film/initial_mesh.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Delaunay_mesh_criteria_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>
#include <functional>
#include <map>

namespace sqfilm {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Delaunay_mesh_vertex_base_2<K>;
using Fb = CGAL::Delaunay_mesh_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using Point2 = K::Point_2;

// Delaunay refinement criteria with a position-dependent size bound: a face is imperatively bad
// when its longest edge exceeds the local target edge length (evaluated at its centroid).
class GradedCriteria : public CGAL::Delaunay_mesh_criteria_2<CDT> {
 public:
  using Base = CGAL::Delaunay_mesh_criteria_2<CDT>;
  using SizeFn = std::function<double(double, double)>;

  struct Quality : public std::pair<double, double> {  // (squared min sine, size ratio)
    Quality() = default;
    Quality(double sine, double size) : std::pair<double, double>(sine, size) {}
    double sine() const { return first; }
    double size() const { return second; }
    bool operator<(const Quality& q) const {
      if (size() > 1) return q.size() > 1 ? size() > q.size() : true;
      if (q.size() > 1) return false;
      return sine() < q.sine();
    }
  };

  class Is_bad : public Base::Is_bad {
   public:
    Is_bad(double aspect, const SizeFn& size, const K& traits) : Base::Is_bad(aspect, traits), size_(size) {}
    CGAL::Mesh_2::Face_badness operator()(const Quality q) const {
      if (q.size() > 1) return CGAL::Mesh_2::IMPERATIVELY_BAD;
      return q.sine() < this->B ? CGAL::Mesh_2::BAD : CGAL::Mesh_2::NOT_BAD;
    }
    CGAL::Mesh_2::Face_badness operator()(const CDT::Face_handle& fh, Quality& q) const {
      const Point2& a = fh->vertex(0)->point();
      const Point2& b = fh->vertex(1)->point();
      const Point2& c = fh->vertex(2)->point();
      const double la = CGAL::to_double(CGAL::squared_distance(b, c));
      const double lb = CGAL::to_double(CGAL::squared_distance(c, a));
      const double lc = CGAL::to_double(CGAL::squared_distance(a, b));
      const double lmax = std::max({la, lb, lc});
      const double lmin = std::min({la, lb, lc});
      const double area = 2.0 * CGAL::to_double(CGAL::area(a, b, c));
      const double sine = (area * area) / (lmax * (la + lb + lc - lmax - lmin) + 1e-300);
      const double cx = (a.x() + b.x() + c.x()) / 3.0, cy = (a.y() + b.y() + c.y()) / 3.0;
      const double h = size_(cx, cy);
      q = Quality(sine, lmax / (h * h));
      return operator()(q);
    }

   private:
    SizeFn size_;
  };

  GradedCriteria(double aspect, SizeFn size) : Base(aspect), size_(std::move(size)) {}
  Is_bad is_bad_object() const { return Is_bad(this->bound(), size_, this->traits); }

 private:
  SizeFn size_;
};

struct Lifted {
  RowMatX3i F;
  RowMatX3d X;
  std::vector<VertexTag> tags;
};

// Meshes the disk of radius r minus the polygon `hole` (may be empty) and lifts it to z.
Lifted mesh_region(const Cylinder& wall, const RowMatX3d& hole, const Vec3& hole_seed, double z,
                   const Sizing& sizing, const SuperQuadric& object,
                   const std::function<Vec3(const Vec3&)>& project_hole) {
  CDT cdt;
  const double r = wall.radius;
  const double h_wall = sizing.at(Vec3(r, 0, z), object);
  const int n_out = std::max(12, static_cast<int>(std::ceil(2 * M_PI * r / h_wall)));
  std::vector<CDT::Vertex_handle> outer;
  for (int i = 0; i < n_out; ++i) {
    const double t = 2 * M_PI * i / n_out;
    outer.push_back(cdt.insert(Point2(r * std::cos(t), r * std::sin(t))));
  }
  for (int i = 0; i < n_out; ++i) cdt.insert_constraint(outer[i], outer[(i + 1) % n_out]);
  std::vector<CDT::Vertex_handle> inner;
  for (Eigen::Index i = 0; i < hole.rows(); ++i) inner.push_back(cdt.insert(Point2(hole(i, 0), hole(i, 1))));
  for (size_t i = 0; i < inner.size(); ++i) cdt.insert_constraint(inner[i], inner[(i + 1) % inner.size()]);

  auto size2d = [&](double x, double y) { return sizing.at(Vec3(x, y, z), object); };
  std::vector<Point2> seeds;
  if (hole.rows() > 0) seeds.emplace_back(hole_seed.x(), hole_seed.y());
  CGAL::refine_Delaunay_mesh_2(cdt, seeds.begin(), seeds.end(), GradedCriteria(0.125, size2d), false);

  // Collect in-domain faces; classify vertices on constrained edges by which polygon they lie on.
  std::map<CDT::Vertex_handle, int> index;
  std::vector<Vec3> pts;
  std::vector<VertexTag> tags;
  auto id = [&](CDT::Vertex_handle v) {
    auto it = index.find(v);
    if (it != index.end()) return it->second;
    const int k = static_cast<int>(pts.size());
    index.emplace(v, k);
    pts.emplace_back(v->point().x(), v->point().y(), z);
    tags.push_back(VertexTag::Interior);
    return k;
  };
  std::vector<std::array<int, 3>> faces;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (!f->is_in_domain()) continue;
    faces.push_back({id(f->vertex(0)), id(f->vertex(1)), id(f->vertex(2))});
  }
  for (auto e = cdt.finite_edges_begin(); e != cdt.finite_edges_end(); ++e) {
    if (!cdt.is_constrained(*e)) continue;
    for (int s : {1, 2}) {
      const auto v = e->first->vertex((e->second + s) % 3);
      auto it = index.find(v);
      if (it == index.end()) continue;
      const Vec3& p = pts[it->second];
      const bool on_wall = std::abs(std::hypot(p.x(), p.y()) - r) < 0.25 * h_wall;
      tags[it->second] = on_wall ? VertexTag::Wall : VertexTag::Object;
    }
  }
  Lifted out;
  out.X.resize(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) {
    Vec3 p = pts[i];
    if (tags[i] == VertexTag::Wall) p = wall.project(p);
    if (tags[i] == VertexTag::Object) p = project_hole(p);
    out.X.row(i) = p.transpose();
  }
  out.tags = tags;
  out.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t k = 0; k < faces.size(); ++k) {
    // CGAL faces are counter-clockwise in the plane: normals up.
    for (int j = 0; j < 3; ++j) out.F(k, j) = faces[k][j];
  }
  return out;
}

// Deepest point of the object in the plane z = z0 (minimises phi over the plane).
Vec3 deepest_point_in_plane(const SuperQuadric& sq, double z0) {
  Vec3 x(sq.centre().x(), sq.centre().y(), z0);
  for (int it = 0; it < 200; ++it) {
    Vec3 g = sq.gradient(x);
    g.z() = 0.0;
    if (g.norm() < 1e-13) break;
    // Backtracking descent on phi restricted to the plane.
    double t = 0.5 * sq.scale();
    const double f0 = sq.level(x);
    while (t > 1e-14 && sq.level(x - t * g) > f0 - 0.25 * t * g.squaredNorm()) t *= 0.5;
    x -= t * g;
  }
  return x;
}

// Point where the ray s0 + t d (horizontal) leaves the object.
Vec3 ray_exit(const SuperQuadric& sq, const Vec3& s0, const Vec3& d) {
  double lo = 0.0, hi = 2.0 * sq.scale();
  while (sq.level(s0 + hi * d) < 0) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double m = 0.5 * (lo + hi);
    (sq.level(s0 + m * d) < 0 ? lo : hi) = m;
  }
  // Newton polish in t for a point exactly on the surface.
  double t = 0.5 * (lo + hi);
  for (int it = 0; it < 5; ++it) {
    const Vec3 x = s0 + t * d;
    const double f = sq.level(x), df = sq.gradient(x).dot(d);
    if (df <= 0) break;
    t -= f / df;
  }
  return s0 + t * d;
}

}  // namespace

RowMatX3d plane_section(const SuperQuadric& object, double z_plane, double spacing) {
  const Vec3 s0 = deepest_point_in_plane(object, z_plane);
  if (object.level(s0) >= -1e-9 * object.scale()) return RowMatX3d(0, 3);
  // Fine polar sampling, then resampling at equal arc length.
  const int n_fine = 4096;
  std::vector<Vec3> fine(n_fine);
  std::vector<double> s(n_fine + 1, 0.0);
  for (int i = 0; i < n_fine; ++i) {
    const double t = 2 * M_PI * i / n_fine;
    fine[i] = ray_exit(object, s0, Vec3(std::cos(t), std::sin(t), 0.0));
  }
  for (int i = 0; i < n_fine; ++i) s[i + 1] = s[i] + (fine[(i + 1) % n_fine] - fine[i]).norm();
  const double L = s[n_fine];
  const int n = std::max(8, static_cast<int>(std::ceil(L / spacing)));
  RowMatX3d out(n, 3);
  int j = 0;
  for (int k = 0; k < n; ++k) {
    const double target = L * k / n;
    while (s[j + 1] < target) ++j;
    const double f = (target - s[j]) / std::max(s[j + 1] - s[j], 1e-300);
    const Vec3 p = fine[j] + f * (fine[(j + 1) % n_fine] - fine[j]);
    const Vec3 d = Vec3(p.x() - s0.x(), p.y() - s0.y(), 0.0).normalized();
    out.row(k) = ray_exit(object, s0, d).transpose();
  }
  return out;
}

Film make_free_film(const Cylinder& wall, const SuperQuadric& object, double z_plane,
                    double target_volume, const Sizing& sizing) {
  Lifted m = mesh_region(wall, RowMatX3d(0, 3), Vec3::Zero(), z_plane, sizing, object,
                         [](const Vec3& p) { return p; });
  HalfedgeMesh mesh(m.F, static_cast<int>(m.X.rows()));
  Film film(std::move(mesh), std::move(m.X), std::move(m.tags), wall, object, target_volume, sizing);
  film.set_object_below(object.z_max() < z_plane);
  return film;
}

Film make_attached_film(const Cylinder& wall, const SuperQuadric& object, double z_plane,
                        double target_volume, const Sizing& sizing) {
  const RowMatX3d hole = plane_section(object, z_plane, sizing.edge_near);
  if (hole.rows() == 0)
    throw Error("the plane z = " + std::to_string(z_plane) + " does not cut the object");
  const Vec3 s0 = deepest_point_in_plane(object, z_plane);
  auto project_hole = [&](const Vec3& p) {
    const Vec3 d = Vec3(p.x() - s0.x(), p.y() - s0.y(), 0.0).normalized();
    return ray_exit(object, s0, d);
  };
  Lifted m = mesh_region(wall, hole, s0, z_plane, sizing, object, project_hole);
  HalfedgeMesh mesh(m.F, static_cast<int>(m.X.rows()));
  Film film(std::move(mesh), std::move(m.X), std::move(m.tags), wall, object, target_volume, sizing);
  film.project_boundary();  // from the in-plane cut to the surface to machine precision
  return film;
}

}  // namespace sqfilm
