// Per-element data that follows the mesh.
//
// A container attaches to one HalfedgeMesh and always has one slot per element slot of its kind
// (tombstones included): the mesh appends slots when an operation adds elements (split_edge,
// add_vertex) and permutes them when compress() re-indexes, so that `data[v]` stays the value of
// vertex v through any sequence of mutations.  New slots get the container's default value.
//
// Attachment: a container is registered with its mesh and deregisters when destroyed.  Moving a
// mesh moves its attached containers' registration along; copying a mesh copies none (give the
// copy its own containers with the (mesh, values) constructors).  A container whose mesh is
// destroyed or assigned over is detached: it keeps its values and follows nothing.
#pragma once
#include <cstddef>
#include <limits>
#include <vector>

#include "sqfilm/mesh/halfedge_mesh.hpp"

namespace sqfilm {

template <class E>
struct ElementKindOf;
template <>
struct ElementKindOf<Vertex> {
  static constexpr ElementKind value = ElementKind::Vertex;
};
template <>
struct ElementKindOf<Edge> {
  static constexpr ElementKind value = ElementKind::Edge;
};
template <>
struct ElementKindOf<Face> {
  static constexpr ElementKind value = ElementKind::Face;
};

// The attachment protocol between a mesh and its data (implemented in mesh_data.cpp).
class MeshDataBase {
 public:
  MeshDataBase(const MeshDataBase&) = delete;
  MeshDataBase& operator=(const MeshDataBase&) = delete;
  const HalfedgeMesh* mesh() const { return mesh_; }
  bool attached() const { return mesh_ != nullptr; }

 protected:
  MeshDataBase(const HalfedgeMesh* mesh, ElementKind kind);
  // The moved-to container takes the source's attachment; the source is left detached.
  MeshDataBase(MeshDataBase&& other) noexcept;
  MeshDataBase& operator=(MeshDataBase&& other) noexcept;
  virtual ~MeshDataBase();
  // The mesh's slot count for this container's element kind (0 when detached).
  std::size_t mesh_capacity() const;

 private:
  friend class HalfedgeMesh;
  // The mesh grew to n slots of this kind.
  virtual void on_resize(std::size_t n) = 0;
  // compress(): slot i of the new numbering holds what slot old_of_new[i] held.
  virtual void on_permute(const std::vector<int>& old_of_new) = 0;
  void attach(const HalfedgeMesh* mesh);
  void detach();

  const HalfedgeMesh* mesh_ = nullptr;
  ElementKind kind_;
};

// One value of type T per element of kind E (Vertex, Edge or Face).
template <class E, class T>
class MeshData final : public MeshDataBase {
 public:
  explicit MeshData(const HalfedgeMesh& mesh, T default_value = T())
      : MeshDataBase(&mesh, ElementKindOf<E>::value),
        values_(mesh_capacity(), default_value),
        default_(default_value) {}
  // Attached to `mesh` with the given values, one per slot.
  MeshData(const HalfedgeMesh& mesh, std::vector<T> values, T default_value = T())
      : MeshDataBase(&mesh, ElementKindOf<E>::value), values_(std::move(values)), default_(default_value) {
    if (values_.size() != mesh_capacity()) throw Error("MeshData: one value per element slot expected");
  }
  // A copy of other's values attached to `mesh` (which must have the same slots).
  MeshData(const HalfedgeMesh& mesh, const MeshData& other) : MeshData(mesh, other.values_, other.default_) {}
  MeshData(MeshData&&) noexcept = default;
  MeshData& operator=(MeshData&&) noexcept = default;

  T& operator[](E e) { return values_[static_cast<std::size_t>(e.idx())]; }
  const T& operator[](E e) const { return values_[static_cast<std::size_t>(e.idx())]; }
  std::size_t size() const { return values_.size(); }
  // All slots in index order (live elements only once the mesh is compact).
  const std::vector<T>& values() const { return values_; }

 private:
  void on_resize(std::size_t n) override { values_.resize(n, default_); }
  void on_permute(const std::vector<int>& old_of_new) override {
    std::vector<T> permuted;
    permuted.reserve(old_of_new.size());
    for (int old : old_of_new) permuted.push_back(values_[static_cast<std::size_t>(old)]);
    values_.swap(permuted);
  }

  std::vector<T> values_;
  T default_;
};

template <class T>
using VertexData = MeshData<Vertex, T>;
template <class T>
using EdgeData = MeshData<Edge, T>;
template <class T>
using FaceData = MeshData<Face, T>;

// Vertex points, stored as the rows of one row-major matrix so that the live vertices of a compact
// mesh are a dense (n, 3) RowMatX3d: what the functionals read, and what the bindings hand to
// numpy in one block.  Between a split and the next compress() the matrix keeps spare rows (it grows
// geometrically, so that a pass of splits costs O(n) and not O(n) per split); dense() refuses
// to hand it out until the mesh is compact again.  New vertices start at NaN, so that a point
// never set cannot pass for a position.
class VertexPositions final : public MeshDataBase {
 public:
  // Attached to `mesh`; X has one row per vertex slot.
  VertexPositions(const HalfedgeMesh& mesh, RowMatX3d X);
  VertexPositions(const HalfedgeMesh& mesh, const VertexPositions& other);
  VertexPositions(VertexPositions&&) noexcept = default;
  VertexPositions& operator=(VertexPositions&&) noexcept = default;

  Vec3 operator[](Vertex v) const { return X_.row(v.idx()).transpose(); }
  void set(Vertex v, const Vec3& x) { X_.row(v.idx()) = x.transpose(); }
  std::size_t size() const { return size_; }

  // The live vertices' points; throws Error unless the mesh is compact.
  const RowMatX3d& dense() const;
  // The same, writable in place (rows cannot be added or removed through it).
  Eigen::Map<RowMatX3d> dense_mut();
  // Overwrites all points of a compact mesh (X: one row per vertex).
  void assign(const Eigen::Ref<const RowMatX3d>& X);

 private:
  void on_resize(std::size_t n) override;
  void on_permute(const std::vector<int>& old_of_new) override;
  void check_dense() const;

  RowMatX3d X_;  // rows >= size_
  std::size_t size_ = 0;
};

}  // namespace sqfilm
