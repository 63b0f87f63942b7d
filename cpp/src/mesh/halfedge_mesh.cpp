#include "sqfilm/mesh/halfedge_mesh.hpp"

#include <algorithm>
#include <unordered_map>

namespace sqfilm {

HalfedgeMesh::HalfedgeMesh(const RowMatX3i& F, int n_vertices) {
  v_he_.assign(n_vertices, -1);
  std::unordered_map<long long, int> edge_of;
  edge_of.reserve(F.rows() * 2);
  auto key = [n_vertices](int u, int v) {
    return static_cast<long long>(std::min(u, v)) * n_vertices + std::max(u, v);
  };
  for (int f = 0; f < F.rows(); ++f) {
    int hs[3];
    for (int k = 0; k < 3; ++k) {
      const int u = F(f, k), v = F(f, (k + 1) % 3);
      if (u < 0 || u >= n_vertices || v < 0 || v >= n_vertices || u == v)
        throw Error("face " + std::to_string(f) + " has an invalid vertex index");
      auto it = edge_of.find(key(u, v));
      int h;
      if (it == edge_of.end()) {
        h = new_edge();
        he_vert_[h] = u;
        he_vert_[h ^ 1] = v;
        edge_of.emplace(key(u, v), h >> 1);
      } else {
        h = 2 * it->second;
        if (he_vert_[h] != u) h ^= 1;
        if (he_vert_[h] != u || he_face_[h] >= 0)
          throw Error("faces are not a consistently oriented manifold (edge " + std::to_string(u) +
                      "-" + std::to_string(v) + ")");
      }
      he_face_[h] = f;
      hs[k] = h;
      v_he_[u] = h;
    }
    for (int k = 0; k < 3; ++k) he_next_[hs[k]] = hs[(k + 1) % 3];
    f_he_.push_back(hs[0]);
  }
  // Boundary halfedges: link them tail-to-head around each hole.
  std::vector<int> boundary_out(n_vertices, -1);
  for (int h = 0; h < n_halfedges(); ++h) {
    if (he_face_[h] >= 0) continue;
    if (boundary_out[he_vert_[h]] >= 0)
      throw Error("vertex " + std::to_string(he_vert_[h]) + " is a non-manifold boundary vertex");
    boundary_out[he_vert_[h]] = h;
  }
  for (int h = 0; h < n_halfedges(); ++h) {
    if (he_face_[h] >= 0) continue;
    he_next_[h] = boundary_out[head(h)];
  }
  for (int v = 0; v < n_vertices; ++v) {
    if (boundary_out[v] >= 0) v_he_[v] = boundary_out[v];
  }
}

int HalfedgeMesh::new_edge() {
  const int h = n_halfedges();
  he_next_.push_back(-1);
  he_next_.push_back(-1);
  he_vert_.push_back(-1);
  he_vert_.push_back(-1);
  he_face_.push_back(-1);
  he_face_.push_back(-1);
  return h;
}

int HalfedgeMesh::new_face() {
  f_he_.push_back(-1);
  return static_cast<int>(f_he_.size()) - 1;
}

int HalfedgeMesh::add_vertex() {
  v_he_.push_back(-1);
  return static_cast<int>(v_he_.size()) - 1;
}

int HalfedgeMesh::n_vertices() const {
  return static_cast<int>(std::count_if(v_he_.begin(), v_he_.end(), [](int h) { return h >= 0; }));
}
int HalfedgeMesh::n_faces() const {
  return static_cast<int>(std::count_if(f_he_.begin(), f_he_.end(), [](int h) { return h >= 0; }));
}
int HalfedgeMesh::n_edges() const {
  int n = 0;
  for (int e = 0; e < n_halfedges() / 2; ++e) n += edge_alive(e);
  return n;
}

int HalfedgeMesh::prev(int h) const {
  if (he_face_[h] >= 0) return he_next_[he_next_[h]];
  // Boundary: the boundary halfedge entering tail(h); rotate around tail(h).
  int g = h;
  do {
    const int t = g ^ 1;
    if (he_next_[t] == h) return t;
    g = he_next_[t];
  } while (g != h);
  throw Error("prev: broken rotation");
}

void HalfedgeMesh::outgoing(int v, std::vector<int>& out) const {
  out.clear();
  const int h0 = v_he_[v];
  int h = h0;
  do {
    out.push_back(h);
    h = he_next_[h ^ 1];
    if (out.size() > 10000) throw Error("outgoing: rotation does not close");
  } while (h != h0);
}

int HalfedgeMesh::degree(int v) const {
  int n = 0;
  const int h0 = v_he_[v];
  int h = h0;
  do {
    ++n;
    h = he_next_[h ^ 1];
  } while (h != h0);
  return n;
}

void HalfedgeMesh::face_vertices(int f, int& a, int& b, int& c) const {
  const int h = f_he_[f];
  a = he_vert_[h];
  b = he_vert_[he_next_[h]];
  c = he_vert_[he_next_[he_next_[h]]];
}

int HalfedgeMesh::find_halfedge(int a, int b) const {
  const int h0 = v_he_[a];
  int h = h0;
  do {
    if (head(h) == b) return h;
    h = he_next_[h ^ 1];
  } while (h != h0);
  return -1;
}

std::vector<std::vector<int>> HalfedgeMesh::boundary_loops() const {
  std::vector<std::vector<int>> loops;
  std::vector<char> seen(n_halfedges(), 0);
  for (int h = 0; h < n_halfedges(); ++h) {
    if (he_next_[h] < 0 || he_face_[h] >= 0 || seen[h]) continue;
    std::vector<int> loop;
    int g = h;
    do {
      seen[g] = 1;
      loop.push_back(g);
      g = he_next_[g];
    } while (g != h && loop.size() <= static_cast<size_t>(n_halfedges()));
    loops.push_back(std::move(loop));
  }
  return loops;
}

void HalfedgeMesh::fix_vertex_halfedge(int v) {
  const int h0 = v_he_[v];
  int h = h0;
  do {
    if (he_face_[h] < 0) {
      v_he_[v] = h;
      return;
    }
    h = he_next_[h ^ 1];
  } while (h != h0);
}

int HalfedgeMesh::split_edge(int h) {
  const int t = h ^ 1;
  const int a = tail(h), b = head(h);
  const int f0 = he_face_[h], f1 = he_face_[t];
  const int prev_t = (f1 < 0) ? prev(t) : -1;
  const int m = add_vertex();
  const int n1 = new_edge(), n2 = n1 + 1;  // m->b, b->m
  he_vert_[n1] = m;
  he_vert_[n2] = b;
  he_vert_[t] = m;  // t is now m->a; h stays a->m
  if (v_he_[b] == t) v_he_[b] = n2;

  if (f0 >= 0) {
    const int hn = he_next_[h], hp = he_next_[hn];  // b->c, c->a
    const int c = he_vert_[hp];
    const int q1 = new_edge(), q2 = q1 + 1;  // m->c, c->m
    he_vert_[q1] = m;
    he_vert_[q2] = c;
    const int fb = new_face();
    he_next_[h] = q1; he_next_[q1] = hp; he_next_[hp] = h;
    he_face_[h] = f0; he_face_[q1] = f0; he_face_[hp] = f0;
    he_next_[n1] = hn; he_next_[hn] = q2; he_next_[q2] = n1;
    he_face_[n1] = fb; he_face_[hn] = fb; he_face_[q2] = fb;
    f_he_[f0] = h;
    f_he_[fb] = n1;
  } else {
    he_next_[n1] = he_next_[h];
    he_next_[h] = n1;
    he_face_[n1] = -1;
  }
  if (f1 >= 0) {
    const int tn = he_next_[t], tp = he_next_[tn];  // a->d, d->b
    const int d = he_vert_[tp];
    const int r1 = new_edge(), r2 = r1 + 1;  // m->d, d->m
    he_vert_[r1] = m;
    he_vert_[r2] = d;
    const int fd = new_face();
    he_next_[t] = tn; he_next_[tn] = r2; he_next_[r2] = t;
    he_face_[t] = f1; he_face_[tn] = f1; he_face_[r2] = f1;
    he_next_[n2] = r1; he_next_[r1] = tp; he_next_[tp] = n2;
    he_face_[n2] = fd; he_face_[r1] = fd; he_face_[tp] = fd;
    f_he_[f1] = t;
    f_he_[fd] = n2;
  } else {
    he_next_[prev_t] = n2;
    he_next_[n2] = t;
    he_face_[n2] = -1;
  }
  v_he_[m] = n1;
  fix_vertex_halfedge(m);
  fix_vertex_halfedge(b);
  return m;
}

bool HalfedgeMesh::flip_ok(int e) const {
  const int h = 2 * e, t = h + 1;
  if (!edge_alive(e) || he_face_[h] < 0 || he_face_[t] < 0) return false;
  const int a = tail(h), b = head(h);
  const int c = he_vert_[he_next_[he_next_[h]]];
  const int d = he_vert_[he_next_[he_next_[t]]];
  if (c == d) return false;
  if (find_halfedge(c, d) >= 0) return false;
  if (degree(a) <= 3 || degree(b) <= 3) return false;
  return true;
}

void HalfedgeMesh::flip_edge(int e) {
  const int h = 2 * e, t = h + 1;
  const int f0 = he_face_[h], f1 = he_face_[t];
  const int hn = he_next_[h], hp = he_next_[hn];  // b->c, c->a
  const int tn = he_next_[t], tp = he_next_[tn];  // a->d, d->b
  const int a = he_vert_[h], b = he_vert_[t];
  const int c = he_vert_[hp], d = he_vert_[tp];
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

bool HalfedgeMesh::collapse_ok(int h) const {
  const int t = h ^ 1;
  if (he_next_[h] < 0) return false;
  const int a = tail(h), b = head(h);
  const bool boundary_edge = he_face_[h] < 0 || he_face_[t] < 0;
  const bool a_bd = is_boundary_vertex(a), b_bd = is_boundary_vertex(b);
  if (b_bd && !a_bd) return false;  // never pull a boundary vertex inside
  if (!boundary_edge && a_bd && b_bd) return false;  // would pinch the film
  // Opposite vertices of the faces at the edge.
  std::vector<int> opp;
  for (int g : {h, t}) {
    if (he_face_[g] < 0) continue;
    const int gn = he_next_[g], gp = he_next_[gn];
    const int c = he_vert_[gp];
    opp.push_back(c);
    // Both other edges of this face on the boundary: the face is an ear; collapsing breaks it.
    if (is_boundary_edge(gn >> 1) && is_boundary_edge(gp >> 1)) return false;
    const int dc = degree(c);
    if (is_boundary_vertex(c) ? dc <= 2 : dc <= 3) return false;
  }
  // Link condition: common neighbours of a and b are exactly the opposite vertices.
  std::vector<int> na, nb;
  outgoing(a, na);
  outgoing(b, nb);
  int common = 0;
  for (int ha : na) {
    const int x = head(ha);
    if (x == b) continue;
    for (int hb : nb)
      if (head(hb) == x) {
        if (std::find(opp.begin(), opp.end(), x) == opp.end()) return false;
        ++common;
      }
  }
  if (common != static_cast<int>(opp.size())) return false;
  if (boundary_edge) {
    // The boundary loop must keep at least 3 edges.
    const int hb = he_face_[h] < 0 ? h : t;
    int n = 0, g = hb;
    do { ++n; g = he_next_[g]; } while (g != hb && n < 4);
    if (n <= 3) return false;
  }
  if (degree(a) + degree(b) - 2 - static_cast<int>(opp.size()) < 2) return false;
  return true;
}

void HalfedgeMesh::collapse_edge(int h) {
  const int t = h ^ 1;
  const int a = tail(h), b = head(h);
  const int f0 = he_face_[h], f1 = he_face_[t];
  std::vector<int> out_b;
  outgoing(b, out_b);

  // Gather neighbours before any pointer changes.
  int hn = -1, hp = -1, o1 = -1, o2 = -1, prev_o1 = -1, c = -1;
  if (f0 >= 0) {
    hn = he_next_[h]; hp = he_next_[hn];
    o1 = hn ^ 1; o2 = hp ^ 1;
    prev_o1 = prev(o1);
    c = he_vert_[hp];
  }
  int tn = -1, tp = -1, o3 = -1, o4 = -1, prev_o4 = -1, d = -1;
  if (f1 >= 0) {
    tn = he_next_[t]; tp = he_next_[tn];
    o3 = tn ^ 1; o4 = tp ^ 1;
    prev_o4 = prev(o4);
    d = he_vert_[tp];
  }
  const int prev_h = (f0 < 0) ? prev(h) : -1, next_h = (f0 < 0) ? he_next_[h] : -1;
  const int prev_t = (f1 < 0) ? prev(t) : -1, next_t = (f1 < 0) ? he_next_[t] : -1;

  for (int g : out_b) he_vert_[g] = a;  // every halfedge leaving b now leaves a

  auto kill_edge = [&](int g) {
    g &= ~1;
    he_next_[g] = he_next_[g + 1] = -1;
    he_face_[g] = he_face_[g + 1] = -1;
    he_vert_[g] = he_vert_[g + 1] = -1;
  };

  int a_candidate = -1;
  if (f0 >= 0) {
    // hp (c->a) takes the place of o1 (c->b) in o1's face; the pair (hn, o1) disappears.
    const int fo = he_face_[o1];
    he_face_[hp] = fo;
    he_next_[hp] = he_next_[o1];
    he_next_[prev_o1] = hp;
    if (fo >= 0 && f_he_[fo] == o1) f_he_[fo] = hp;
    if (v_he_[c] == o1 || v_he_[c] == hp) v_he_[c] = hp;
    a_candidate = o2;
    f_he_[f0] = -1;
  } else {
    he_next_[prev_h] = next_h;
    a_candidate = next_h;
  }
  if (f1 >= 0) {
    // tn (a->d) takes the place of o4 (b->d, now a->d) in o4's face; (tp, o4) disappears.
    const int fo = he_face_[o4];
    he_face_[tn] = fo;
    he_next_[tn] = he_next_[o4];
    he_next_[prev_o4] = tn;
    if (fo >= 0 && f_he_[fo] == o4) f_he_[fo] = tn;
    if (v_he_[d] == tp) v_he_[d] = o3;
    a_candidate = tn;
    f_he_[f1] = -1;
  } else {
    he_next_[prev_t] = next_t;
  }
  // b of degree 3: o1 and o4 were consecutive in one face, so hp's new successor is tn.
  if (f0 >= 0 && f1 >= 0 && he_next_[hp] == o4) he_next_[hp] = tn;
  // Boundary edge whose face has a second boundary edge at b: the replaced halfedge was the
  // boundary neighbour of the collapsing one.
  if (f0 < 0 && f1 >= 0 && o4 == next_h) he_next_[prev_h] = tn;
  if (f1 < 0 && f0 >= 0 && o1 == prev_t) he_next_[hp] = next_t;
  if (f0 >= 0) kill_edge(hn);
  if (f1 >= 0) kill_edge(tp);
  kill_edge(h);
  v_he_[b] = -1;
  v_he_[a] = a_candidate;
  fix_vertex_halfedge(a);
  if (c >= 0) fix_vertex_halfedge(c);
  if (d >= 0) fix_vertex_halfedge(d);
}

std::vector<int> HalfedgeMesh::compress() {
  std::vector<int> vmap(v_he_.size(), -1), fmap(f_he_.size(), -1), emap(n_halfedges() / 2, -1);
  int nv = 0, nf = 0, ne = 0;
  for (size_t v = 0; v < v_he_.size(); ++v)
    if (v_he_[v] >= 0) vmap[v] = nv++;
  for (size_t f = 0; f < f_he_.size(); ++f)
    if (f_he_[f] >= 0) fmap[f] = nf++;
  for (int e = 0; e < n_halfedges() / 2; ++e)
    if (edge_alive(e)) emap[e] = ne++;
  auto hmap = [&](int h) { return h < 0 ? -1 : 2 * emap[h >> 1] + (h & 1); };
  std::vector<int> nn(2 * ne), nvv(2 * ne), nff(2 * ne);
  for (int h = 0; h < n_halfedges(); ++h) {
    if (he_next_[h] < 0) continue;
    const int g = hmap(h);
    nn[g] = hmap(he_next_[h]);
    nvv[g] = vmap[he_vert_[h]];
    nff[g] = he_face_[h] < 0 ? -1 : fmap[he_face_[h]];
  }
  std::vector<int> vh(nv), fh(nf);
  for (size_t v = 0; v < v_he_.size(); ++v)
    if (vmap[v] >= 0) vh[vmap[v]] = hmap(v_he_[v]);
  for (size_t f = 0; f < f_he_.size(); ++f)
    if (fmap[f] >= 0) fh[fmap[f]] = hmap(f_he_[f]);
  he_next_.swap(nn);
  he_vert_.swap(nvv);
  he_face_.swap(nff);
  v_he_.swap(vh);
  f_he_.swap(fh);
  return vmap;
}

RowMatX3i HalfedgeMesh::faces() const {
  RowMatX3i F(n_faces(), 3);
  int k = 0;
  for (int f = 0; f < n_faces_capacity(); ++f) {
    if (f_he_[f] < 0) continue;
    face_vertices(f, F(k, 0), F(k, 1), F(k, 2));
    ++k;
  }
  return F;
}

void HalfedgeMesh::validate() const {
  auto fail = [](const std::string& what) { throw Error("mesh invalid: " + what); };
  const int nh = n_halfedges();
  std::vector<int> out_count(v_he_.size(), 0), bd_count(v_he_.size(), 0);
  for (int h = 0; h < nh; ++h) {
    if (he_next_[h] < 0) {
      if (he_next_[h ^ 1] >= 0) fail("half of edge " + std::to_string(h >> 1) + " deleted");
      continue;
    }
    const int n = he_next_[h];
    if (n >= nh || he_next_[n] < 0) fail("next of " + std::to_string(h) + " is dead");
    const int v = he_vert_[h];
    if (v < 0 || v >= static_cast<int>(v_he_.size()) || v_he_[v] < 0)
      fail("halfedge " + std::to_string(h) + " leaves a dead vertex");
    if (he_vert_[n] != head(h)) fail("next(h) does not start at head(h) for h=" + std::to_string(h));
    if (tail(h) == head(h)) fail("edge " + std::to_string(h >> 1) + " is a loop");
    if (he_face_[n] != he_face_[h]) fail("next(h) in another face, h=" + std::to_string(h));
    if (he_face_[h] >= 0) {
      if (f_he_[he_face_[h]] < 0) fail("halfedge in a dead face");
      if (he_next_[he_next_[n]] != h) fail("face " + std::to_string(he_face_[h]) + " is not a triangle");
    } else {
      ++bd_count[v];
    }
    if (he_face_[h] < 0 && he_face_[h ^ 1] < 0) fail("edge " + std::to_string(h >> 1) + " has no face");
    ++out_count[v];
  }
  for (size_t f = 0; f < f_he_.size(); ++f) {
    if (f_he_[f] < 0) continue;
    if (he_face_[f_he_[f]] != static_cast<int>(f)) fail("face " + std::to_string(f) + " halfedge mismatch");
  }
  std::vector<int> ring;
  for (size_t v = 0; v < v_he_.size(); ++v) {
    if (v_he_[v] < 0) continue;
    if (he_vert_[v_he_[v]] != static_cast<int>(v)) fail("vertex " + std::to_string(v) + " halfedge does not leave it");
    if (bd_count[v] > 1) fail("vertex " + std::to_string(v) + " is non-manifold (two boundary fans)");
    if (bd_count[v] == 1 && he_face_[v_he_[v]] >= 0) fail("boundary vertex " + std::to_string(v) + " does not point to its boundary halfedge");
    outgoing(static_cast<int>(v), ring);
    if (static_cast<int>(ring.size()) != out_count[v]) fail("vertex " + std::to_string(v) + " is non-manifold (ring does not cover its edges)");
    if (ring.size() < 2) fail("vertex " + std::to_string(v) + " has degree < 2");
    for (size_t i = 0; i < ring.size(); ++i)
      for (size_t j = i + 1; j < ring.size(); ++j)
        if (head(ring[i]) == head(ring[j])) fail("duplicate edge at vertex " + std::to_string(v));
  }
}

}  // namespace sqfilm
