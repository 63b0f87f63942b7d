// Typed element handles of the half-edge mesh.
//
// A handle is the element's slot index in the mesh's arrays, wrapped in a type of its own so that
// an edge cannot be passed where a halfedge is meant (flip_ok(Edge) versus collapse_ok(Halfedge)),
// nor a vertex where a face is.  Construction from an int is explicit; idx() gives the int back
// where an index must cross to Eigen or numpy.  A default-constructed handle is invalid (-1): it
// stands for "none" (the face of a boundary halfedge, a halfedge that was not found).
#pragma once
#include <cstddef>
#include <functional>
#include <vector>

namespace sqfilm {

template <class Derived>
class ElementHandle {
 public:
  constexpr ElementHandle() = default;
  constexpr explicit ElementHandle(int idx) : idx_(idx) {}
  constexpr int idx() const { return idx_; }
  constexpr bool is_valid() const { return idx_ >= 0; }

  friend constexpr bool operator==(Derived a, Derived b) { return a.idx() == b.idx(); }
  friend constexpr bool operator!=(Derived a, Derived b) { return a.idx() != b.idx(); }
  // Index order, so that handles sort and tie-break the way their indices do.
  friend constexpr bool operator<(Derived a, Derived b) { return a.idx() < b.idx(); }

 private:
  int idx_ = -1;
};

class Vertex : public ElementHandle<Vertex> {
 public:
  using ElementHandle::ElementHandle;
};

class Halfedge : public ElementHandle<Halfedge> {
 public:
  using ElementHandle::ElementHandle;
};

class Edge : public ElementHandle<Edge> {
 public:
  using ElementHandle::ElementHandle;
};

class Face : public ElementHandle<Face> {
 public:
  using ElementHandle::ElementHandle;
};

// A std::vector indexed by one handle type (the mesh's own connectivity arrays).
template <class H, class T>
class HandleVector {
 public:
  HandleVector() = default;
  HandleVector(std::size_t n, const T& value) : data_(n, value) {}
  T& operator[](H h) { return data_[static_cast<std::size_t>(h.idx())]; }
  const T& operator[](H h) const { return data_[static_cast<std::size_t>(h.idx())]; }
  std::size_t size() const { return data_.size(); }
  void push_back(const T& value) { data_.push_back(value); }
  void assign(std::size_t n, const T& value) { data_.assign(n, value); }
  void swap(HandleVector& other) { data_.swap(other.data_); }
  typename std::vector<T>::const_iterator begin() const { return data_.begin(); }
  typename std::vector<T>::const_iterator end() const { return data_.end(); }

 private:
  std::vector<T> data_;
};

}  // namespace sqfilm

namespace std {
template <>
struct hash<sqfilm::Vertex> {
  size_t operator()(sqfilm::Vertex v) const { return hash<int>()(v.idx()); }
};
template <>
struct hash<sqfilm::Halfedge> {
  size_t operator()(sqfilm::Halfedge h) const { return hash<int>()(h.idx()); }
};
template <>
struct hash<sqfilm::Edge> {
  size_t operator()(sqfilm::Edge e) const { return hash<int>()(e.idx()); }
};
template <>
struct hash<sqfilm::Face> {
  size_t operator()(sqfilm::Face f) const { return hash<int>()(f.idx()); }
};
}  // namespace std
