// Test 1: the lid-driven cavity at Re = 100 against Ghia, Ghia & Shin (1982), J. Comput.
// Phys. 48, 387-411, Table I (u on the vertical centre line) and Table II (v on the
// horizontal centre line); the values are in ghia_1982_re100.json.
//
// The cavity is the x-z plane, 64 x 1 x 64 cells, periodic in y; Phi = 1, beta = 0; the lid
// z = L moves at U in +x, the other three sides are walls. Units: L = 1 m, U = 1 m/s,
// rho = 1 kg/m3 (P0 = R = T = 1), mu = 0.01 Pa s, so Re = rho U L / mu = 100. The flow is
// marched to steady state (the velocity changes by less than 1e-5 U over a time L/U).
// The centre lines lie on cell faces: the reported cell-centre velocities on either side are
// averaged, then interpolated linearly between cell centres (and the walls) to Ghia's points.
// Tolerance: 1 % of U at every tabulated point (measured: at most 0.40 % for u, at y = 0.85,
// and 0.84 % for v, at x = 0.86 in the downward jet by the right wall; steady at t = 19 L/U).

#include "air_test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

using namespace grainflow;
using nlohmann::json;

namespace {

/// Linear interpolation of the samples (x[i], y[i]), x increasing, at `at`.
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) {
  const auto it = std::upper_bound(x.begin(), x.end(), at);
  const std::size_t i = std::clamp<std::size_t>(std::size_t(it - x.begin()), 1, x.size() - 1);
  const double w = (at - x[i - 1]) / (x[i] - x[i - 1]);
  return (1 - w) * y[i - 1] + w * y[i];
}

}  // namespace

TEST_CASE("lid-driven cavity at Re = 100 matches Ghia, Ghia and Shin (1982), Tables I and II") {
  const int n = 64;
  const double h = 1.0 / n, lid_m_per_s = 1.0;
  const json parameters = {
      {"cell_size_m", h}, {"pressure_Pa", 1.0}, {"temperature_K", 1.0}, {"specific_gas_constant_J_per_kg_K", 1.0},
      {"viscosity_Pa_s", 0.01}, {"max_time_step_s", 1.0},
      {"patches", {{"z_max", {{"wall_velocity_m_per_s", {lid_m_per_s, 0.0, 0.0}}}}}}};
  auto air = air_test::make_solver(parameters, air_test::box({0, 0, 0}, {1, h, 1},
                                                             {{"x_min", "wall"}, {"x_max", "wall"}, {"y_min", "periodic"},
                                                              {"y_max", "periodic"}, {"z_min", "wall"}, {"z_max", "wall"}}));
  const AirGrid grid = air->grid();
  REQUIRE(grid.cells == std::array<int, 3>{n, 1, n});
  const air_test::Grains grains(grid);

  std::array<std::vector<double>, 2> previous{std::vector<double>(std::size_t(n * n), 0.0),
                                              std::vector<double>(std::size_t(n * n), 0.0)};
  double t = 0, next_check = 1, change = 1;
  int steps = 0, iterations = 0;
  double residual = 0;
  while (change > 1e-5 && t < 100) {
    const double dt = air->max_time_step_s();
    air->advance(dt, grains.coupling());
    t += dt;
    ++steps;
    iterations += air->last_step().pressure_iterations;
    residual = std::max(residual, air->last_step().pressure_residual);
    if (t >= next_check) {
      next_check += 1;
      change = 0;
      for (int c = 0; c < 2; ++c) {
        const auto u = air->velocity_m_per_s()[c == 0 ? 0 : 2];
        for (std::size_t i = 0; i < u.size(); ++i) {
          change = std::max(change, std::abs(u[i] - previous[std::size_t(c)][i]));
          previous[std::size_t(c)][i] = u[i];
        }
      }
    }
  }
  REQUIRE(change <= 1e-5);
  CHECK(residual <= 1e-8);

  std::ifstream in(std::string(GRAINFLOW_AIR_TEST_DATA_DIR) + "/ghia_1982_re100.json");
  const json ghia = json::parse(in);
  const auto u = air->velocity_m_per_s()[0], w = air->velocity_m_per_s()[2];
  // u on the line x = 1/2 (between cells n/2 - 1 and n/2) and w on z = 1/2, with the walls.
  std::vector<double> position{0}, u_line{0}, w_line{0};
  for (int k = 0; k < n; ++k) {
    position.push_back((k + 0.5) * h);
    u_line.push_back(0.5 * (u[air_test::cell_index(grid, n / 2 - 1, 0, k)] + u[air_test::cell_index(grid, n / 2, 0, k)]));
    w_line.push_back(0.5 * (w[air_test::cell_index(grid, k, 0, n / 2 - 1)] + w[air_test::cell_index(grid, k, 0, n / 2)]));
  }
  position.push_back(1);
  u_line.push_back(lid_m_per_s);
  w_line.push_back(0);

  double worst_u = 0, worst_v = 0;
  const auto& tu = ghia["u_on_vertical_centre_line"];
  for (std::size_t i = 0; i < tu["y"].size(); ++i)
    worst_u = std::max(worst_u, std::abs(interpolate(position, u_line, tu["y"][i]) - tu["u"][i].get<double>()));
  const auto& tv = ghia["v_on_horizontal_centre_line"];
  for (std::size_t i = 0; i < tv["x"].size(); ++i)
    worst_v = std::max(worst_v, std::abs(interpolate(position, w_line, tv["x"][i]) - tv["v"][i].get<double>()));
  MESSAGE("cavity 64 x 64, Re 100: steady at t = " << t << " L/U after " << steps << " steps ("
          << double(iterations) / steps << " pressure iterations per step); largest deviation from Ghia et al.: u "
          << worst_u << " U, v " << worst_v << " U");
  CHECK(worst_u <= 0.01 * lid_m_per_s);
  CHECK(worst_v <= 0.01 * lid_m_per_s);
}
