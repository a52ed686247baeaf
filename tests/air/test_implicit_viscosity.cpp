// Test 8: implicit viscous diffusion (viscous_diffusion "implicit"). A shear mode
// u_x = U sin(n pi z / H) between no-slip walls z = 0, H (16 cells of 1 mm), uniform in x
// (periodic, 4 cells) and y (periodic, 1 cell), in still air of the defaults; convection
// and pressure vanish for it, so only the viscous term acts.
//
// References:
// - The continuous decay exp(-nu (n pi / H)^2 t) (the diffusion equation; Batchelor 1967,
//   section 4.3), for the slowest mode n = 1 at nu dt / h^2 = 0.5, three times the
//   explicit scheme's bound: after one decay time H^2 / (pi^2 nu) within 3 % of exp(-1)
//   (measured 2.3 %: the scheme is first order in time for the viscous term, its error per
//   step about lambda^2 with lambda = nu dt k^2 = 0.019).
// - The scheme's own amplification, exact for this mode (the discrete sine is an
//   eigenvector of the mirror-ghost Laplacian with eigenvalue -(4 / h^2) sin^2(n pi h / 2H),
//   and the factorisation is exact for a field that varies along z alone): with
//   lambda = (nu dt / h^2) 4 sin^2(n pi h / 2H), the first stage gives 1 / (1 + lambda) and
//   the second g = 1/2 + 1 / (2 (1 + lambda)^2) per step, which lies in (1/2, 1] for any
//   step. Checked to 1e-9 (relative, round-off) for n = 1 and the shortest mode n = 15 at
//   nu dt / h^2 = 0.5 and 50 (300 times the explicit bound, where the explicit scheme grows
//   by a factor of about 2e4 per step).

#include "air_test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace grainflow;
using nlohmann::json;

namespace {

struct Decay {
  double amplitude = 0;     ///< the mode's amplitude at the end over the start
  double worst_shape = 0;   ///< largest deviation from the sine's shape, over the amplitude
  double time_s = 0;
};

Decay decay(int mode, double viscous_number, int steps) {
  const double h = 1e-3, height = 16 * h, speed = 1e-5;
  const json parameters = {{"cell_size_m", h}, {"viscous_diffusion", "implicit"}};
  auto air = air_test::make_solver(parameters, air_test::box({0, 0, 0}, {4 * h, h, height},
                                                             {{"x_min", "periodic"}, {"x_max", "periodic"},
                                                              {"y_min", "periodic"}, {"y_max", "periodic"},
                                                              {"z_min", "wall"}, {"z_max", "wall"}}));
  const AirGrid grid = air->grid();
  const double nu = air->gas_viscosity_Pa_s() / air->gas_density_kg_per_m3();
  const double dt = viscous_number * h * h / nu;
  // The state starts with m = Phi u on the faces: the x-faces come first, x fastest, one
  // per cell (x periodic), at the cells' heights.
  std::vector<double> state = air->save_state();
  const auto shape = [&](int k) { return std::sin(mode * std::numbers::pi * (k + 0.5) * h / height); };
  for (int k = 0; k < grid.cells[2]; ++k)
    for (int i = 0; i < grid.cells[0]; ++i) state[air_test::cell_index(grid, i, 0, k)] = speed * shape(k);
  air->restore_state(state);
  const air_test::Grains grains(grid);
  for (int s = 0; s < steps; ++s) air->advance(dt, grains.coupling());
  const auto u = air->velocity_m_per_s()[0];
  Decay d;
  d.time_s = steps * dt;
  const int peak = 0;  // the amplitude from the lowest cell, where the sine is nowhere 0
  d.amplitude = u[air_test::cell_index(grid, 0, 0, peak)] / (speed * shape(peak));
  for (int k = 0; k < grid.cells[2]; ++k)
    for (int i = 0; i < grid.cells[0]; ++i)
      d.worst_shape = std::max(d.worst_shape, std::abs(u[air_test::cell_index(grid, i, 0, k)] / speed -
                                                       d.amplitude * shape(k)) / std::abs(d.amplitude));
  return d;
}

double amplification(int mode, double viscous_number) {
  const double s = std::sin(mode * std::numbers::pi / (2 * 16));
  const double lambda = viscous_number * 4 * s * s;
  return 0.5 + 0.5 / ((1 + lambda) * (1 + lambda));
}

}  // namespace

TEST_CASE("implicit viscous diffusion: a shear mode decays as exp(-nu k^2 t) beyond the explicit bound") {
  // In steps of dt = 0.5 h^2 / nu, the decay time H^2 / (pi^2 nu) is 16^2 / (0.5 pi^2).
  const double viscous_number = 0.5, pi = std::numbers::pi;
  const int steps = int(std::lround(16 * 16 / (viscous_number * pi * pi)));
  const Decay d = decay(1, viscous_number, steps);
  const double exact = std::exp(-steps * viscous_number * pi * pi / (16 * 16));
  MESSAGE("n = 1, nu dt / h^2 = 0.5, " << steps << " steps to t = " << d.time_s << " s: amplitude " << d.amplitude
          << " against exp(-nu k^2 t) = " << exact << " (" << (d.amplitude / exact - 1) * 100 << " %)");
  CHECK(std::abs(d.amplitude / exact - 1) <= 0.03);
  CHECK(d.worst_shape <= 1e-9);
}

TEST_CASE("implicit viscous diffusion: the scheme's amplification, stable at 300 times the explicit step") {
  for (const double viscous_number : {0.5, 50.0})
    for (const int mode : {1, 15}) {
      const int steps = 20;
      const Decay d = decay(mode, viscous_number, steps);
      const double expected = std::pow(amplification(mode, viscous_number), steps);
      MESSAGE("n = " << mode << ", nu dt / h^2 = " << viscous_number << ": amplitude after " << steps << " steps "
              << d.amplitude << ", the scheme's g^N " << expected << ", shape error " << d.worst_shape);
      CHECK(std::abs(d.amplitude / expected - 1) <= 1e-9);
      CHECK(d.worst_shape <= 1e-9);
      CHECK(d.amplitude > 0);
      CHECK(d.amplitude < 1);
    }
}
