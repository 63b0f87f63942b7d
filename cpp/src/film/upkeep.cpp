#include "sqfilm/film/upkeep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "sqfilm/film/curvature_sizing.hpp"
#include "sqfilm/film/quality.hpp"
#include "sqfilm/film/vertex_average.hpp"

namespace sqfilm {

namespace {

// The edit of one upkeep: the film's mesh with its positions and tags, the film's surfaces and
// sizing, and the curvature limit of the edge length at each vertex (measured once per upkeep;
// a new vertex inherits the smaller limit of the edge it splits).
struct Remesher {
  const Film& film;
  HalfedgeMesh& m;
  VertexPositions& X;
  VertexData<VertexTag>& tags;
  VertexData<double> curv;

  Remesher(const Film& f, Film::TopologyEdit& edit, std::vector<double> curvature)
      : film(f), m(edit.mesh), X(edit.X), tags(edit.tags), curv(edit.mesh, std::move(curvature)) {}

  Vec3 project(VertexTag t, const Vec3& x) const {
    if (t == VertexTag::Wall) return film.wall().project(x);
    if (t == VertexTag::Object) return film.object().project(x);
    return x;
  }
  // Target length of the edge (a, b), or of an edge from a to a point x.
  double target(Vertex a, Vertex b) const {
    return std::min({film.sizing().at(0.5 * (X[a] + X[b]), film.object()), curv[a], curv[b]});
  }
  double target(Vertex a, const Vec3& x) const {
    return std::min(film.sizing().at(0.5 * (X[a] + x), film.object()), curv[a]);
  }
  bool interior(Vertex v) const { return tags[v] == VertexTag::Interior; }
};

Vec3 face_normal(const Vec3& a, const Vec3& b, const Vec3& c) { return (b - a).cross(c - a); }

double angle_at(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 u = a - p, v = b - p;
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

// Splits every edge longer than split_ratio times its target, longest (relative) first, and every
// interior edge joining two boundary vertices (such an edge would keep a face from relaxing).  A
// boundary edge splits at its midpoint projected onto its surface.
int split_long_edges(Remesher& r, const UpkeepOptions& opt) {
  HalfedgeMesh& m = r.m;
  std::vector<std::pair<double, Edge>> cand;
  for (Edge e : m.edges()) {
    const Halfedge h = HalfedgeMesh::halfedge(e);
    const Vertex a = m.tail(h), b = m.head(h);
    const double len = (r.X[a] - r.X[b]).norm();
    const bool bridge = !m.is_boundary(e) && !r.interior(a) && !r.interior(b);
    const double t = r.target(a, b);
    if (len > opt.split_ratio * t || bridge) cand.emplace_back(len / t, e);
  }
  std::sort(cand.rbegin(), cand.rend());
  int n = 0;
  for (const auto& [ratio, e] : cand) {
    const Halfedge h = HalfedgeMesh::halfedge(e);
    const Vertex a = m.tail(h), b = m.head(h);
    const bool boundary = m.is_boundary(e);
    if (boundary && r.tags[a] != r.tags[b]) continue;
    const VertexTag t = boundary ? r.tags[a] : VertexTag::Interior;
    const Vec3 mid = r.project(t, 0.5 * (r.X[a] + r.X[b]));
    const Vertex v = m.split_edge(h);
    r.X.set(v, mid);
    r.tags[v] = t;
    r.curv[v] = std::min(r.curv[a], r.curv[b]);
    ++n;
  }
  return n;
}

// True if moving the vertices a and b of an edge to `keep` folds no face around them (a face
// normal turning by 60 degrees or more) and makes no edge longer than max_ratio times its target.
bool collapse_keeps_shape(const Remesher& r, Vertex a, Vertex b, const Vec3& keep, double max_ratio,
                          std::vector<Halfedge>& ring) {
  const HalfedgeMesh& m = r.m;
  for (Vertex v : {a, b}) {
    m.outgoing(v, ring);
    for (Halfedge g : ring) {
      const Vertex x = m.head(g);
      if (x == a || x == b) continue;
      if ((r.X[x] - keep).norm() > max_ratio * std::min(r.target(x, keep), r.curv[a])) return false;
      if (m.is_boundary(g)) continue;
      const std::array<Vertex, 3> f = m.face_vertices(m.face(g));
      const bool has_a = f[0] == a || f[1] == a || f[2] == a;
      const bool has_b = f[0] == b || f[1] == b || f[2] == b;
      if (has_a && has_b) continue;  // a face that vanishes with the edge
      Vec3 p[3] = {r.X[f[0]], r.X[f[1]], r.X[f[2]]};
      const Vec3 n0 = face_normal(p[0], p[1], p[2]);
      for (int k = 0; k < 3; ++k)
        if (f[k] == v) p[k] = keep;
      const Vec3 n1 = face_normal(p[0], p[1], p[2]);
      if (n1.dot(n0) <= 0.5 * n0.norm() * n1.norm()) return false;
    }
  }
  return true;
}

// True if collapsing b into the boundary vertex a would join a by an interior edge to a vertex of
// another boundary loop: the film pinched between the object and the wall, where they are closer
// than an edge.  The split of that edge and this collapse would undo each other, upkeep after upkeep.
bool joins_other_loop(const Remesher& r, Vertex a, Vertex b, std::vector<Halfedge>& ring) {
  r.m.outgoing(b, ring);
  for (Halfedge g : ring) {
    const Vertex x = r.m.head(g);
    if (x != a && !r.interior(x) && r.tags[x] != r.tags[a]) return true;
  }
  return false;
}

// Collapses the edge e if the rules allow it: the interior end goes
// (boundary vertices stay on their surfaces); an edge of two boundary vertices collapses only
// along its own loop, to its midpoint projected onto the surface; an edge of two interior
// vertices collapses to its midpoint; no edge is left longer than max_ratio times its target.
// Returns whether it did.
bool try_collapse(Remesher& r, Edge e, double max_ratio, std::vector<Halfedge>& ring) {
  HalfedgeMesh& m = r.m;
  Halfedge h = HalfedgeMesh::halfedge(e);
  Vertex a = m.tail(h), b = m.head(h);
  if (!r.interior(b) && r.interior(a)) {
    h = HalfedgeMesh::twin(h);
    std::swap(a, b);
  }
  if (!r.interior(a) && !r.interior(b) && (r.tags[a] != r.tags[b] || !m.is_boundary(e))) return false;
  if (!m.collapse_ok(h)) return false;
  if (!r.interior(a) && joins_other_loop(r, a, b, ring)) return false;
  Vec3 keep = r.X[a];
  if (r.interior(a)) keep = 0.5 * (r.X[a] + r.X[b]);
  else if (!r.interior(b)) keep = r.project(r.tags[a], 0.5 * (r.X[a] + r.X[b]));
  if (!collapse_keeps_shape(r, a, b, keep, max_ratio, ring)) return false;
  m.collapse_edge(h);
  r.X.set(a, keep);
  r.curv[a] = std::min(r.curv[a], r.curv[b]);
  return true;
}

// Collapses every edge shorter than collapse_ratio times its target, shortest (relative) first.
int collapse_short_edges(Remesher& r, const UpkeepOptions& opt) {
  HalfedgeMesh& m = r.m;
  std::vector<std::pair<double, Edge>> cand;
  for (Edge e : m.edges()) {
    const Halfedge h = HalfedgeMesh::halfedge(e);
    const Vertex a = m.tail(h), b = m.head(h);
    const double len = (r.X[a] - r.X[b]).norm();
    const double t = r.target(a, b);
    if (len < opt.collapse_ratio * t) cand.emplace_back(len / t, e);
  }
  std::sort(cand.begin(), cand.end());
  int n = 0;
  std::vector<Halfedge> ring;
  for (const auto& [ratio, e] : cand) {
    if (!m.is_alive(e)) continue;
    const Halfedge h = HalfedgeMesh::halfedge(e);
    if ((r.X[m.tail(h)] - r.X[m.head(h)]).norm() >= opt.collapse_ratio * r.target(m.tail(h), m.head(h))) continue;
    n += try_collapse(r, e, opt.split_ratio, ring);
  }
  return n;
}

// True if e, a chord of a boundary loop, is the base of a needle: in its face the angle opposite
// e is the face's smallest and below the bound (cos_bound its cosine).  Only chords: inside the
// film, with every edge between collapse_ratio and split_ratio times a slowly varying target, an
// angle stays above ~22°; and where the film runs between the object and the wall, closer than
// an edge, its triangles are thin by nature and collapsing them would close the gap.
bool needle_base(const Remesher& r, Edge e, double cos_bound) {
  const HalfedgeMesh& m = r.m;
  if (!m.is_boundary(e)) return false;
  for (int s = 0; s < 2; ++s) {
    const Halfedge h = HalfedgeMesh::halfedge(e, s);
    if (m.is_boundary(h)) continue;
    const Vec3 a = r.X[m.tail(h)], b = r.X[m.head(h)], c = r.X[m.head(m.next(h))];
    const double ab = (a - b).squaredNorm();
    if (ab > (b - c).squaredNorm() || ab > (c - a).squaredNorm()) continue;  // the smallest angle faces the shortest edge
    if (angle_below(a - c, b - c, cos_bound)) return true;
  }
  return false;
}

// The bases of the mesh's needles (needle_angle_deg) shorter than needle_chord_ratio times their
// target, shortest (relative) first.
std::vector<std::pair<double, Edge>> needle_bases(const Remesher& r, double cos_bound, const UpkeepOptions& opt) {
  const HalfedgeMesh& m = r.m;
  std::vector<std::pair<double, Edge>> cand;
  for (Edge e : m.edges()) {
    if (!needle_base(r, e, cos_bound)) continue;
    const Halfedge h = HalfedgeMesh::halfedge(e);
    const Vertex a = m.tail(h), b = m.head(h);
    const double ratio = (r.X[a] - r.X[b]).norm() / r.target(a, b);
    if (ratio < opt.needle_chord_ratio) cand.emplace_back(ratio, e);
  }
  std::sort(cand.begin(), cand.end());
  return cand;
}

// Collapses those of the candidates that are still needles' bases, under the same rules but for
// the longest edge they may leave: kUpkeepAskSlack times split_ratio (see
// UpkeepOptions::needle_chord_ratio).
int collapse_needles(Remesher& r, const std::vector<std::pair<double, Edge>>& cand, double cos_bound,
                     const UpkeepOptions& opt) {
  int n = 0;
  std::vector<Halfedge> ring;
  for (const auto& [ratio, e] : cand)
    if (r.m.is_alive(e) && needle_base(r, e, cos_bound)) n += try_collapse(r, e, kUpkeepAskSlack * opt.split_ratio, ring);
  return n;
}

// Marks every edge of every face around v: the edges whose flip test a flip at v can change
// (their faces, the degree of their ends, or whether the edge joining their opposite vertices
// exists).
void mark_around(const HalfedgeMesh& m, Vertex v, std::vector<char>& dirty, std::vector<Halfedge>& ring) {
  m.outgoing(v, ring);
  for (Halfedge g : ring) {
    dirty[HalfedgeMesh::edge(g).idx()] = 1;
    if (!m.is_boundary(g)) dirty[HalfedgeMesh::edge(m.next(g)).idx()] = 1;
  }
}

// One pass of Delaunay flips over the interior edges (not between two boundary vertices, and only
// if both new faces keep the orientation of the old pair).  Only the edges marked dirty are
// tested: an edge whose test nothing has changed since it last failed would fail again, so the
// passes flip exactly what testing every edge would, in the same order.
int flip_pass(HalfedgeMesh& m, const VertexPositions& X, const VertexData<VertexTag>& tags,
              std::vector<char>& dirty, std::vector<Halfedge>& ring) {
  int n = 0;
  for (Edge e : m.edges()) {
    if (!dirty[e.idx()]) continue;
    dirty[e.idx()] = 0;
    if (m.is_boundary(e)) continue;
    const Halfedge h = HalfedgeMesh::halfedge(e, 0), t = HalfedgeMesh::halfedge(e, 1);
    const Vertex a = m.tail(h), b = m.head(h);
    const Vertex c = m.tail(m.prev(h)), d = m.tail(m.prev(t));
    const Vec3 xa = X[a], xb = X[b], xc = X[c], xd = X[d];
    const double alpha = angle_at(xc, xa, xb);
    const double beta = angle_at(xd, xa, xb);
    if (alpha + beta <= M_PI + 1e-9) continue;
    if (tags[c] != VertexTag::Interior && tags[d] != VertexTag::Interior) continue;
    if (!m.flip_ok(e)) continue;
    // The new faces (a, d, c) and (d, b, c) must face the way the old pair did.
    const Vec3 n0 = face_normal(xa, xb, xc).normalized() + face_normal(xb, xa, xd).normalized();
    const Vec3 n1 = face_normal(xa, xd, xc), n2 = face_normal(xd, xb, xc);
    if (n1.dot(n0) <= 0 || n2.dot(n0) <= 0) continue;
    m.flip_edge(e);
    for (Vertex v : {a, b, c, d}) mark_around(m, v, dirty, ring);
    ++n;
  }
  return n;
}

int flip_passes(HalfedgeMesh& m, const VertexPositions& X, const VertexData<VertexTag>& tags, int max_passes) {
  // Flips keep the edges' indices (flip_edge turns an edge in place).
  std::vector<char> dirty(static_cast<size_t>(m.n_edges_capacity()), 1);
  std::vector<Halfedge> ring;
  int total = 0;
  for (int p = 0; p < max_passes; ++p) {
    const int n = flip_pass(m, X, tags, dirty, ring);
    total += n;
    if (n == 0) break;
  }
  return total;
}

}  // namespace

int equiangulate(Film& film, int max_passes) {
  int total = 0;
  film.edit_topology([&](Film::TopologyEdit& edit) { total = flip_passes(edit.mesh, edit.X, edit.tags, max_passes); });
  return total;
}

UpkeepReport upkeep(Film& film, const UpkeepOptions& opt) {
  if (!(opt.needle_angle_deg >= 0.0 && opt.needle_angle_deg < 60.0))
    throw Error("upkeep: needle_angle_deg must be in [0, 60) degrees, got " + std::to_string(opt.needle_angle_deg));
  if (!(opt.needle_chord_ratio >= 0.0 && std::isfinite(opt.needle_chord_ratio)))
    throw Error("upkeep: needle_chord_ratio must be a finite number >= 0, got " + std::to_string(opt.needle_chord_ratio));
  UpkeepReport rep;
  std::vector<double> curv = curvature_sizes(film);
  film.edit_topology([&](Film::TopologyEdit& edit) {
    Remesher r(film, edit, std::move(curv));
    if (opt.split) rep.splits = split_long_edges(r, opt);
    if (opt.collapse) {
      // The needles the splits left, collapsed after the short edges (which remove some of
      // them); a needle these collapses make is left to the next upkeep, if it lasts.
      const double cos_needle = std::cos(opt.needle_angle_deg * M_PI / 180.0);
      std::vector<std::pair<double, Edge>> needles;
      if (opt.needle_angle_deg > 0) needles = needle_bases(r, cos_needle, opt);
      rep.collapses = collapse_short_edges(r, opt);
      rep.collapses += collapse_needles(r, needles, cos_needle, opt);
    }
    if (opt.flip) rep.flips = flip_passes(r.m, r.X, r.tags, 6);
  });
  if (opt.smooth_passes > 0) {
    vertex_average(film, VertexAverageOptions{opt.smooth_passes, opt.smooth_relax});
    if (opt.flip) rep.flips += equiangulate(film);
  }
  return rep;
}

}  // namespace sqfilm
