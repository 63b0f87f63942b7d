// Half-edge connectivity of the film, in flat arrays indexed by typed handles.
//
// Halfedge h and its twin h ^ 1 form edge h / 2; a boundary halfedge has no face and its `next`
// runs along its boundary loop; the outgoing halfedge of a boundary vertex is its boundary one.
// Deleted elements are tombstones until compress() re-indexes the live ones densely.
//
// Per-element data (MeshData, VertexPositions in mesh_data.hpp) attaches to a mesh and follows
// its mutations: slots are added when an operation adds elements and permuted by compress().
#pragma once
#include <array>
#include <vector>

#include "sqfilm/mesh/handles.hpp"
#include "sqfilm/types.hpp"

namespace sqfilm {

class MeshDataBase;

enum class ElementKind : int { Vertex = 0, Edge = 1, Face = 2 };

class HalfedgeMesh {
 public:
  HalfedgeMesh() = default;
  // Faces (vertex indices) must be consistently oriented and form a manifold, possibly with
  // boundary; every index in [0, n_vertices) should be used by a face.
  HalfedgeMesh(const RowMatX3i& faces, int n_vertices);

  // A copy has the connectivity but none of the data attached to the original; a moved-to mesh
  // takes the attached data with it.  Assignment detaches the data attached to the target.
  HalfedgeMesh(const HalfedgeMesh& other);
  HalfedgeMesh(HalfedgeMesh&& other) noexcept;
  HalfedgeMesh& operator=(const HalfedgeMesh& other);
  HalfedgeMesh& operator=(HalfedgeMesh&& other) noexcept;
  ~HalfedgeMesh();

  // --- sizes ------------------------------------------------------------------------------------
  // Slots, tombstones included (the sizes of attached data).
  int n_vertices_capacity() const { return static_cast<int>(v_he_.size()); }
  int n_halfedges_capacity() const { return static_cast<int>(he_next_.size()); }
  int n_edges_capacity() const { return n_halfedges_capacity() / 2; }
  int n_faces_capacity() const { return static_cast<int>(f_he_.size()); }
  int capacity(ElementKind kind) const;
  // Live elements.
  int n_vertices() const;
  int n_edges() const;
  int n_faces() const;
  // No tombstones: handle indices are dense, 0 .. n - 1.
  bool is_compact() const { return compact_; }

  // --- navigation -------------------------------------------------------------------------------
  static Halfedge twin(Halfedge h) { return Halfedge(h.idx() ^ 1); }
  static Edge edge(Halfedge h) { return Edge(h.idx() >> 1); }
  static Halfedge halfedge(Edge e, int side = 0) { return Halfedge(2 * e.idx() + side); }
  Halfedge next(Halfedge h) const { return he_next_[h]; }
  Halfedge prev(Halfedge h) const;  // by walking next around the face or the loop
  Vertex tail(Halfedge h) const { return he_vert_[h]; }
  Vertex head(Halfedge h) const { return he_vert_[twin(h)]; }
  Face face(Halfedge h) const { return he_face_[h]; }  // invalid for a boundary halfedge
  Halfedge halfedge(Vertex v) const { return v_he_[v]; }  // outgoing; the boundary one if any
  Halfedge halfedge(Face f) const { return f_he_[f]; }

  bool is_boundary(Halfedge h) const { return !he_face_[h].is_valid(); }
  bool is_boundary(Edge e) const { return is_boundary(halfedge(e, 0)) || is_boundary(halfedge(e, 1)); }
  bool is_boundary(Vertex v) const { return is_boundary(v_he_[v]); }
  bool is_alive(Vertex v) const { return v_he_[v].is_valid(); }
  bool is_alive(Halfedge h) const { return he_next_[h].is_valid(); }
  bool is_alive(Edge e) const { return is_alive(halfedge(e, 0)); }
  bool is_alive(Face f) const { return f_he_[f].is_valid(); }

  // Outgoing halfedges of v, counter-clockwise, starting at the boundary one if any.
  void outgoing(Vertex v, std::vector<Halfedge>& out) const;
  int degree(Vertex v) const;
  std::array<Vertex, 3> face_vertices(Face f) const;
  // The halfedge from a to b; invalid if a and b are not joined.
  Halfedge find_halfedge(Vertex a, Vertex b) const;
  // Each boundary loop as its boundary halfedges in order.
  std::vector<std::vector<Halfedge>> boundary_loops() const;
  // Number of halfedges of the face or boundary loop that h belongs to, counting up to `limit`.
  int cycle_length(Halfedge h, int limit) const;

  // Live elements in index order: `for (Edge e : mesh.edges())`.
  template <class H>
  class LiveRange;
  LiveRange<Vertex> vertices() const;
  LiveRange<Edge> edges() const;
  LiveRange<Face> faces() const;

  // --- mutation: local operations that keep the mesh a manifold ---------------------------------
  // An isolated vertex; an operation must connect it before the mesh is valid again.
  Vertex add_vertex();
  // Splits the edge of h at a new vertex m and returns m; the faces on either side are split
  // towards their opposite vertices.  h keeps running from tail(h), now to m; m's outgoing
  // halfedge is the one along h's direction (or its boundary one).  A boundary edge becomes two
  // boundary edges.
  Vertex split_edge(Halfedge h);
  // An interior edge whose flip makes no duplicate edge and leaves both ends of degree >= 3.
  bool flip_ok(Edge e) const;
  void flip_edge(Edge e);
  // Collapse of h: head(h) is removed and merged into tail(h).  collapse_ok refuses what would
  // break the manifold: a boundary vertex pulled inside, an interior edge joining two boundary
  // vertices (it would pinch the film), the link condition, an ear face, an opposite vertex
  // left with too small a degree, a boundary loop shorter than 3.
  bool collapse_ok(Halfedge h) const;
  void collapse_edge(Halfedge h);

  // Removes the tombstones; attached data is permuted along.  Returns the old -> new vertex
  // index map (-1 for a deleted vertex).
  std::vector<int> compress();
  // Live faces as rows of vertex indices, in face order (dense indices once compact).
  RowMatX3i to_face_array() const;

  // Connectivity check: twin / next / face / vertex consistency, triangles, manifold vertices,
  // a boundary vertex pointing to its boundary halfedge.  Throws Error naming the first
  // violated invariant.
  void validate() const;

 private:
  friend class MeshDataBase;

  Vertex new_vertex();
  Halfedge new_edge();  // the first halfedge of a new pair
  Face new_face();
  void fix_vertex_halfedge(Vertex v);  // prefer the boundary outgoing halfedge
  void notify_resize(ElementKind kind) const;
  void detach_all_data();
  void take_data_of(HalfedgeMesh& other);

  HandleVector<Halfedge, Halfedge> he_next_;
  HandleVector<Halfedge, Vertex> he_vert_;
  HandleVector<Halfedge, Face> he_face_;
  HandleVector<Vertex, Halfedge> v_he_;
  HandleVector<Face, Halfedge> f_he_;
  bool compact_ = true;
  // Data attached to this mesh, by element kind.
  mutable std::array<std::vector<MeshDataBase*>, 3> data_;
};

template <class H>
class HalfedgeMesh::LiveRange {
 public:
  class iterator {
   public:
    iterator(const HalfedgeMesh* m, int i, int n) : m_(m), i_(i), n_(n) { skip(); }
    H operator*() const { return H(i_); }
    iterator& operator++() {
      ++i_;
      skip();
      return *this;
    }
    bool operator!=(const iterator& o) const { return i_ != o.i_; }

   private:
    void skip() {
      while (i_ < n_ && !m_->is_alive(H(i_))) ++i_;
    }
    const HalfedgeMesh* m_;
    int i_, n_;
  };
  LiveRange(const HalfedgeMesh* m, int n) : m_(m), n_(n) {}
  iterator begin() const { return iterator(m_, 0, n_); }
  iterator end() const { return iterator(m_, n_, n_); }

 private:
  const HalfedgeMesh* m_;
  int n_;  // the capacity when the range was made: elements added while iterating are not visited
};

inline HalfedgeMesh::LiveRange<Vertex> HalfedgeMesh::vertices() const { return {this, n_vertices_capacity()}; }
inline HalfedgeMesh::LiveRange<Edge> HalfedgeMesh::edges() const { return {this, n_edges_capacity()}; }
inline HalfedgeMesh::LiveRange<Face> HalfedgeMesh::faces() const { return {this, n_faces_capacity()}; }

}  // namespace sqfilm
