// Half-edge connectivity of the film (after geometry-central's flat-array layout):
// halfedge h and its twin h ^ 1 form edge h / 2; a boundary halfedge has face -1 and its `next`
// runs along the boundary loop.  Deleted elements are tombstones until compress().
#pragma once
#include <vector>

#include "sqfilm/types.hpp"

namespace sqfilm {

class HalfedgeMesh {
 public:
  HalfedgeMesh() = default;
  // Faces must be consistently oriented and form a manifold (possibly with boundary).
  explicit HalfedgeMesh(const RowMatX3i& faces, int n_vertices);

  // --- sizes (including tombstones) and element access ---------------------------------------
  int n_halfedges() const { return static_cast<int>(he_next_.size()); }
  int n_vertices_capacity() const { return static_cast<int>(v_he_.size()); }
  int n_faces_capacity() const { return static_cast<int>(f_he_.size()); }
  int n_vertices() const;  // live ones
  int n_faces() const;
  int n_edges() const;

  static int twin(int h) { return h ^ 1; }
  static int edge(int h) { return h >> 1; }
  int next(int h) const { return he_next_[h]; }
  int prev(int h) const;  // by walking next around the face / loop
  int tail(int h) const { return he_vert_[h]; }
  int head(int h) const { return he_vert_[h ^ 1]; }
  int face(int h) const { return he_face_[h]; }
  int vertex_halfedge(int v) const { return v_he_[v]; }  // outgoing; the boundary one if any
  int face_halfedge(int f) const { return f_he_[f]; }
  bool is_boundary_halfedge(int h) const { return he_face_[h] < 0; }
  bool is_boundary_edge(int e) const { return he_face_[2 * e] < 0 || he_face_[2 * e + 1] < 0; }
  bool is_boundary_vertex(int v) const { return he_face_[v_he_[v]] < 0; }
  bool vertex_alive(int v) const { return v_he_[v] >= 0; }
  bool face_alive(int f) const { return f_he_[f] >= 0; }
  bool edge_alive(int e) const { return he_next_[2 * e] >= 0; }

  // Outgoing halfedges of v in order (counter-clockwise); starts at the boundary one if any.
  void outgoing(int v, std::vector<int>& out) const;
  int degree(int v) const;
  // Vertices of face f.
  void face_vertices(int f, int& a, int& b, int& c) const;
  // Halfedge from a to b, or -1.
  int find_halfedge(int a, int b) const;
  // Boundary loops: each a list of boundary halfedges in order.
  std::vector<std::vector<int>> boundary_loops() const;

  // --- mutation (local operations; each keeps the mesh manifold or refuses) -----------------
  int add_vertex();  // isolated; must be connected by an operation before use
  // Split edge of h at a new vertex; returns the new vertex.  The new vertex's outgoing
  // halfedge is the one along h's direction.  Boundary edges split into two boundary edges.
  int split_edge(int h);
  bool flip_ok(int e) const;
  void flip_edge(int e);
  // Collapse: head(h) is removed and merged into tail(h).  collapse_ok checks the link
  // condition and the boundary rules (no pinching a boundary, no loop shorter than 3).
  bool collapse_ok(int h) const;
  void collapse_edge(int h);

  // Compress away tombstones.  Returns the old -> new vertex map (-1 for deleted).
  std::vector<int> compress();
  RowMatX3i faces() const;  // live faces in order (call compress() first for dense indices)

  // Connectivity check (manifold, twin/next/face/vertex consistency).  Throws Error with a
  // message naming the first violated invariant.
  void validate() const;

 private:
  int new_edge();  // returns halfedge index of the first of a new pair
  int new_face();
  void fix_vertex_halfedge(int v);  // prefer the boundary outgoing halfedge

  std::vector<int> he_next_, he_vert_, he_face_;
  std::vector<int> v_he_;
  std::vector<int> f_he_;
};

}  // namespace sqfilm
