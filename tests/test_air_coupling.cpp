// The grains and the air coupled through the core (grain_air_exchange.cpp), each test with
// its reference: a packed bed the air is forced through, a dilute cloud settling in still
// air, and the coarse hopper in air for a few milliseconds after the slit opens, whose
// exchanged momentum sums to zero.

#include "hopper_checks.hpp"
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

using namespace grainflow;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr double mu = 1.81e-5, rho_air = 1.205, rho_p = 2500, g = 9.8;

/// A column with periodic sides for the grains and the air, a floor and an open top.
json column_case(double height_m, double cell_m, const json& bed, const std::string& drag) {
  const json periodic_sides = {{"x_min", "periodic"}, {"x_max", "periodic"}, {"y_min", "periodic"},
                               {"y_max", "periodic"}, {"z_min", "wall"},     {"z_max", "open"}};
  return {{"geometry", {{"domain", {{"min_m", {0.0, 0.0, 0.0}}, {"max_m", {0.005, 0.005, height_m}}}},
                        {"faces", periodic_sides}}},
          {"bed", bed},
          {"constitutive", {{"model", "almansi"}}},
          {"drag", {{"model", drag}}},
          {"air", {{"model", "projection"}, {"parameters", {{"cell_size_m", cell_m}}}}},
          {"run", {{"end_time_s", 0.0}, {"settle", {{"enabled", false}}}, {"threads", 1}}}};
}

/// Mean over the cells of layer k (the x-y plane at height index k) of a cell field.
double layer_mean(const AirGrid& grid, std::span<const double> field, int k) {
  const std::size_t per_layer = std::size_t(grid.cells[0]) * grid.cells[1];
  double sum = 0;
  for (std::size_t c = 0; c < per_layer; ++c) sum += field[k * per_layer + c];
  return sum / double(per_layer);
}

/// The root of f on [lo, hi] by bisection (f changes sign there).
double bisect(const std::function<double(double)>& f, double lo, double hi) {
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(lo) < 0) == (f(mid) < 0) ? lo = mid : hi = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST_CASE("packed bed: the air forced through it drops the pressure the drag law predicts") {
  // A bed at packing 0.6 (Phi = 0.4), 15 mm deep, translated downward at V = 0.02 m/s in a
  // column closed below: the air under it escapes upward through it. The mixture is
  // incompressible and the floor closed, so Phi u + (1 - Phi) u_p = 0 at every height (Eq
  // 19): the air rises at (1 - Phi) V / Phi and slips through the bed at V / Phi. In the bed
  // the flow is steady and uniform, and Eq 18 reduces to Darcy's balance
  //   dP/dz = -beta (u - u_p) / Phi = -beta(Phi, V/Phi) V / Phi^2,
  // with beta of the drag law (Schiller-Naumann with Eq 21, and Gidaspow, i.e. Ergun's
  // equation, which this balance reproduces). The grains are moved by the test, not by
  // their stresses. Tolerance: 2 % on the mean gradient over the bed's inner 8 mm, where the
  // deposited Phi is uniform to 0.1 %; 2 % on the air's rising speed.
  for (const char* drag : {"schiller_naumann", "gidaspow"}) {
    CAPTURE(drag);
    const double V = 0.02, cell = 1.25e-3;
    const json bed = {{"min_m", {0.0, 0.0, 0.02}}, {"counts", {4, 4, 12}}, {"spacing_m", 1.25e-3}, {"packing_fraction", 0.6}};
    Simulation simulation(test::resolve(column_case(0.06, cell, bed, drag)));
    SphSolver& solver = simulation.solver();
    GrainAirExchange& exchange = *simulation.exchange();
    ParticleStore& store = solver.store();
    const auto& f = solver.fields();
    solver.evaluate_current_state();
    for (std::size_t i = 0; i < store.size(); ++i) store.component(f.velocity, 2)[i] = -V;
    for (int step = 0; step < 40; ++step) {
      const double t = solver.time_s();
      exchange.exchange(solver, f.air_acceleration);
      const double dt = exchange.next_exchange_time_s() - t;
      for (std::size_t i = 0; i < store.size(); ++i) store.component(f.position, 2)[i] -= V * dt;
      solver.set_time_s(t + dt);
    }
    const AirGrid& grid = exchange.grid();
    const auto pressure = exchange.air().pressure_Pa();
    const auto air_w = exchange.air().velocity_m_per_s()[2];
    // Inner cells: bed from 20 mm (minus the 0.8 mm it moved) to 35 mm; keep 24-32 mm.
    const int k_lo = int(0.024 / cell), k_hi = int(0.032 / cell);
    double solid = 0;
    for (int k = k_lo; k <= k_hi; ++k) solid += layer_mean(grid, exchange.solid_fraction(), k) / (k_hi - k_lo + 1);
    const double phi = 1 - solid;
    CHECK(phi == doctest::Approx(0.4).epsilon(0.01).scale(0));
    DragState state;
    state.void_fraction = phi;
    state.slip_speed_m_per_s = V / phi;
    state.gas_density_kg_per_m3 = rho_air;
    state.gas_viscosity_Pa_s = mu;
    const auto law = test::make_model<DragLaw>(PluginKind::drag, drag, json::object(), ModelContext{});
    const double expected_gradient = -law->exchange_coefficient_kg_per_m3_s(state) * V / (phi * phi);
    const double measured_gradient =
        (layer_mean(grid, pressure, k_hi) - layer_mean(grid, pressure, k_lo)) / ((k_hi - k_lo) * cell);
    CHECK(measured_gradient == doctest::Approx(expected_gradient).epsilon(0.02).scale(0));
    CHECK(layer_mean(grid, air_w, (k_lo + k_hi) / 2) == doctest::Approx((1 - phi) * V / phi).epsilon(0.02).scale(0));
  }
}

TEST_CASE("a dilute cloud settling in still air reaches the Schiller-Naumann terminal velocity") {
  // 100 um beads at packing 0.01 (Phi = 0.99), 20 mm of cloud in a column closed below. At
  // the terminal state the drag carries the grains' weight less the pressure gradient that
  // the same drag sets up in the air (Eq 17, 18): S_p = beta w = Phi (1 - Phi) rho_p g with
  // w = |u - u_p| the slip, i.e. from Eq 20
  //   18 mu xi(Phi) (1 + 0.15 Re^0.687) w / (Dp^2 Cc) = Phi rho_p g,   Re = rho Dp w / mu.
  // The relaxation time is about 0.05 s; after 0.3 s the slip is within e^-5 of its end
  // value. Tolerance: 2 % on the slip at the cloud's middle (edges and the transient).
  const double Dp = 1e-4, cell = 2.5e-3, end_s = 0.3;
  const json bed = {{"min_m", {0.0, 0.0, 0.2}}, {"counts", {2, 2, 8}}, {"spacing_m", 2.5e-3}, {"packing_fraction", 0.01}};
  json document = column_case(0.3, cell, bed, "schiller_naumann");
  document["material"] = {{"particle_diameter_m", Dp}};
  document["run"]["end_time_s"] = end_s;
  test::TempDir out("grainflow-cloud");
  Simulation simulation(test::resolve(document));
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);

  const SphSolver& solver = simulation.solver();
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  double z_mean = 0, w_grains = 0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    z_mean += store.component(f.position, 2)[i] / double(store.size());
    w_grains += store.component(f.velocity, 2)[i] / double(store.size());
  }
  const GrainAirExchange& exchange = *simulation.exchange();
  const int k = int(z_mean / cell);
  const double phi = 1 - layer_mean(exchange.grid(), exchange.solid_fraction(), k);
  const double w_air = layer_mean(exchange.grid(), exchange.air().velocity_m_per_s()[2], k);
  const double cc = 1 + 2 * 6.6e-8 / Dp * 1.257;  // Kn << 1: Cc = 1 + 1.257 Kn
  const double xi = 3.8 - 5.4 / phi + 2.6 / (phi * phi);
  const double terminal = bisect(
      [&](double w) {
        return 18 * mu * xi * (1 + 0.15 * std::pow(rho_air * Dp * w / mu, 0.687)) * w / (Dp * Dp * cc) - phi * rho_p * g;
      },
      0.0, 2.0);
  MESSAGE("terminal slip ", terminal, " m/s, measured ", w_air - w_grains, " m/s at Phi ", phi);
  CHECK(phi == doctest::Approx(0.99).epsilon(0.002).scale(0));
  CHECK(w_air - w_grains == doctest::Approx(terminal).epsilon(0.02).scale(0));
  // The air displaced by the falling grains rises through the cloud (Eq 19 with a closed floor).
  CHECK(w_air == doctest::Approx(-(1 - phi) * w_grains / phi).epsilon(0.05).scale(0));
}

TEST_CASE("coarse hopper in air: outputs, the air fields, and momentum exchanged summing to zero") {
  test::TempDir out("grainflow-hopper-air");
  Simulation simulation(
      resolve_case(read_case(test::source_dir() / "cases" / "hopper_air_coarse.json",
                             {"run.settle.max_time_s=0.005", "run.settle.on_timeout=continue", "run.end_time_s=0.02",
                              "output.snapshot_times_s=[0.0]", "output.grid.times_s=[0.0, 0.02]",
                              "output.checkpoint_interval_s=0.02"}),
                   test::registry()));
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);

  std::ifstream series(out.path() / "series.csv");
  std::string header;
  std::getline(series, header);
  for (const char* column : {"interaction_over_gravity", "air_time_step_s", "air_pressure_iterations",
                             "air_pressure_residual", "air_max_divergence_error_per_s"})
    CHECK_MESSAGE(header.find(column) != std::string::npos, column);
  std::ifstream grid(out.path() / "grids" / "grid_0001.vti");
  const std::string vti((std::istreambuf_iterator<char>(grid)), std::istreambuf_iterator<char>());
  for (const char* field : {"air_velocity_m_per_s", "air_pressure_Pa", "drag_on_grains_N_per_m3"})
    CHECK_MESSAGE(vti.find(field) != std::string::npos, field);

  json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  CHECK(summary["status"] == "done");
  // Reference: Newton's third law as the exchange implements it (equal and opposite drag
  // per cell, shared among the grains in it). Tolerance: round-off, 1e-12 of the force.
  const GrainAirExchange& exchange = *simulation.exchange();
  const Eigen::Vector3d on_grains = exchange.force_on_grains_N(), on_air = exchange.force_on_air_N();
  REQUIRE(on_grains.norm() > 0);
  CHECK((on_grains + on_air).norm() <= 1e-12 * on_grains.norm());
  // The pressure solver met its tolerance at every air step (projection's default 1e-8).
  CHECK(summary["air"]["pressure_residual_max"].get<double>() <= 1e-8);
  // The air took its own steps, none longer than projection's max_time_step_s (2e-4 s):
  // at least 100 in the 20 ms.
  CHECK(summary["air"]["steps"].get<int>() >= 100);
  // Grains leave the hopper through the slit and nowhere else, as in the vacuum.
  test::check_discharge_through_outlet_only(summary, simulation.solver());
}

TEST_CASE("an air run's checkpoint before its first air step continues as the straight run") {
  // Reference: the straight run itself. Its air starts at t = 0 from nothing; a checkpoint
  // written before the first air step (a run to t = 0) holds no air state, so the run
  // continued from it starts the air the same way, and its series row at 1 ms is the same
  // bytes (a saved state of the air's unmade fields once gave NaN drag).
  test::TempDir out("grainflow-air-first-step");
  const fs::path case_file = test::source_dir() / "cases" / "hopper_air_coarse.json";
  const std::vector<std::string> common = {"run.settle.enabled=false", "run.threads=1"};
  const auto run_to = [&](const std::string& folder, double end_time_s, const fs::path& from) {
    std::vector<std::string> overrides = common;
    overrides.push_back(fmt::format("run.end_time_s={}", end_time_s));
    Simulation simulation(resolve_case(read_case(case_file, overrides), test::registry()));
    RunOptions options;
    options.output_directory = out.path() / folder;
    options.from_checkpoint = from;
    REQUIRE(run(simulation, options) == exit_ok);
    std::ifstream series(out.path() / folder / "series.csv");
    std::string line, last;
    while (std::getline(series, line)) last = line;
    return last;
  };
  run_to("at_zero", 0.0, {});
  CHECK(run_to("continued", 0.001, out.path() / "at_zero" / "final.chk") == run_to("straight", 0.001, {}));
}
