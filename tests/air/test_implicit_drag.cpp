// Test 5: implicit drag. Air at rest among grains moving at u_p in a periodic box
// (uniform Phi = 0.4), with beta dt / (rho Phi) = 1e3, the stiffness of the packed bed.
//
// Reference: Eq 18 reduces to rho Phi du/dt = beta (u_p - u), so u - u_p decays as
// exp(-beta t / (rho Phi)): after 5 steps, by exp(-5000). The backward-Euler drag of each
// stage gives the factor 1 / (1 + beta dt / (rho Phi)) per step instead, stable for any
// step. Tolerance: |u - u_p| <= 1e-12 |u_p| after 5 steps (the end state, not the
// transient), the pressure stays 0, and the step allowed afterwards is the air's own
// Courant limit, not the drag relaxation time (measured: 1e-15 after 5 steps). A second
// case with beta dt / (rho Phi) = 0.01 follows the exponential over 100 steps within 1 %
// (measured 0.50 %, the first-order error of backward Euler, n x^2 / 2).

#include "air_test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace grainflow;
using nlohmann::json;

namespace {

struct RelaxationRun {
  double relative_velocity = 0;  ///< max |u - u_p| / |u_p| at the end
  double max_pressure_Pa = 0;
  double next_step_s = 0;
};

RelaxationRun relax(double stiffness, double dt, int steps) {
  const double h = 1.25e-3;
  const json parameters = {{"max_time_step_s", 1.0}};
  auto air = air_test::make_solver(parameters, air_test::box({0, 0, 0}, {8 * h, 8 * h, 8 * h},
                                                             {{"x_min", "periodic"}, {"x_max", "periodic"},
                                                              {"y_min", "periodic"}, {"y_max", "periodic"},
                                                              {"z_min", "periodic"}, {"z_max", "periodic"}}));
  const double phi = 0.4, rho = air->gas_density_kg_per_m3();
  const std::array<double, 3> grain{0.1, -0.05, 0.02};
  air_test::Grains grains(air->grid());
  std::fill(grains.void_fraction.begin(), grains.void_fraction.end(), phi);
  std::fill(grains.beta.begin(), grains.beta.end(), stiffness * rho * phi / dt);
  for (int c = 0; c < 3; ++c) std::fill(grains.velocity[c].begin(), grains.velocity[c].end(), grain[c]);
  for (int s = 0; s < steps; ++s) air->advance(dt, grains.coupling());
  RelaxationRun run;
  const double speed = std::sqrt(grain[0] * grain[0] + grain[1] * grain[1] + grain[2] * grain[2]);
  const auto u = air->velocity_m_per_s();
  for (std::size_t i = 0; i < u[0].size(); ++i) {
    double slip = 0;
    for (int c = 0; c < 3; ++c) slip += (u[c][i] - grain[c]) * (u[c][i] - grain[c]);
    run.relative_velocity = std::max(run.relative_velocity, std::sqrt(slip) / speed);
    run.max_pressure_Pa = std::max(run.max_pressure_Pa, std::abs(air->pressure_Pa()[i]));
  }
  run.next_step_s = air->max_time_step_s();
  return run;
}

}  // namespace

TEST_CASE("implicit drag: beta dt / (rho Phi) = 1e3 stays stable and the air takes the grains' velocity") {
  const double dt = 1e-4;
  const RelaxationRun run = relax(1e3, dt, 5);
  MESSAGE("stiff drag: |u - u_p| / |u_p| = " << run.relative_velocity << " after 5 steps; next step "
          << run.next_step_s << " s");
  CHECK(run.relative_velocity <= 1e-12);
  CHECK(run.max_pressure_Pa <= 1e-12);
  // The next step is the Courant limit of the air at 0.1 m/s: 0.25 x 1.25 mm / 0.1 m/s.
  CHECK(run.next_step_s == doctest::Approx(0.25 * 1.25e-3 / 0.1).epsilon(1e-9).scale(0));
}

TEST_CASE("implicit drag: a mild coupling follows exp(-beta t / (rho Phi))") {
  const double stiffness = 0.01;
  const int steps = 100;
  const RelaxationRun run = relax(stiffness, 1e-4, steps);
  const double exact = std::exp(-stiffness * steps);
  MESSAGE("mild drag: |u - u_p| / |u_p| = " << run.relative_velocity << ", exp(-beta t / (rho Phi)) = " << exact);
  CHECK(run.relative_velocity == doctest::Approx(exact).epsilon(0.01).scale(0));
}
