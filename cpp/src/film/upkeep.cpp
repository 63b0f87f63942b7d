#include "sqfilm/film/upkeep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sqfilm {

namespace {

// Working copy of positions/tags that can grow while the mesh is edited.
struct Editable {
  Film& film;
  std::vector<Vec3> X;
  std::vector<VertexTag> tags;
  std::vector<double> curv;  // curvature limit of the edge length at each vertex (fixed for one upkeep)
  explicit Editable(Film& f) : film(f), curv(curvature_sizes(f)) {
    X.resize(f.n_vertices());
    for (int v = 0; v < f.n_vertices(); ++v) X[v] = f.X().row(v).transpose();
    tags = f.tags();
  }
  void commit() {
    RowMatX3d M(static_cast<Eigen::Index>(X.size()), 3);
    for (size_t v = 0; v < X.size(); ++v) M.row(v) = X[v].transpose();
    film.X_mut() = std::move(M);
    film.tags_mut() = tags;
    film.refresh_topology();
  }
  Vec3 project(VertexTag t, const Vec3& x) const {
    if (t == VertexTag::Wall) return film.wall().project(x);
    if (t == VertexTag::Object) return film.object().project(x);
    return x;
  }
  // Target length of the edge (a, b), or of an edge from a to a point x.
  double target(int a, int b) const {
    return std::min({film.sizing().at(0.5 * (X[a] + X[b]), film.object()), curv[a], curv[b]});
  }
  double target(int a, const Vec3& x) const {
    return std::min(film.sizing().at(0.5 * (X[a] + x), film.object()), curv[a]);
  }
  void add_vertex(const Vec3& x, VertexTag t, double c) {
    X.push_back(x);
    tags.push_back(t);
    curv.push_back(c);
  }
};

Vec3 face_normal(const Vec3& a, const Vec3& b, const Vec3& c) { return (b - a).cross(c - a); }

double angle_at(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 u = a - p, v = b - p;
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

int split_long_edges(Editable& ed, const UpkeepOptions& opt) {
  HalfedgeMesh& m = ed.film.mesh_mut();
  std::vector<std::pair<double, int>> cand;
  for (int e = 0; e < m.n_halfedges() / 2; ++e) {
    if (!m.edge_alive(e)) continue;
    const int a = m.tail(2 * e), b = m.head(2 * e);
    const double len = (ed.X[a] - ed.X[b]).norm();
    const bool bridge = !m.is_boundary_edge(e) && ed.tags[a] != VertexTag::Interior &&
                        ed.tags[b] != VertexTag::Interior;  // interior edge joining two boundary vertices
    const double t = ed.target(a, b);
    if (len > opt.split_ratio * t || bridge) cand.emplace_back(len / t, e);
  }
  std::sort(cand.rbegin(), cand.rend());
  int n = 0;
  for (const auto& [ratio, e] : cand) {
    const int h = 2 * e;
    const int a = m.tail(h), b = m.head(h);
    const bool boundary = m.is_boundary_edge(e);
    const VertexTag t = boundary ? ed.tags[a] : VertexTag::Interior;
    if (boundary && ed.tags[a] != ed.tags[b]) continue;
    const Vec3 mid = ed.project(t, 0.5 * (ed.X[a] + ed.X[b]));
    const int v = m.split_edge(h);
    ed.add_vertex(mid, t, std::min(ed.curv[a], ed.curv[b]));
    (void)v;
    ++n;
  }
  return n;
}

int collapse_short_edges(Editable& ed, const UpkeepOptions& opt) {
  HalfedgeMesh& m = ed.film.mesh_mut();
  std::vector<std::pair<double, int>> cand;
  for (int e = 0; e < m.n_halfedges() / 2; ++e) {
    if (!m.edge_alive(e)) continue;
    const int a = m.tail(2 * e), b = m.head(2 * e);
    const double len = (ed.X[a] - ed.X[b]).norm();
    const double t = ed.target(a, b);
    if (len < opt.collapse_ratio * t) cand.emplace_back(len / t, e);
  }
  std::sort(cand.begin(), cand.end());
  int n = 0;
  std::vector<int> ring;
  for (const auto& [ratio, e] : cand) {
    if (!m.edge_alive(e)) continue;
    int h = 2 * e;
    int a = m.tail(h), b = m.head(h);
    if ((ed.X[a] - ed.X[b]).norm() >= opt.collapse_ratio * ed.target(a, b)) continue;
    // Remove the interior end (keep boundary vertices on their surfaces).
    if (ed.tags[b] != VertexTag::Interior && ed.tags[a] == VertexTag::Interior) {
      h ^= 1;
      std::swap(a, b);
    }
    if (ed.tags[a] != VertexTag::Interior && ed.tags[b] != VertexTag::Interior &&
        (ed.tags[a] != ed.tags[b] || !m.is_boundary_edge(e)))
      continue;
    if (!m.collapse_ok(h)) continue;
    Vec3 keep = ed.X[a];
    if (ed.tags[a] == VertexTag::Interior) keep = 0.5 * (ed.X[a] + ed.X[b]);
    else if (ed.tags[b] != VertexTag::Interior) keep = ed.project(ed.tags[a], 0.5 * (ed.X[a] + ed.X[b]));
    // Guards: no new long edge, no folded face around either end.
    bool ok = true;
    for (int v : {a, b}) {
      m.outgoing(v, ring);
      for (int g : ring) {
        const int x = m.head(g);
        if (x == a || x == b) continue;
        if ((ed.X[x] - keep).norm() > opt.split_ratio * std::min(ed.target(x, keep), ed.curv[a])) ok = false;
        const int f = m.face(g);
        if (f < 0) continue;
        int i0, i1, i2;
        m.face_vertices(f, i0, i1, i2);
        if (i0 == a || i1 == a || i2 == a) if (i0 == b || i1 == b || i2 == b) continue;  // vanishing face
        Vec3 p[3] = {ed.X[i0], ed.X[i1], ed.X[i2]};
        const Vec3 n0 = face_normal(p[0], p[1], p[2]);
        for (int k = 0; k < 3; ++k) if ((k == 0 ? i0 : k == 1 ? i1 : i2) == v) p[k] = keep;
        const Vec3 n1 = face_normal(p[0], p[1], p[2]);
        if (n1.dot(n0) <= 0.5 * n0.norm() * n1.norm()) ok = false;
      }
      if (!ok) break;
    }
    if (!ok) continue;
    m.collapse_edge(h);
#ifdef SQFILM_DEBUG_MESH
    try { m.validate(); } catch (const std::exception& ex) {
      fprintf(stderr, "collapse %d->%d tags %d %d bd_edge %d: %s\n", a, b, (int)ed.tags[a], (int)ed.tags[b], (int)m.is_boundary_edge(e), ex.what());
      abort();
    }
#endif
    ed.X[a] = keep;
    ed.curv[a] = std::min(ed.curv[a], ed.curv[b]);
    ++n;
  }
  return n;
}

int flip_pass(Editable& ed) {
  HalfedgeMesh& m = ed.film.mesh_mut();
  int n = 0;
  for (int e = 0; e < m.n_halfedges() / 2; ++e) {
    if (!m.edge_alive(e) || m.is_boundary_edge(e)) continue;
    const int h = 2 * e, t = h + 1;
    const int a = m.tail(h), b = m.head(h);
    const int c = m.tail(m.prev(h)), d = m.tail(m.prev(t));
    const double alpha = angle_at(ed.X[c], ed.X[a], ed.X[b]);
    const double beta = angle_at(ed.X[d], ed.X[a], ed.X[b]);
    if (alpha + beta <= M_PI + 1e-9) continue;
    if (ed.tags[c] != VertexTag::Interior && ed.tags[d] != VertexTag::Interior) continue;
    if (!m.flip_ok(e)) continue;
    // New faces (a, d, c) and (d, b, c) must face the same way as the old pair.
    const Vec3 n0 = face_normal(ed.X[a], ed.X[b], ed.X[c]).normalized() + face_normal(ed.X[b], ed.X[a], ed.X[d]).normalized();
    const Vec3 n1 = face_normal(ed.X[a], ed.X[d], ed.X[c]), n2 = face_normal(ed.X[d], ed.X[b], ed.X[c]);
    if (n1.dot(n0) <= 0 || n2.dot(n0) <= 0) continue;
    m.flip_edge(e);
    ++n;
  }
  return n;
}

}  // namespace

std::vector<double> curvature_sizes(const HalfedgeMesh& m, const RowMatX3d& X, double angle, double min_edge) {
  const int n = static_cast<int>(X.rows());
  std::vector<double> size(n, std::numeric_limits<double>::infinity());
  if (!(angle > 0)) return size;
  std::vector<double> kappa(n, 0.0);
  auto face_normal_area2 = [&](int f, Vec3& normal) {  // unit normal; returns twice the area
    int i0, i1, i2;
    m.face_vertices(f, i0, i1, i2);
    const Vec3 a = X.row(i0), b = X.row(i1), c = X.row(i2);
    const Vec3 cr = (b - a).cross(c - a);
    const double a2 = cr.norm();
    normal = cr / std::max(a2, 1e-300);
    return a2;
  };
  // kappa_e: the angle between the normals of the two faces of an interior edge, over the mean of
  // the faces' heights above the edge (the spacing of the two faces across it): the normal
  // curvature across the edge, 1/r for the generator edges of a fine cylinder.
  for (int e = 0; e < m.n_halfedges() / 2; ++e) {
    if (!m.edge_alive(e) || m.is_boundary_edge(e)) continue;
    const int f1 = m.face(2 * e), f2 = m.face(2 * e + 1);
    if (f1 < 0 || f2 < 0) continue;
    const int u = m.tail(2 * e), v = m.head(2 * e);
    const double len = (X.row(u) - X.row(v)).norm();
    Vec3 n1, n2;
    const double a1 = face_normal_area2(f1, n1), a2 = face_normal_area2(f2, n2);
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

int equiangulate(Film& film, int max_passes) {
  Editable ed(film);
  int total = 0;
  for (int p = 0; p < max_passes; ++p) {
    const int n = flip_pass(ed);
    total += n;
    if (n == 0) break;
  }
  ed.commit();
  return total;
}

void vertex_average(Film& film, int passes, double relax) {
  const HalfedgeMesh& m = film.mesh();
  std::vector<int> ring;
  const std::vector<double> curv = curvature_sizes(film);
  for (int p = 0; p < passes; ++p) {
    const RowMatX3d N = film.vertex_normals();
    RowMatX3d X = film.X();
    for (int v = 0; v < film.n_vertices(); ++v) {
      const Vec3 x = film.X().row(v).transpose();
      m.outgoing(v, ring);
      if (film.tags()[v] == VertexTag::Interior) {
        // Area-weighted centroid of the incident faces, density ~ 1/target^2, moved tangentially.
        Vec3 acc = Vec3::Zero();
        double wsum = 0.0;
        for (int g : ring) {
          const int f = m.face(g);
          if (f < 0) continue;
          int i0, i1, i2;
          m.face_vertices(f, i0, i1, i2);
          const Vec3 a = film.X().row(i0), b = film.X().row(i1), c = film.X().row(i2);
          const Vec3 cen = (a + b + c) / 3.0;
          const double h = std::min({film.sizing().at(cen, film.object()), curv[i0], curv[i1], curv[i2]});
          const double w = 0.5 * (b - a).cross(c - a).norm() / (h * h);
          acc += w * cen;
          wsum += w;
        }
        if (wsum <= 0) continue;
        const Vec3 n = N.row(v).transpose();
        Vec3 d = acc / wsum - x;
        d -= d.dot(n) * n;
        X.row(v) = (x + relax * d).transpose();
      } else {
        // Slide along the boundary towards the midpoint of the two boundary neighbours.
        const int hb = m.vertex_halfedge(v);
        const int nxt = m.head(hb), prv = m.tail(m.prev(hb));
        const Vec3 xn = film.X().row(nxt), xp = film.X().row(prv);
        const Vec3 tdir = (xn - xp).normalized();
        const Vec3 d = tdir.dot(0.5 * (xn + xp) - x) * tdir;
        X.row(v) = film.project(v, x + relax * d).transpose();
      }
    }
    film.X_mut() = X;
  }
}

UpkeepReport upkeep(Film& film, const UpkeepOptions& opt) {
  UpkeepReport rep;
  {
    Editable ed(film);
    if (opt.split) rep.splits = split_long_edges(ed, opt);
    if (opt.collapse) rep.collapses = collapse_short_edges(ed, opt);
    if (opt.flip)
      for (int p = 0; p < 6; ++p) {
        const int n = flip_pass(ed);
        rep.flips += n;
        if (n == 0) break;
      }
    ed.commit();
  }
  if (opt.smooth_passes > 0) {
    vertex_average(film, opt.smooth_passes, opt.smooth_relax);
    if (opt.flip) rep.flips += equiangulate(film);
  }
  return rep;
}

}  // namespace sqfilm
