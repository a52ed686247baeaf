// Test 9: the compressible gas (compressible true): the isothermal ideal gas
// d(rho Phi)/dt + div(rho Phi u) = 0, rho = (P0 + p) / (R T).
//
// References and tolerances:
// - Boyle's law. A sealed box (walls all round, 8 x 4 x 8 cells of 1 mm) at 10 Pa whose void
//   fraction falls uniformly from 1 to 0.75 (grains arriving everywhere alike, 50 steps):
//   no air moves and P Phi stays P0, so p = P0 (1 / Phi - 1) at every cell. The discrete
//   balance Phi_new P_new = Phi_old P_old holds exactly for a uniform field, so the
//   tolerance is the pressure solver's: 1e-8 of P0 (measured: 1e-12).
// - Mass conservation on the paper's grid and geometry at 10 Pa (80 x 4 x 200 cells, the
//   hopper bottom, open top), under the hopper-like load of the mass-conservation test: the
//   gas stored in the cells, sum of (Phi_new P_new - Phi_old P_old) V / (P0 dt), plus the
//   outflow through the open top (ambient density there) is zero, to 1e-8 of the volume the
//   grains displace, integral |dPhi/dt| dV (measured: below 1e-9).
// - The incompressible limit: a gas of the density of air at 1 atm but a stiffer equation
//   of state (P0 = 1e7 and 1e8 Pa, R raised so that P0 / (R T) stays 1.205 kg/m3) under the
//   same load, three steps of 0.2 ms from rest, approaches the incompressible solver's
//   velocities: within 0.1 % of the largest at 1e8 Pa, and at least ten times closer than at
//   1e7 Pa (measured: 6.2 % and 0.040 %; faster than 1 / P0, since the lag V / (P0 G) of
//   the bin's pressure, 0.1 ms at 1e7 Pa, falls below the step). At 1 atm itself it is not close
//   after three steps (78 %): the bin's air is a capacitance V / P0 that the bed's
//   resistance fills in about 10 ms, a lag the incompressible air does not have (measured
//   with this load: 52, 39 and 19 % after 10, 30 and 100 steps of 0.2 ms).

#include "air_test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>

using namespace grainflow;
using nlohmann::json;

TEST_CASE("compressible gas: a sealed box filling with grains follows Boyle's law") {
  const double h = 1e-3, P0 = 10;
  const json parameters = {{"cell_size_m", h}, {"pressure_Pa", P0}, {"compressible", true},
                           {"viscous_diffusion", "implicit"}};
  auto air = air_test::make_solver(parameters, air_test::box({0, 0, 0}, {8 * h, 4 * h, 8 * h},
                                                             {{"x_min", "wall"}, {"x_max", "wall"}, {"y_min", "wall"},
                                                              {"y_max", "wall"}, {"z_min", "wall"}, {"z_max", "wall"}}));
  air_test::Grains grains(air->grid());
  const double dt = 0.01, rate = -0.5;
  double worst = 0, phi = 1;
  for (int s = 0; s < 50; ++s) {
    phi += rate * dt;
    std::fill(grains.void_fraction.begin(), grains.void_fraction.end(), phi);
    std::fill(grains.rate_per_s.begin(), grains.rate_per_s.end(), rate);
    air->advance(dt, grains.coupling());
    const double boyle = P0 * (1 / phi - 1);
    for (double p : air->pressure_Pa()) worst = std::max(worst, std::abs(p - boyle));
  }
  MESSAGE("Phi 1 -> " << phi << ": p = " << air->pressure_Pa()[0] << " Pa against P0 (1 / Phi - 1) = "
          << P0 * (1 / phi - 1) << " Pa; largest deviation over 50 steps " << worst << " Pa");
  CHECK(worst <= 1e-8 * P0);
}

namespace {

struct LoadedRun {
  double storage_plus_outflow_m3_per_s = 0, displaced_m3_per_s = 0;
  std::array<std::vector<double>, 3> velocity;
};

/// Three steps of the hopper-like load from rest; `stiffness` scales P0 and R alike (the
/// density stays that of the ambient pressure given).
LoadedRun hopper_load(double ambient_Pa, bool compressible, double stiffness = 1) {
  const json parameters = {{"pressure_Pa", ambient_Pa * stiffness}, {"compressible", compressible},
                           {"specific_gas_constant_J_per_kg_K", 287 * stiffness},
                           {"viscous_diffusion", "implicit"}};
  auto air = air_test::make_solver(parameters, air_test::hopper());
  const AirGrid grid = air->grid();
  air_test::Grains grains(grid);
  air_test::hopper_like_load(grid, grains);
  const double volume = std::pow(grid.cell_size_m, 3), P0 = air->ambient_pressure_Pa();
  LoadedRun run;
  for (int s = 0; s < 3; ++s) {
    const double dt = air->max_time_step_s();
    const std::vector<double> before(air->pressure_Pa().begin(), air->pressure_Pa().end());
    air->advance(dt, grains.coupling());
    double stored = 0, displaced = 0;
    for (std::size_t c = 0; c < before.size(); ++c) {
      const double phi = grains.void_fraction[c], old_phi = phi - dt * grains.rate_per_s[c];
      stored += (phi * (P0 + air->pressure_Pa()[c]) - old_phi * (P0 + before[c])) * volume / (P0 * dt);
      displaced += std::abs(grains.rate_per_s[c]) * volume;
    }
    run.storage_plus_outflow_m3_per_s =
        std::max(run.storage_plus_outflow_m3_per_s, std::abs(stored + air->open_boundary_outflow_m3_per_s()));
    run.displaced_m3_per_s = displaced;
  }
  for (int c = 0; c < 3; ++c) run.velocity[c].assign(air->velocity_m_per_s()[c].begin(), air->velocity_m_per_s()[c].end());
  return run;
}

/// Largest difference of the velocities over the largest of `reference`'s.
double velocity_difference(const LoadedRun& run, const LoadedRun& reference) {
  double fastest = 0, difference = 0;
  for (int c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < reference.velocity[c].size(); ++i) {
      fastest = std::max(fastest, std::abs(reference.velocity[c][i]));
      difference = std::max(difference, std::abs(run.velocity[c][i] - reference.velocity[c][i]));
    }
  return difference / fastest;
}

}  // namespace

TEST_CASE("compressible gas: mass is conserved at 10 Pa") {
  const LoadedRun thin = hopper_load(10, true);
  MESSAGE("10 Pa: |stored + outflow| " << thin.storage_plus_outflow_m3_per_s << " m3/s against the displaced volume "
          << thin.displaced_m3_per_s << " m3/s");
  CHECK(thin.storage_plus_outflow_m3_per_s <= 1e-8 * thin.displaced_m3_per_s);
}

TEST_CASE("compressible gas: a stiffer gas of the same density approaches the incompressible air") {
  const LoadedRun incompressible = hopper_load(101325, false);
  const double at_1e7 = velocity_difference(hopper_load(101325, true, 1e7 / 101325), incompressible);
  const double at_1e8 = velocity_difference(hopper_load(101325, true, 1e8 / 101325), incompressible);
  MESSAGE("velocities against the incompressible air's, three steps from rest: P0 = 1e7 Pa within " << at_1e7 * 100
          << " %, 1e8 Pa within " << at_1e8 * 100 << " % of the largest");
  CHECK(at_1e8 <= 1e-3);
  CHECK(at_1e8 * 10 <= at_1e7);
}
