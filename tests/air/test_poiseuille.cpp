// Test 2: plane Poiseuille flow between two walls driven by a uniform body force G.
//
// Reference: the steady solution of mu u'' = -G with u = 0 on the walls z = 0, H:
// u(z) = G z (H - z) / (2 mu), u_max = G H^2 / (8 mu) (any fluid-mechanics text, e.g.
// Batchelor 1967, section 4.2).
//
// The force comes through the drag term beta (u_p - u) of Eq 18: grains "moving" at
// u_p = 1e4 m/s with beta = G / u_p exert G (1 - u / u_p), uniform to 1e-6 relative since
// u <= 0.01 m/s (the Brinkman correction, (H^2 beta / mu) / 10 ~ 1e-6, is as small). Air of
// the defaults, H = 16 mm (16 cells of 1 mm), periodic in x (4 cells) and y (1 cell), marched
// for 40 s (about 23 decay times H^2 / (pi^2 nu) of the slowest mode).
// Tolerance: 1 % of u_max at every cell (measured: 0.39 %, the (h / H)^2 of the mirror-ghost
// wall condition, which shifts the discrete parabola by G h^2 / (8 mu)).
// The same with implicit viscous diffusion at nu dt / h^2 = 7.5, 60 times the explicit
// step (u_max 1e-4 m/s, so that the Courant limit stays above it): its steady state is the
// explicit scheme's (delta form), so the same tolerance holds after 80 steps in place of
// about 4800 (measured: 0.39 % as well).

#include "air_test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <string>

using namespace grainflow;
using nlohmann::json;

TEST_CASE("plane Poiseuille flow driven by a uniform body force matches the parabola") {
  const double h = 1e-3, height = 16e-3;
  double u_max = 0.01;
  json parameters = {{"cell_size_m", h}, {"max_time_step_s", 1.0}};
  std::string diffusion = "explicit";
  SUBCASE("explicit viscous diffusion") {}
  SUBCASE("implicit viscous diffusion, 60 times the explicit step") {
    diffusion = "implicit";
    u_max = 1e-4;
    parameters["max_time_step_s"] = 0.5;
  }
  parameters["viscous_diffusion"] = diffusion;
  auto air = air_test::make_solver(parameters, air_test::box({0, 0, 0}, {4 * h, h, height},
                                                             {{"x_min", "periodic"}, {"x_max", "periodic"},
                                                              {"y_min", "periodic"}, {"y_max", "periodic"},
                                                              {"z_min", "wall"}, {"z_max", "wall"}}));
  const AirGrid grid = air->grid();
  const double mu = air->gas_viscosity_Pa_s();
  const double force_N_per_m3 = 8 * mu * u_max / (height * height);
  const double grain_speed = 1e4;
  air_test::Grains grains(grid);
  std::fill(grains.velocity[0].begin(), grains.velocity[0].end(), grain_speed);
  std::fill(grains.beta.begin(), grains.beta.end(), force_N_per_m3 / grain_speed);

  double t = 0;
  int steps = 0;
  while (t < 40) {
    const double dt = air->max_time_step_s();
    air->advance(dt, grains.coupling());
    t += dt;
    ++steps;
  }
  const auto u = air->velocity_m_per_s()[0];
  double worst = 0;
  for (int k = 0; k < grid.cells[2]; ++k)
    for (int i = 0; i < grid.cells[0]; ++i) {
      const double z = air_test::centre(grid, i, 0, k)[2];
      const double exact = force_N_per_m3 * z * (height - z) / (2 * mu);
      worst = std::max(worst, std::abs(u[air_test::cell_index(grid, i, 0, k)] - exact));
    }
  MESSAGE("Poiseuille, 16 cells across, " << diffusion << " viscous diffusion, " << steps
          << " steps: largest deviation from the parabola " << worst / u_max * 100 << " % of u_max");
  CHECK(worst <= 0.01 * u_max);
}
