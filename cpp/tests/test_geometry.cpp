// The shortcuts of the geometry kernels give what the full computations give: the energy terms of
// the contact loop alone, and phi with its derivatives from one evaluation of the norm.
#include <catch2/catch.hpp>

#include <random>

#include "sqfilm/geometry/contact.hpp"
#include "sqfilm/geometry/surfaces.hpp"

using namespace sqfilm;

namespace {

// The cut of the object by a tilted plane through (0, 0, z0 + dz) with a wave on it, projected
// onto the surface: a loop like a film's, off every symmetry.
RowMatX3d wavy_loop(const SuperQuadric& sq, int m, double dz) {
  RowMatX3d P(m, 3);
  const Vec3 c = sq.centre();
  for (int i = 0; i < m; ++i) {
    const double t = 2.0 * M_PI * i / m;
    const Vec3 x = c + Vec3(2.0 * std::cos(t), 2.0 * std::sin(t), dz + 0.2 * std::cos(t) + 0.05 * std::sin(3 * t));
    P.row(i) = sq.project(sq.project_radial(x)).transpose();
  }
  return P;
}

std::vector<SuperQuadric> objects() {
  const Vec3 c(0.3, -0.2, 5.0);
  const Mat3 R = rotation_zyx(0.4, 0.9, -1.3);
  return {SuperQuadric(2, 1.0, c, R), SuperQuadric(10, 1.0, c, R), SuperQuadric(20, 1.0, c, R),
          SuperQuadric(Vec3(0.5, 0.7, 1.2), 3.0, 12.0, c, R)};
}

}  // namespace

TEST_CASE("the loop's energy terms alone equal those of the full loop integrals", "[geometry][contact]") {
  for (const SuperQuadric& sq : objects()) {
    for (double dz : {-0.4, 0.0, 0.5}) {
      const RowMatX3d loop = wavy_loop(sq, 57, dz);
      for (bool gradients : {false, true}) {
        const LoopIntegrals all = loop_integrals(sq, loop, gradients);
        const LoopIntegrals energy = loop_energy_terms(sq, loop, gradients);
        // The same operations in the same order: equal to the last bit.
        REQUIRE(energy.sliver_area == all.sliver_area);
        REQUIRE(energy.cap_column_volume == all.cap_column_volume);
        REQUIRE(energy.cone_volume_lower == all.cone_volume_lower);
        if (gradients) {
          REQUIRE(energy.grad_sliver_area == all.grad_sliver_area);
          REQUIRE(energy.grad_cap_column_volume == all.grad_cap_column_volume);
          REQUIRE(energy.grad_cone_volume_lower == all.grad_cone_volume_lower);
        }
        // The force terms are not computed.
        REQUIRE(energy.length == 0.0);
        REQUIRE(energy.network_force == Vec3::Zero());
        REQUIRE(energy.network_torque == Vec3::Zero());
        REQUIRE(energy.vector_area_lower == Vec3::Zero());
        REQUIRE(energy.moment_lower == Vec3::Zero());
        REQUIRE(all.length > 0.0);
      }
    }
  }
}

TEST_CASE("SuperQuadric::local gives level, gradient and Hessian as the body-frame norm gives them", "[geometry]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (const SuperQuadric& sq : objects()) {
    for (int k = 0; k < 200; ++k) {
      const Vec3 x = sq.centre() + Vec3(u(rng), u(rng), u(rng));
      const SuperQuadric::Local l = sq.local(x, true);
      REQUIRE(l.level == sq.level(x));
      // gradient(x) is local's; against the body frame's norm gradient, turned to the world.
      REQUIRE(l.gradient == Vec3(sq.rotation() * sq.norm_gradient(sq.body(x))));
      // R H R^T of the same H; the compiler may order the products differently: rounding only.
      const Mat3 H = sq.hessian(x);
      REQUIRE((l.hessian - H).cwiseAbs().maxCoeff() <= 1e-14 * (1.0 + H.cwiseAbs().maxCoeff()));
      REQUIRE(sq.local(x, false).hessian == Mat3::Zero());
      REQUIRE(sq.distance_estimate(x) == l.level / l.gradient.norm());
    }
  }
}
