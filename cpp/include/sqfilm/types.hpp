// Shared numeric types of the sqfilm core.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace sqfilm {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
// Row-major so that a numpy (n, 3) float64 C array maps onto it without a copy.
using RowMatX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using VecXd = Eigen::VectorXd;

// What a film vertex is attached to.  Boundary vertices slide on their surface ("tangential"
// boundary condition in geometry-central's words).
enum class VertexTag : std::uint8_t { Interior = 0, Wall = 1, Object = 2 };

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace sqfilm
