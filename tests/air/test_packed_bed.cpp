// Test 4: air forced through a fixed packed bed.
//
// A column, 4 x 2 x 48 cells of 1.25 mm, free sides (x, y), a wall below and open above.
// The lowest 8 cells hold a prescribed dPhi/dt = -s (grains arriving), which pushes air
// up at the superficial velocity m = Phi u = s x 10 mm = 0.01 m/s (Eq 19). Cells 16-31 are
// a bed at rest, Phi = 0.4, beta = 3e4 kg/(m3 s) (model-notes: rho Phi / beta = 1.6e-5 s).
//
// Reference, from Eq 18: in the bed the flow is uniform and steady, so convection and
// diffusion of Phi u vanish and 0 = -Phi dP/dz + beta (u_p - u) with u_p = 0, u = m / Phi:
//   dP/dz = -beta u / Phi = -beta m / Phi^2   (-1875 Pa/m here).
// Tolerance: 1 % on the pressure gradient at the cells inside the bed (not the two cells
// at each edge, where Phi and beta are interpolated to the faces) and on the pressure drop
// between those cells; measured: 3.4e-6 relative, from the momentum flux of the air that
// speeds up from m to m / Phi at the bed's edge, which the three-cell-wide fourth-order
// convection stencil spreads slightly into the bed. Across the whole bed (cell below to
// cell above) the drop is 35.9 Pa against beta m L / Phi^2 = 37.5 Pa: the faces at its edges
// carry the mean of Phi and beta of their two cells.

#include "air_test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace grainflow;
using nlohmann::json;

TEST_CASE("packed bed: the pressure gradient balances the drag, dP/dz = -beta m / Phi^2") {
  const double h = 1.25e-3, phi = 0.4, beta = 3e4, superficial = 0.01;
  const int source_cells = 8, bed_begin = 16, bed_end = 32;
  auto air = air_test::make_solver(json::object(),
                                   air_test::box({0, 0, 0}, {4 * h, 2 * h, 48 * h},
                                                 {{"x_min", "symmetry"}, {"x_max", "symmetry"}, {"y_min", "symmetry"},
                                                  {"y_max", "symmetry"}, {"z_min", "wall"}, {"z_max", "open"}}));
  const AirGrid grid = air->grid();
  air_test::Grains grains(grid);
  for (int k = 0; k < grid.cells[2]; ++k)
    for (int j = 0; j < grid.cells[1]; ++j)
      for (int i = 0; i < grid.cells[0]; ++i) {
        const std::size_t c = air_test::cell_index(grid, i, j, k);
        if (k < source_cells) grains.rate_per_s[c] = -superficial / (source_cells * h);
        if (k >= bed_begin && k < bed_end) {
          grains.void_fraction[c] = phi;
          grains.beta[c] = beta;
        }
      }
  for (int s = 0; s < 5; ++s) air->advance(air->max_time_step_s(), grains.coupling());

  const double expected = -beta * superficial / (phi * phi);
  const auto p = air->pressure_Pa();
  const auto gradient = air->pressure_gradient_Pa_per_m()[2];
  const auto w = air->velocity_m_per_s()[2];
  double worst = 0;
  for (int k = bed_begin + 2; k < bed_end - 2; ++k) {
    const std::size_t c = air_test::cell_index(grid, 1, 1, k);
    worst = std::max(worst, std::abs(gradient[c] / expected - 1));
    CHECK(w[c] == doctest::Approx(superficial / phi).epsilon(1e-9).scale(0));
  }
  const int first = bed_begin + 2, last = bed_end - 3;
  const double drop = p[air_test::cell_index(grid, 1, 1, first)] - p[air_test::cell_index(grid, 1, 1, last)];
  const double expected_drop = -expected * (last - first) * h;
  MESSAGE("packed bed: dP/dz " << gradient[air_test::cell_index(grid, 1, 1, 24)] << " Pa/m (expected " << expected
          << "), largest relative deviation " << worst << "; drop over " << last - first << " cells " << drop
          << " Pa (expected " << expected_drop << "); whole bed, cell below to cell above: "
          << p[air_test::cell_index(grid, 1, 1, bed_begin - 1)] - p[air_test::cell_index(grid, 1, 1, bed_end)]
          << " Pa (beta m L / Phi^2 = " << -expected * (bed_end - bed_begin) * h << " Pa)");
  CHECK(worst <= 0.01);
  CHECK(drop == doctest::Approx(expected_drop).epsilon(0.01).scale(0));
}
