// Test 6: mass conservation of the air (Eq 19), on the paper's grid and geometry: 80 x 4 x
// 200 cells of 1.25 mm, side walls, free front and rear, floor, open top, the hopper
// bottom at z = 100 mm with its 40 mm slit; a bed (Phi = 0.4, beta = 3e4 kg/(m3 s)) in the
// hopper; grains arriving in the bin (dPhi/dt < 0 around x = 50 mm, z = 20 mm) and leaving
// the hopper (dPhi/dt > 0 around z = 150 mm), at unequal rates.
//
// Reference: integrating Eq 19 over the domain, the air leaving through the open faces is
// Q = -integral of dPhi/dt dV. Tolerance: |Q + integral| <= 1e-8 |integral| (measured:
// below 4e-10), and the projection leaves no cell a divergence error
// |div(Phi u) + dPhi/dt| above the pressure tolerance, 1e-8, times the largest divergence it
// removed (both computed from the face velocities; measured: below 8e-9). In the first step
// from rest the removed divergence is dPhi/dt itself, so there the error is also below
// 1e-8 max |dPhi/dt|; later the drag factor rho Phi / (rho Phi + beta dt), which varies at
// the bed's edges, adds to the right-hand side.
//
// The ablation grain_displacement = false leaves dPhi/dt out of the mass balance,
// div(Phi u) = 0: under the same load, with the grains at rest, nothing drives the air, so
// the outflow is zero and so is every face velocity (to 1e-12 of the displacing case's
// outflow, a bound on round-off; measured: exactly 0).

#include "air_test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using namespace grainflow;
using nlohmann::json;

TEST_CASE("mass conservation: the outflow through the open faces is -integral of dPhi/dt") {
  std::string open_faces;
  json faces = json::object();
  SUBCASE("open top") { open_faces = "z_max"; }
  SUBCASE("open top and right side") {
    open_faces = "z_max, x_max";
    faces["x_max"] = "open";
  }
  auto air = air_test::make_solver(json::object(), air_test::hopper(faces));
  const AirGrid grid = air->grid();
  REQUIRE(grid.cells == std::array<int, 3>{80, 4, 200});
  air_test::Grains grains(grid);
  double integral = 0, largest = 0;
  const double volume = std::pow(grid.cell_size_m, 3);
  air_test::hopper_like_load(grid, grains);
  for (double rate : grains.rate_per_s) {
    integral += rate * volume;
    largest = std::max(largest, std::abs(rate));
  }
  for (int s = 0; s < 3; ++s) {
    air->advance(air->max_time_step_s(), grains.coupling());
    const double outflow = air->open_boundary_outflow_m3_per_s();
    const AirStepReport report = air->last_step();
    MESSAGE("open " << open_faces << ", step " << s << ": outflow " << outflow << " m3/s, -integral " << -integral
            << " m3/s, relative error " << std::abs(outflow + integral) / std::abs(integral)
            << "; max |div(Phi u) + dPhi/dt| " << report.max_divergence_error_per_s << " 1/s = "
            << report.max_divergence_error_per_s / air->removed_divergence_per_s() << " of the removed, "
            << report.max_divergence_error_per_s / largest << " max |dPhi/dt|; " << report.pressure_iterations << " pressure iterations");
    CHECK(std::abs(outflow + integral) <= 1e-8 * std::abs(integral));
    CHECK(report.max_divergence_error_per_s <= 1e-8 * air->removed_divergence_per_s());
    if (s == 0) CHECK(report.max_divergence_error_per_s <= 1e-8 * largest);
    CHECK(report.pressure_residual <= 1e-8);
  }
}

TEST_CASE("mass conservation without grain displacement: the same load moves no air") {
  const auto outflow_after_one_step = [](bool displacement, double& fastest_m_per_s) {
    auto air = air_test::make_solver({{"grain_displacement", displacement}}, air_test::hopper());
    air_test::Grains grains(air->grid());
    air_test::hopper_like_load(air->grid(), grains);
    air->advance(air->max_time_step_s(), grains.coupling());
    fastest_m_per_s = 0;
    for (const auto& component : air->velocity_m_per_s())
      for (double u : component) fastest_m_per_s = std::max(fastest_m_per_s, std::abs(u));
    return air->open_boundary_outflow_m3_per_s();
  };
  double fastest_displacing = 0, fastest = 0;
  const double displacing = outflow_after_one_step(true, fastest_displacing);
  const double outflow = outflow_after_one_step(false, fastest);
  MESSAGE("outflow through the top " << displacing << " m3/s with the grains' displacement (fastest air "
          << fastest_displacing << " m/s), " << outflow << " m3/s without (fastest " << fastest << " m/s)");
  REQUIRE(std::abs(displacing) > 0);
  CHECK(std::abs(outflow) <= 1e-12 * std::abs(displacing));
  CHECK(fastest <= 1e-12 * fastest_displacing);
}
