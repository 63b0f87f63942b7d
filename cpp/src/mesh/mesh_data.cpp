#include "sqfilm/mesh/mesh_data.hpp"

#include <algorithm>
#include <limits>

namespace sqfilm {

// --- attachment ------------------------------------------------------------------------------------

MeshDataBase::MeshDataBase(const HalfedgeMesh* mesh, ElementKind kind) : kind_(kind) { attach(mesh); }

MeshDataBase::MeshDataBase(MeshDataBase&& other) noexcept : kind_(other.kind_) {
  const HalfedgeMesh* mesh = other.mesh_;
  other.detach();
  attach(mesh);
}

MeshDataBase& MeshDataBase::operator=(MeshDataBase&& other) noexcept {
  if (this == &other) return *this;
  detach();
  kind_ = other.kind_;
  const HalfedgeMesh* mesh = other.mesh_;
  other.detach();
  attach(mesh);
  return *this;
}

MeshDataBase::~MeshDataBase() { detach(); }

void MeshDataBase::attach(const HalfedgeMesh* mesh) {
  mesh_ = mesh;
  if (mesh_) mesh_->data_[static_cast<int>(kind_)].push_back(this);
}

void MeshDataBase::detach() {
  if (!mesh_) return;
  auto& list = mesh_->data_[static_cast<int>(kind_)];
  list.erase(std::remove(list.begin(), list.end(), this), list.end());
  mesh_ = nullptr;
}

std::size_t MeshDataBase::mesh_capacity() const {
  return mesh_ ? static_cast<std::size_t>(mesh_->capacity(kind_)) : 0;
}

// --- positions -------------------------------------------------------------------------------------

VertexPositions::VertexPositions(const HalfedgeMesh& mesh, RowMatX3d X)
    : MeshDataBase(&mesh, ElementKind::Vertex), X_(std::move(X)), size_(static_cast<std::size_t>(X_.rows())) {
  if (size_ != mesh_capacity()) throw Error("VertexPositions: one row per vertex slot expected");
}

VertexPositions::VertexPositions(const HalfedgeMesh& mesh, const VertexPositions& other)
    : VertexPositions(mesh, RowMatX3d(other.X_.topRows(static_cast<Eigen::Index>(other.size_)))) {}

void VertexPositions::check_dense() const {
  if (static_cast<std::size_t>(X_.rows()) != size_ || (mesh() && !mesh()->is_compact()))
    throw Error("vertex positions: the mesh has tombstones or new vertices; compress it before taking the dense view");
}

const RowMatX3d& VertexPositions::dense() const {
  check_dense();
  return X_;
}

Eigen::Map<RowMatX3d> VertexPositions::dense_mut() {
  check_dense();
  return Eigen::Map<RowMatX3d>(X_.data(), X_.rows(), 3);
}

void VertexPositions::assign(const Eigen::Ref<const RowMatX3d>& X) {
  check_dense();
  if (X.rows() != X_.rows())
    throw Error("vertex positions: " + std::to_string(X.rows()) + " rows given, the mesh has " +
                std::to_string(X_.rows()) + " vertices");
  X_ = X;
}

void VertexPositions::on_resize(std::size_t n) {
  if (n > static_cast<std::size_t>(X_.rows())) {
    const Eigen::Index old_rows = X_.rows();
    const Eigen::Index rows = std::max<Eigen::Index>(static_cast<Eigen::Index>(n), 2 * old_rows);
    X_.conservativeResize(rows, 3);
    X_.bottomRows(rows - old_rows).setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  size_ = n;
}

void VertexPositions::on_permute(const std::vector<int>& old_of_new) {
  RowMatX3d permuted(static_cast<Eigen::Index>(old_of_new.size()), 3);
  for (std::size_t i = 0; i < old_of_new.size(); ++i) permuted.row(static_cast<Eigen::Index>(i)) = X_.row(old_of_new[i]);
  X_.swap(permuted);
  size_ = old_of_new.size();
}

}  // namespace sqfilm
