// The half-sphere estimator of the deformation gradient (Appendix A) on a lattice.
// Reference: for a homogeneous deformation x = X + G (X - X0) the estimator's finite
// differences are exact, F = I + G, also at a free surface where one half sphere is empty
// and the particle itself stands in (one-sided difference). Tolerance 1e-9.
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

using namespace grainflow;
using nlohmann::json;

namespace {

json lattice_case(const char* deformation_gradient) {
  return json{{"geometry", {{"domain", {{"min_m", {0, 0, 0}}, {"max_m", {0.02, 0.02, 0.02}}}},
                            {"faces", {{"x_min", "open"}, {"x_max", "open"}, {"y_min", "open"}, {"y_max", "open"},
                                       {"z_min", "open"}, {"z_max", "open"}}}}},
              {"bed", {{"min_m", {0, 0, 0}}, {"counts", {8, 8, 8}}, {"spacing_m", 2.5e-3}}},
              {"sph", {{"deformation_gradient", deformation_gradient}}}};
}

}  // namespace

TEST_CASE("the half-sphere estimator is exact for homogeneous stretches, surfaces included") {
  Simulation simulation(test::resolve(lattice_case("half_sphere")));
  SphSolver& solver = simulation.solver();
  ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  const Eigen::Matrix3d G = Eigen::Vector3d(1e-3, -2e-3, 3e-3).asDiagonal();
  const Eigen::Vector3d centre(0.01, 0.01, 0.01);
  for (std::size_t i = 0; i < store.size(); ++i) {
    Eigen::Vector3d X;
    for (int a = 0; a < 3; ++a) X[a] = store.component(f.reference_position, a)[i];
    const Eigen::Vector3d x = X + G * (X - centre);
    for (int a = 0; a < 3; ++a) store.component(f.position, a)[i] = x[a];
  }
  solver.evaluate_current_state();
  for (std::size_t i = 0; i < store.size(); ++i) {
    for (int c = 0; c < 9; ++c) {
      const double expected = (c % 4 == 0 ? 1.0 : 0.0) + G(c / 3, c % 3);
      REQUIRE(store.column(f.deformation_gradient, c)[i] == doctest::Approx(expected).epsilon(1e-9).scale(1.0));
    }
  }
}

TEST_CASE("the half-sphere estimator approximates a small simple shear on the lattice") {
  // A shear moves the equatorial neighbours off the dividing planes into one half, so the
  // estimate is no longer exact: F_xz is found within 20 %, and the other components carry
  // errors of the order of the shear itself (measured: up to 3 gamma), not more.
  Simulation simulation(test::resolve(lattice_case("half_sphere")));
  SphSolver& solver = simulation.solver();
  ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  const double gamma = 1e-4;
  for (std::size_t i = 0; i < store.size(); ++i)
    store.component(f.position, 0)[i] += gamma * store.component(f.reference_position, 2)[i];
  solver.evaluate_current_state();
  for (std::size_t i = 0; i < store.size(); ++i) {
    CHECK(store.column(f.deformation_gradient, 2)[i] == doctest::Approx(gamma).epsilon(0.2).scale(0));
    for (int c : {0, 1, 3, 4, 5, 6, 7, 8})
      CHECK(std::abs(store.column(f.deformation_gradient, c)[i] - (c % 4 == 0 ? 1.0 : 0.0)) <= 4 * gamma);
  }
}
