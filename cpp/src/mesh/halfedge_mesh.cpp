#include "sqfilm/mesh/halfedge_mesh.hpp"

#include <algorithm>
#include <unordered_map>

#include "sqfilm/mesh/mesh_data.hpp"

namespace sqfilm {

HalfedgeMesh::HalfedgeMesh(const RowMatX3i& F, int n_vertices) {
  v_he_.assign(n_vertices, Halfedge());
  std::unordered_map<long long, int> edge_of;
  edge_of.reserve(F.rows() * 2);
  auto key = [n_vertices](int u, int v) {
    return static_cast<long long>(std::min(u, v)) * n_vertices + std::max(u, v);
  };
  for (int f = 0; f < F.rows(); ++f) {
    Halfedge hs[3];
    for (int k = 0; k < 3; ++k) {
      const int u = F(f, k), v = F(f, (k + 1) % 3);
      if (u < 0 || u >= n_vertices || v < 0 || v >= n_vertices || u == v)
        throw Error("face " + std::to_string(f) + " has an invalid vertex index");
      auto it = edge_of.find(key(u, v));
      Halfedge h;
      if (it == edge_of.end()) {
        h = new_edge();
        he_vert_[h] = Vertex(u);
        he_vert_[twin(h)] = Vertex(v);
        edge_of.emplace(key(u, v), edge(h).idx());
      } else {
        h = halfedge(Edge(it->second));
        if (he_vert_[h].idx() != u) h = twin(h);
        if (he_vert_[h].idx() != u || he_face_[h].is_valid())
          throw Error("faces are not a consistently oriented manifold (edge " + std::to_string(u) +
                      "-" + std::to_string(v) + ")");
      }
      he_face_[h] = Face(f);
      hs[k] = h;
      v_he_[Vertex(u)] = h;
    }
    for (int k = 0; k < 3; ++k) he_next_[hs[k]] = hs[(k + 1) % 3];
    f_he_.push_back(hs[0]);
  }
  // Boundary halfedges: link them tail to head around each hole.
  HandleVector<Vertex, Halfedge> boundary_out(n_vertices, Halfedge());
  for (int i = 0; i < n_halfedges_capacity(); ++i) {
    const Halfedge h(i);
    if (!is_boundary(h)) continue;
    if (boundary_out[tail(h)].is_valid())
      throw Error("vertex " + std::to_string(tail(h).idx()) + " is a non-manifold boundary vertex");
    boundary_out[tail(h)] = h;
  }
  for (int i = 0; i < n_halfedges_capacity(); ++i) {
    const Halfedge h(i);
    if (is_boundary(h)) he_next_[h] = boundary_out[head(h)];
  }
  for (int i = 0; i < n_vertices; ++i)
    if (boundary_out[Vertex(i)].is_valid()) v_he_[Vertex(i)] = boundary_out[Vertex(i)];
  compact_ = this->n_vertices() == n_vertices_capacity();  // an index no face uses is a tombstone
}

// --- attached data --------------------------------------------------------------------------------

HalfedgeMesh::HalfedgeMesh(const HalfedgeMesh& o)
    : he_next_(o.he_next_), he_vert_(o.he_vert_), he_face_(o.he_face_), v_he_(o.v_he_), f_he_(o.f_he_),
      compact_(o.compact_) {}

HalfedgeMesh::HalfedgeMesh(HalfedgeMesh&& o) noexcept
    : he_next_(std::move(o.he_next_)), he_vert_(std::move(o.he_vert_)), he_face_(std::move(o.he_face_)),
      v_he_(std::move(o.v_he_)), f_he_(std::move(o.f_he_)), compact_(o.compact_) {
  take_data_of(o);
}

HalfedgeMesh& HalfedgeMesh::operator=(const HalfedgeMesh& o) {
  if (this == &o) return *this;
  detach_all_data();
  he_next_ = o.he_next_;
  he_vert_ = o.he_vert_;
  he_face_ = o.he_face_;
  v_he_ = o.v_he_;
  f_he_ = o.f_he_;
  compact_ = o.compact_;
  return *this;
}

HalfedgeMesh& HalfedgeMesh::operator=(HalfedgeMesh&& o) noexcept {
  if (this == &o) return *this;
  detach_all_data();
  he_next_ = std::move(o.he_next_);
  he_vert_ = std::move(o.he_vert_);
  he_face_ = std::move(o.he_face_);
  v_he_ = std::move(o.v_he_);
  f_he_ = std::move(o.f_he_);
  compact_ = o.compact_;
  take_data_of(o);
  return *this;
}

HalfedgeMesh::~HalfedgeMesh() { detach_all_data(); }

void HalfedgeMesh::detach_all_data() {
  for (auto& list : data_) {
    for (MeshDataBase* d : list) d->mesh_ = nullptr;
    list.clear();
  }
}

void HalfedgeMesh::take_data_of(HalfedgeMesh& o) {
  for (size_t k = 0; k < data_.size(); ++k) {
    data_[k].swap(o.data_[k]);
    for (MeshDataBase* d : data_[k]) d->mesh_ = this;
  }
}

int HalfedgeMesh::capacity(ElementKind kind) const {
  switch (kind) {
    case ElementKind::Vertex: return n_vertices_capacity();
    case ElementKind::Edge: return n_edges_capacity();
    case ElementKind::Face: return n_faces_capacity();
  }
  return 0;
}

void HalfedgeMesh::notify_resize(ElementKind kind) const {
  const std::size_t n = static_cast<std::size_t>(capacity(kind));
  for (MeshDataBase* d : data_[static_cast<int>(kind)]) d->on_resize(n);
}

// --- elements --------------------------------------------------------------------------------------

Halfedge HalfedgeMesh::new_edge() {
  const Halfedge h(n_halfedges_capacity());
  for (int k = 0; k < 2; ++k) {
    he_next_.push_back(Halfedge());
    he_vert_.push_back(Vertex());
    he_face_.push_back(Face());
  }
  notify_resize(ElementKind::Edge);
  return h;
}

Face HalfedgeMesh::new_face() {
  f_he_.push_back(Halfedge());
  notify_resize(ElementKind::Face);
  return Face(n_faces_capacity() - 1);
}

Vertex HalfedgeMesh::new_vertex() {
  v_he_.push_back(Halfedge());
  notify_resize(ElementKind::Vertex);
  return Vertex(n_vertices_capacity() - 1);
}

Vertex HalfedgeMesh::add_vertex() {
  compact_ = false;  // an isolated vertex is not a live one
  return new_vertex();
}

int HalfedgeMesh::n_vertices() const {
  return static_cast<int>(std::count_if(v_he_.begin(), v_he_.end(), [](Halfedge h) { return h.is_valid(); }));
}
int HalfedgeMesh::n_faces() const {
  return static_cast<int>(std::count_if(f_he_.begin(), f_he_.end(), [](Halfedge h) { return h.is_valid(); }));
}
int HalfedgeMesh::n_edges() const {
  int n = 0;
  for (int e = 0; e < n_edges_capacity(); ++e) n += is_alive(Edge(e));
  return n;
}

// --- navigation ------------------------------------------------------------------------------------

Halfedge HalfedgeMesh::prev(Halfedge h) const {
  if (!is_boundary(h)) return he_next_[he_next_[h]];
  // Boundary: the boundary halfedge entering tail(h), found by rotating around tail(h).
  Halfedge g = h;
  do {
    const Halfedge t = twin(g);
    if (he_next_[t] == h) return t;
    g = he_next_[t];
  } while (g != h);
  throw Error("prev: broken rotation");
}

void HalfedgeMesh::outgoing(Vertex v, std::vector<Halfedge>& out) const {
  out.clear();
  const Halfedge h0 = v_he_[v];
  Halfedge h = h0;
  do {
    out.push_back(h);
    h = he_next_[twin(h)];
    if (out.size() > 10000) throw Error("outgoing: rotation does not close");
  } while (h != h0);
}

int HalfedgeMesh::degree(Vertex v) const {
  int n = 0;
  const Halfedge h0 = v_he_[v];
  Halfedge h = h0;
  do {
    ++n;
    h = he_next_[twin(h)];
  } while (h != h0);
  return n;
}

std::array<Vertex, 3> HalfedgeMesh::face_vertices(Face f) const {
  const Halfedge h = f_he_[f];
  const Halfedge n = he_next_[h];
  return {he_vert_[h], he_vert_[n], he_vert_[he_next_[n]]};
}

Halfedge HalfedgeMesh::find_halfedge(Vertex a, Vertex b) const {
  const Halfedge h0 = v_he_[a];
  Halfedge h = h0;
  do {
    if (head(h) == b) return h;
    h = he_next_[twin(h)];
  } while (h != h0);
  return Halfedge();
}

std::vector<std::vector<Halfedge>> HalfedgeMesh::boundary_loops() const {
  std::vector<std::vector<Halfedge>> loops;
  HandleVector<Halfedge, char> seen(he_next_.size(), 0);
  for (int i = 0; i < n_halfedges_capacity(); ++i) {
    const Halfedge h(i);
    if (!is_alive(h) || !is_boundary(h) || seen[h]) continue;
    std::vector<Halfedge> loop;
    Halfedge g = h;
    do {
      seen[g] = 1;
      loop.push_back(g);
      g = he_next_[g];
    } while (g != h && loop.size() <= he_next_.size());
    loops.push_back(std::move(loop));
  }
  return loops;
}

int HalfedgeMesh::cycle_length(Halfedge h, int limit) const {
  int n = 0;
  Halfedge g = h;
  do {
    ++n;
    g = he_next_[g];
  } while (g != h && n < limit);
  return n;
}

// --- mutation --------------------------------------------------------------------------------------

void HalfedgeMesh::fix_vertex_halfedge(Vertex v) {
  const Halfedge h0 = v_he_[v];
  Halfedge h = h0;
  do {
    if (is_boundary(h)) {
      v_he_[v] = h;
      return;
    }
    h = he_next_[twin(h)];
  } while (h != h0);
}

Vertex HalfedgeMesh::split_edge(Halfedge h) {
  const Halfedge t = twin(h);
  const Vertex b = head(h);
  const Face f0 = he_face_[h], f1 = he_face_[t];
  const Halfedge prev_t = f1.is_valid() ? Halfedge() : prev(t);
  const Vertex m = new_vertex();
  const Halfedge n1 = new_edge(), n2 = twin(n1);  // m->b, b->m
  he_vert_[n1] = m;
  he_vert_[n2] = b;
  he_vert_[t] = m;  // t now runs m->a; h runs a->m
  if (v_he_[b] == t) v_he_[b] = n2;

  if (f0.is_valid()) {
    const Halfedge hn = he_next_[h], hp = he_next_[hn];  // b->c, c->a
    const Vertex c = he_vert_[hp];
    const Halfedge q1 = new_edge(), q2 = twin(q1);  // m->c, c->m
    he_vert_[q1] = m;
    he_vert_[q2] = c;
    const Face fb = new_face();
    he_next_[h] = q1; he_next_[q1] = hp; he_next_[hp] = h;
    he_face_[h] = f0; he_face_[q1] = f0; he_face_[hp] = f0;
    he_next_[n1] = hn; he_next_[hn] = q2; he_next_[q2] = n1;
    he_face_[n1] = fb; he_face_[hn] = fb; he_face_[q2] = fb;
    f_he_[f0] = h;
    f_he_[fb] = n1;
  } else {
    he_next_[n1] = he_next_[h];
    he_next_[h] = n1;
    he_face_[n1] = Face();
  }
  if (f1.is_valid()) {
    const Halfedge tn = he_next_[t], tp = he_next_[tn];  // a->d, d->b
    const Vertex d = he_vert_[tp];
    const Halfedge r1 = new_edge(), r2 = twin(r1);  // m->d, d->m
    he_vert_[r1] = m;
    he_vert_[r2] = d;
    const Face fd = new_face();
    he_next_[t] = tn; he_next_[tn] = r2; he_next_[r2] = t;
    he_face_[t] = f1; he_face_[tn] = f1; he_face_[r2] = f1;
    he_next_[n2] = r1; he_next_[r1] = tp; he_next_[tp] = n2;
    he_face_[n2] = fd; he_face_[r1] = fd; he_face_[tp] = fd;
    f_he_[f1] = t;
    f_he_[fd] = n2;
  } else {
    he_next_[prev_t] = n2;
    he_next_[n2] = t;
    he_face_[n2] = Face();
  }
  v_he_[m] = n1;
  fix_vertex_halfedge(m);
  fix_vertex_halfedge(b);
  return m;
}

bool HalfedgeMesh::flip_ok(Edge e) const {
  const Halfedge h = halfedge(e, 0), t = halfedge(e, 1);
  if (!is_alive(e) || is_boundary(h) || is_boundary(t)) return false;
  const Vertex a = tail(h), b = head(h);
  const Vertex c = he_vert_[he_next_[he_next_[h]]];
  const Vertex d = he_vert_[he_next_[he_next_[t]]];
  if (c == d) return false;
  if (find_halfedge(c, d).is_valid()) return false;
  if (degree(a) <= 3 || degree(b) <= 3) return false;
  return true;
}

void HalfedgeMesh::flip_edge(Edge e) {
  const Halfedge h = halfedge(e, 0), t = halfedge(e, 1);
  const Face f0 = he_face_[h], f1 = he_face_[t];
  const Halfedge hn = he_next_[h], hp = he_next_[hn];  // b->c, c->a
  const Halfedge tn = he_next_[t], tp = he_next_[tn];  // a->d, d->b
  const Vertex a = he_vert_[h], b = he_vert_[t];
  const Vertex c = he_vert_[hp], d = he_vert_[tp];
  if (v_he_[a] == h) v_he_[a] = tn;
  if (v_he_[b] == t) v_he_[b] = hn;
  he_vert_[h] = d;
  he_vert_[t] = c;
  he_next_[hp] = tn; he_next_[tn] = h; he_next_[h] = hp;
  he_face_[hp] = f0; he_face_[tn] = f0; he_face_[h] = f0;
  he_next_[tp] = hn; he_next_[hn] = t; he_next_[t] = tp;
  he_face_[tp] = f1; he_face_[hn] = f1; he_face_[t] = f1;
  f_he_[f0] = h;
  f_he_[f1] = t;
}

bool HalfedgeMesh::collapse_ok(Halfedge h) const {
  const Halfedge t = twin(h);
  if (!is_alive(h)) return false;
  const Vertex a = tail(h), b = head(h);
  const bool boundary_edge = is_boundary(h) || is_boundary(t);
  const bool a_bd = is_boundary(a), b_bd = is_boundary(b);
  if (b_bd && !a_bd) return false;  // never pull a boundary vertex inside
  if (!boundary_edge && a_bd && b_bd) return false;  // would pinch the film
  // Opposite vertices of the faces at the edge.
  std::vector<Vertex> opp;
  for (Halfedge g : {h, t}) {
    if (is_boundary(g)) continue;
    const Halfedge gn = he_next_[g], gp = he_next_[gn];
    const Vertex c = he_vert_[gp];
    opp.push_back(c);
    // Both other edges of this face on the boundary: the face is an ear; collapsing breaks it.
    if (is_boundary(edge(gn)) && is_boundary(edge(gp))) return false;
    const int dc = degree(c);
    if (is_boundary(c) ? dc <= 2 : dc <= 3) return false;
  }
  // Link condition: the common neighbours of a and b are exactly the opposite vertices.
  std::vector<Halfedge> na, nb;
  outgoing(a, na);
  outgoing(b, nb);
  int common = 0;
  for (Halfedge ha : na) {
    const Vertex x = head(ha);
    if (x == b) continue;
    for (Halfedge hb : nb)
      if (head(hb) == x) {
        if (std::find(opp.begin(), opp.end(), x) == opp.end()) return false;
        ++common;
      }
  }
  if (common != static_cast<int>(opp.size())) return false;
  // The boundary loop must keep at least 3 edges.
  if (boundary_edge && cycle_length(is_boundary(h) ? h : t, 4) <= 3) return false;
  if (degree(a) + degree(b) - 2 - static_cast<int>(opp.size()) < 2) return false;
  return true;
}

void HalfedgeMesh::collapse_edge(Halfedge h) {
  const Halfedge t = twin(h);
  const Vertex a = tail(h), b = head(h);
  const Face f0 = he_face_[h], f1 = he_face_[t];
  std::vector<Halfedge> out_b;
  outgoing(b, out_b);

  // Gather the neighbourhood before any pointer changes.
  Halfedge hn, hp, o1, o2, prev_o1;
  Vertex c;
  if (f0.is_valid()) {
    hn = he_next_[h]; hp = he_next_[hn];
    o1 = twin(hn); o2 = twin(hp);
    prev_o1 = prev(o1);
    c = he_vert_[hp];
  }
  Halfedge tn, tp, o3, o4, prev_o4;
  Vertex d;
  if (f1.is_valid()) {
    tn = he_next_[t]; tp = he_next_[tn];
    o3 = twin(tn); o4 = twin(tp);
    prev_o4 = prev(o4);
    d = he_vert_[tp];
  }
  const Halfedge prev_h = f0.is_valid() ? Halfedge() : prev(h), next_h = f0.is_valid() ? Halfedge() : he_next_[h];
  const Halfedge prev_t = f1.is_valid() ? Halfedge() : prev(t), next_t = f1.is_valid() ? Halfedge() : he_next_[t];

  for (Halfedge g : out_b) he_vert_[g] = a;  // every halfedge leaving b now leaves a

  auto kill_edge = [&](Halfedge g) {
    for (Halfedge k : {halfedge(edge(g), 0), halfedge(edge(g), 1)}) {
      he_next_[k] = Halfedge();
      he_face_[k] = Face();
      he_vert_[k] = Vertex();
    }
  };

  Halfedge a_candidate;
  if (f0.is_valid()) {
    // hp (c->a) takes the place of o1 (c->b) in o1's face; the pair (hn, o1) disappears.
    const Face fo = he_face_[o1];
    he_face_[hp] = fo;
    he_next_[hp] = he_next_[o1];
    he_next_[prev_o1] = hp;
    if (fo.is_valid() && f_he_[fo] == o1) f_he_[fo] = hp;
    if (v_he_[c] == o1 || v_he_[c] == hp) v_he_[c] = hp;
    a_candidate = o2;
    f_he_[f0] = Halfedge();
  } else {
    he_next_[prev_h] = next_h;
    a_candidate = next_h;
  }
  if (f1.is_valid()) {
    // tn (a->d) takes the place of o4 (b->d, now a->d) in o4's face; (tp, o4) disappears.
    const Face fo = he_face_[o4];
    he_face_[tn] = fo;
    he_next_[tn] = he_next_[o4];
    he_next_[prev_o4] = tn;
    if (fo.is_valid() && f_he_[fo] == o4) f_he_[fo] = tn;
    if (v_he_[d] == tp) v_he_[d] = o3;
    a_candidate = tn;
    f_he_[f1] = Halfedge();
  } else {
    he_next_[prev_t] = next_t;
  }
  // b of degree 3: o1 and o4 were consecutive in one face, so hp's new successor is tn.
  if (f0.is_valid() && f1.is_valid() && he_next_[hp] == o4) he_next_[hp] = tn;
  // A boundary edge whose face has a second boundary edge at b: the replaced halfedge was the
  // boundary neighbour of the collapsing one.
  if (!f0.is_valid() && f1.is_valid() && o4 == next_h) he_next_[prev_h] = tn;
  if (!f1.is_valid() && f0.is_valid() && o1 == prev_t) he_next_[hp] = next_t;
  if (f0.is_valid()) kill_edge(hn);
  if (f1.is_valid()) kill_edge(tp);
  kill_edge(h);
  v_he_[b] = Halfedge();
  v_he_[a] = a_candidate;
  fix_vertex_halfedge(a);
  if (c.is_valid()) fix_vertex_halfedge(c);
  if (d.is_valid()) fix_vertex_halfedge(d);
  compact_ = false;
}

std::vector<int> HalfedgeMesh::compress() {
  std::vector<int> vmap(v_he_.size(), -1), fmap(f_he_.size(), -1), emap(n_edges_capacity(), -1);
  std::vector<int> v_old, f_old, e_old;  // old index of each new slot
  for (int v = 0; v < n_vertices_capacity(); ++v)
    if (is_alive(Vertex(v))) {
      vmap[v] = static_cast<int>(v_old.size());
      v_old.push_back(v);
    }
  for (int f = 0; f < n_faces_capacity(); ++f)
    if (is_alive(Face(f))) {
      fmap[f] = static_cast<int>(f_old.size());
      f_old.push_back(f);
    }
  for (int e = 0; e < n_edges_capacity(); ++e)
    if (is_alive(Edge(e))) {
      emap[e] = static_cast<int>(e_old.size());
      e_old.push_back(e);
    }
  const int ne = static_cast<int>(e_old.size());
  auto hmap = [&](Halfedge h) { return h.is_valid() ? Halfedge(2 * emap[edge(h).idx()] + (h.idx() & 1)) : h; };
  auto fnew = [&](Face f) { return f.is_valid() ? Face(fmap[f.idx()]) : f; };
  HandleVector<Halfedge, Halfedge> nn(2 * ne, Halfedge());
  HandleVector<Halfedge, Vertex> nvv(2 * ne, Vertex());
  HandleVector<Halfedge, Face> nff(2 * ne, Face());
  for (int i = 0; i < n_halfedges_capacity(); ++i) {
    const Halfedge h(i);
    if (!is_alive(h)) continue;
    const Halfedge g = hmap(h);
    nn[g] = hmap(he_next_[h]);
    nvv[g] = Vertex(vmap[he_vert_[h].idx()]);
    nff[g] = fnew(he_face_[h]);
  }
  HandleVector<Vertex, Halfedge> vh(v_old.size(), Halfedge());
  HandleVector<Face, Halfedge> fh(f_old.size(), Halfedge());
  for (size_t i = 0; i < v_old.size(); ++i) vh[Vertex(static_cast<int>(i))] = hmap(v_he_[Vertex(v_old[i])]);
  for (size_t i = 0; i < f_old.size(); ++i) fh[Face(static_cast<int>(i))] = hmap(f_he_[Face(f_old[i])]);
  he_next_.swap(nn);
  he_vert_.swap(nvv);
  he_face_.swap(nff);
  v_he_.swap(vh);
  f_he_.swap(fh);
  compact_ = true;
  const std::vector<int>* old_of_new[3] = {&v_old, &e_old, &f_old};
  for (int k = 0; k < 3; ++k)
    for (MeshDataBase* d : data_[k]) d->on_permute(*old_of_new[k]);
  return vmap;
}

RowMatX3i HalfedgeMesh::to_face_array() const {
  RowMatX3i F(n_faces(), 3);
  int k = 0;
  for (Face f : faces()) {
    const std::array<Vertex, 3> v = face_vertices(f);
    for (int j = 0; j < 3; ++j) F(k, j) = v[j].idx();
    ++k;
  }
  return F;
}

void HalfedgeMesh::validate() const {
  auto fail = [](const std::string& what) { throw Error("mesh invalid: " + what); };
  auto str = [](auto handle) { return std::to_string(handle.idx()); };
  const int nh = n_halfedges_capacity();
  HandleVector<Vertex, int> out_count(v_he_.size(), 0), bd_count(v_he_.size(), 0);
  for (int i = 0; i < nh; ++i) {
    const Halfedge h(i);
    if (!is_alive(h)) {
      if (is_alive(twin(h))) fail("half of edge " + str(edge(h)) + " deleted");
      continue;
    }
    const Halfedge n = he_next_[h];
    if (n.idx() >= nh || !is_alive(n)) fail("next of " + str(h) + " is dead");
    const Vertex v = he_vert_[h];
    if (!v.is_valid() || v.idx() >= n_vertices_capacity() || !is_alive(v))
      fail("halfedge " + str(h) + " leaves a dead vertex");
    if (he_vert_[n] != head(h)) fail("next(h) does not start at head(h) for h=" + str(h));
    if (tail(h) == head(h)) fail("edge " + str(edge(h)) + " is a loop");
    if (he_face_[n] != he_face_[h]) fail("next(h) in another face, h=" + str(h));
    if (!is_boundary(h)) {
      if (!is_alive(he_face_[h])) fail("halfedge in a dead face");
      if (he_next_[he_next_[n]] != h) fail("face " + str(he_face_[h]) + " is not a triangle");
    } else {
      ++bd_count[v];
    }
    if (is_boundary(h) && is_boundary(twin(h))) fail("edge " + str(edge(h)) + " has no face");
    ++out_count[v];
  }
  for (Face f : faces())
    if (he_face_[f_he_[f]] != f) fail("face " + str(f) + " halfedge mismatch");
  std::vector<Halfedge> ring;
  for (Vertex v : vertices()) {
    if (he_vert_[v_he_[v]] != v) fail("vertex " + str(v) + " halfedge does not leave it");
    if (bd_count[v] > 1) fail("vertex " + str(v) + " is non-manifold (two boundary fans)");
    if (bd_count[v] == 1 && !is_boundary(v_he_[v]))
      fail("boundary vertex " + str(v) + " does not point to its boundary halfedge");
    outgoing(v, ring);
    if (static_cast<int>(ring.size()) != out_count[v])
      fail("vertex " + str(v) + " is non-manifold (ring does not cover its edges)");
    if (ring.size() < 2) fail("vertex " + str(v) + " has degree < 2");
    for (size_t i = 0; i < ring.size(); ++i)
      for (size_t j = i + 1; j < ring.size(); ++j)
        if (head(ring[i]) == head(ring[j])) fail("duplicate edge at vertex " + str(v));
  }
  if (compact_ && (n_vertices() != n_vertices_capacity() || n_faces() != n_faces_capacity() ||
                   n_edges() != n_edges_capacity()))
    fail("marked compact but has tombstones");
}

}  // namespace sqfilm
