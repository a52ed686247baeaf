// The two-dimensional mode ("dimensions": 2, docs/model.md section 9): one layer of particles
// in the plane x-z standing for the whole depth of the slab.
#include "grain_air_exchange.hpp"
#include "hopper_checks.hpp"
#include "sampler.hpp"
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

using namespace grainflow;
using nlohmann::json;

namespace {

ResolvedCase plane_case(const char* file, const std::vector<std::string>& overrides) {
  std::vector<std::string> all = {"dimensions=2"};
  all.insert(all.end(), overrides.begin(), overrides.end());
  return resolve_case(read_case(test::source_dir() / "cases" / file, all), test::registry());
}

/// The coarse hopper case `file` in 2-D (40 x 33 particles), its settling cut to 5 ms, to
/// `end_time_s` after the opening.
ResolvedCase coarse_plane_hopper(const char* file, const std::string& end_time_s, const std::string& grid_override) {
  return plane_case(file, {"bed.counts=[40, 1, 33]", "run.settle.max_time_s=0.005", "run.settle.on_timeout=continue",
                           "run.end_time_s=" + end_time_s, "output.snapshot_times_s=[0.0]", grid_override});
}

/// Runs `simulation` with its outputs in `folder`.
void run_into(Simulation& simulation, const std::filesystem::path& folder) {
  RunOptions options;
  options.output_directory = folder;
  REQUIRE(run(simulation, options) == exit_ok);
}

}  // namespace

// cases/column.json in 2-D. References:
// - static equilibrium: the walls carry the column's weight within 2 % (as the 3-D column);
// - mass: 60 x 50 particles of rho_p phi h0^2 D (D = 5 mm, the slab's depth) weigh what the
//   3-D column's 60 x 3 x 50 particles of rho_p phi h0^3 weigh (D = 3 h0), to 1e-6;
// - plane strain, uniaxial compression: with E_xx = E_yy = 0 Eq 1-3 give
//   tau_xx / tau_zz = tau_yy / tau_zz = A2/A1 = 2/3 (section 5.1). Tolerance 0.15: the
//   settled bed has unloaded and reloaded (Fig. 2) while it rang, and its stress lies on
//   the elastic lines from those turning points (measured on the interior particles: 0.79
//   and 0.72 at the end of this run; right after settling 0.77 and 0.71, and 0.75 and 0.70
//   in the 3-D column);
// - the 2-D kernel's interpolation of the packing fraction in the interior equals the
//   particles' own rho_b/rho_p within 2 % (the kernel integrates to one over the plane).
TEST_CASE("2-D column: the walls carry its weight, K = A2/A1, and the 2-D kernel samples the packing") {
  Simulation simulation(plane_case("column.json", {"bed.counts=[60, 1, 50]", "sph.integrator=leapfrog"}));
  test::TempDir out("grainflow-plane-column");
  run_into(simulation, out.path());

  json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  CHECK(summary["settle"]["settled"] == true);
  CHECK(summary["force_balance"]["error"].get<double>() < 0.02);

  const SphSolver& solver = simulation.solver();
  const double h0 = 1.6666667e-3, rho_p = 2500, packing = 0.6;
  CHECK(std::abs(solver.total_mass_kg() / (9000 * rho_p * packing * h0 * h0 * h0) - 1) < 1e-6);

  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  double xx = 0, yy = 0, zz = 0, own_packing = 0;
  int count = 0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    REQUIRE(store.component(f.position, 1)[i] == 0.0025);  // on the mid-plane
    REQUIRE(store.component(f.velocity, 1)[i] == 0.0);
    const double x = store.component(f.position, 0)[i], z = store.component(f.position, 2)[i];
    if (x < 0.02 || x > 0.08 || z < 0.02 || z > 0.06) continue;
    xx += store.component(f.stress, 0)[i];
    yy += store.component(f.stress, 1)[i];
    zz += store.component(f.stress, 2)[i];
    own_packing += store.component(f.bulk_density, 0)[i] / rho_p;
    ++count;
  }
  REQUIRE(count > 100);
  MESSAGE("tau_xx/tau_zz ", xx / zz, ", tau_yy/tau_zz ", yy / zz, " over ", count, " interior particles");
  CHECK(zz < 0);
  CHECK(std::abs(xx / zz - 2.0 / 3.0) < 0.15);
  CHECK(std::abs(yy / zz - 2.0 / 3.0) < 0.15);

  simulation.solver().refresh_pair_points();
  const ParticleSampler sampler(simulation.solver().pair_points(), simulation.solver().settings());
  // Any y samples the plane: the front face and the mid-plane give the same value.
  const double sampled = sampler.at({0.05, 0.0, 0.04}).packing_fraction;
  CHECK(sampled == sampler.at({0.05, 0.0025, 0.04}).packing_fraction);
  CHECK(std::abs(sampled / (own_packing / count) - 1) < 0.02);
}

// The coarse hopper in 2-D for 30 ms after the opening, as the 3-D test in test_hopper.cpp:
// grains leave the hopper through the slit and nowhere else, mass conserved to round-off,
// every particle on the mid-plane with no velocity along y.
TEST_CASE("2-D coarse hopper: grains leave through the slit only and stay in the plane") {
  test::TempDir out("grainflow-plane-hopper");
  Simulation simulation(coarse_plane_hopper("hopper_vacuum_coarse.json", "0.03", "output.grid.times_s=[0.03]"));
  run_into(simulation, out.path());

  json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  test::check_discharge_through_outlet_only(summary, simulation.solver());
  test::check_particles_in_box(simulation.solver());
  const ParticleStore& store = simulation.solver().store();
  const auto& f = simulation.solver().fields();
  for (std::size_t i = 0; i < store.size(); ++i) {
    REQUIRE(store.component(f.position, 1)[i] == 0.0025);
    REQUIRE(store.component(f.velocity, 1)[i] == 0.0);
  }
}

// The coarse hopper in air in 2-D for 10 ms after the opening. References: a particle stands
// for the whole depth, so its solid volume is spread alike over every cell along y and the
// solid fraction is the same in each (exactly: the same weights); the air, forced alike
// along y between free front and rear faces, stays uniform in y (to 1e-9 of its largest
// speed: round-off of the pressure solve); the momentum the grains receive is what the
// air loses, to round-off (1e-12 of the force), as in 3-D (test_air_coupling.cpp).
TEST_CASE("2-D coarse hopper in air: the air sees a slab uniform along y, and momentum is exchanged exactly") {
  test::TempDir out("grainflow-plane-air");
  Simulation simulation(coarse_plane_hopper("hopper_air_coarse.json", "0.01", "output.grid.enabled=false"));
  run_into(simulation, out.path());

  const GrainAirExchange& exchange = *simulation.exchange();
  const AirGrid& grid = exchange.grid();
  REQUIRE(grid.cells[1] == 2);
  const auto solid = exchange.solid_fraction();
  const auto air = exchange.air().velocity_m_per_s();
  double largest_speed = 0, largest_difference = 0;
  std::size_t solid_cells = 0;
  for (int k = 0; k < grid.cells[2]; ++k)
    for (int i = 0; i < grid.cells[0]; ++i) {
      const std::size_t front = (std::size_t(k) * 2 + 0) * grid.cells[0] + i, rear = front + grid.cells[0];
      REQUIRE(solid[front] == solid[rear]);
      if (solid[front] > 0) ++solid_cells;
      for (int a : {0, 2}) {
        largest_speed = std::max(largest_speed, std::abs(air[a][front]));
        largest_difference = std::max(largest_difference, std::abs(air[a][front] - air[a][rear]));
      }
    }
  CHECK(solid_cells > 100);
  REQUIRE(largest_speed > 0);
  CHECK(largest_difference <= 1e-9 * largest_speed);
  const Eigen::Vector3d on_grains = exchange.force_on_grains_N(), on_air = exchange.force_on_air_N();
  REQUIRE(on_grains.norm() > 0);
  CHECK((on_grains + on_air).norm() <= 1e-12 * on_grains.norm());
}

TEST_CASE("2-D lattice: h = eta (m0/rho_b)^(1/2), and the neighbours are the lattice's points within 2h") {
  // Reference: docs/model.md section 1, "Kernel": on the bed's square lattice of spacing h0,
  // m0 / rho_b = h0^2, so h = eta h0, and an interior particle's neighbours are the other lattice
  // points at a distance below 2 eta h0, counted here independently. The
  // lattice is unjittered and no eta puts a lattice point on the support's edge (at eta = 1
  // four lie on it: a count of 9 or 13 would be round-off's choice).
  for (const double eta : {1.1, 1.3, 1.45}) {
    CAPTURE(eta);
    Simulation simulation(plane_case("column.json", {"bed.counts=[20, 1, 20]", "run.perturbation.lattice_jitter_fraction=0",
                                                     "sph.smoothing_length_factor=" + std::to_string(eta)}));
    SphSolver& solver = simulation.solver();
    solver.evaluate_current_state();
    int lattice_points = 0;
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) lattice_points += (i * i + j * j < 4 * eta * eta && (i != 0 || j != 0)) ? 1 : 0;
    const ParticleStore& store = solver.store();
    const auto& f = solver.fields();
    const double h0 = 1.6666667e-3;
    int checked = 0;
    for (std::size_t i = 0; i < store.size(); ++i) {
      const double x = store.component(f.position, 0)[i], z = store.component(f.position, 2)[i];
      if (x < 8 * h0 || x > 12 * h0 || z < 8 * h0 || z > 12 * h0) continue;  // 4 spacings from walls and surface
      CHECK(store.component(f.smoothing_length, 0)[i] == doctest::Approx(eta * h0).epsilon(1e-9));
      CHECK(store.component(f.neighbour_count, 0)[i] == lattice_points);
      ++checked;
    }
    CHECK(checked > 10);
  }
}
