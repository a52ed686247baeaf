// The hopper pipeline on the coarse case (2.5 mm), for a few tens of milliseconds after the
// slit opens: outputs present and well formed, grains leave the hopper through the slit and
// nowhere else, mass conserved to round-off. And a checkpoint continued equals the run that
// was not interrupted, bit for bit, with one thread.
#include "checkpoint.hpp"
#include "hopper_checks.hpp"
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <fstream>
#include <iterator>

using namespace grainflow;
using nlohmann::json;

namespace {

ResolvedCase coarse_hopper(const std::vector<std::string>& overrides) {
  return resolve_case(read_case(test::source_dir() / "cases" / "hopper_vacuum_coarse.json", overrides),
                      test::registry());
}

std::vector<std::string> csv_header(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream s(line);
  for (std::string item; std::getline(s, item, ',');) names.push_back(item);
  return names;
}

}  // namespace

TEST_CASE("coarse hopper: outputs are complete and grains leave through the slit only") {
  test::TempDir out("grainflow-hopper");
  // Settling cut short by the case (5 ms, then on), so that the test takes seconds.
  Simulation simulation(coarse_hopper({"run.settle.max_time_s=0.005", "run.settle.on_timeout=continue",
                                       "run.end_time_s=0.03", "output.snapshot_times_s=[0.0, 0.02]",
                                       "output.grid.times_s=[0.0, 0.03]", "output.checkpoint_interval_s=0.02",
                                       R"(observers=[{"model": "hopper"}, {"model": "mass_flow", "name": "outlet",
                                          "parameters": {"patch": "slit"}}])"}));
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);

  for (const char* file : {"run.json", "summary.json", "series.csv", "settle.csv", "particles.pvd", "grids.pvd",
                           "settled.chk", "final.chk", "grids/grid_0000.vti", "grids/grid_0001.vti",
                           "snapshots/initial.vtu", "grainflow.log"})
    CHECK_MESSAGE(std::filesystem::exists(out.path() / file), file);
  const auto columns = csv_header(out.path() / "series.csv");
  for (const char* column : {"t_s", "discharged_mass_kg", "flow_rate_kg_per_s", "mass_hopper_kg", "mass_bin_kg",
                             "kinetic_energy_J", "max_speed_m_per_s", "outlet_centre_velocity_z_m_per_s",
                             "wall_force_over_weight", "hopper_surface_angle_deg", "courant_time_step_s"})
    CHECK_MESSAGE(std::find(columns.begin(), columns.end(), column) != columns.end(), column);

  json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  test::check_discharge_through_outlet_only(summary, simulation.solver());
  // Two observers count the grains through the slit, each by its own rule (the hopper's
  // crossing of the outlet plane inside the outlet, mass_flow's crossing of the patch):
  // the same particles. Reference: mass conservation; tolerance: none.
  CHECK(summary["outlet"]["mass_kg"].get<double>() > 0);
  CHECK(summary["outlet"]["mass_kg"] == summary["hopper"]["discharged_mass_kg"]);
  test::check_particles_in_box(simulation.solver());
  // Compression everywhere in a bed under gravity: both stress ratios are positive numbers.
  const json& ratio = summary["hopper"]["stress_ratio_quasi_static"]["at_end"];
  for (const char* key : {"horizontal_over_vertical", "whole_field_horizontal_over_vertical"}) {
    REQUIRE_MESSAGE(ratio[key].is_number(), key);
    CHECK_MESSAGE(ratio[key].get<double>() > 0, key);
  }
}

namespace {

void check_restart_is_exact(const std::string& integrator) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  test::TempDir dir("grainflow-restart");
  const std::vector<std::string> overrides = {"run.settle.enabled=false", "run.end_time_s=0.004",
                                              "output.checkpoint_interval_s=0.002", "output.snapshot_interval_s=0",
                                              "output.grid.enabled=false", "sph.integrator=" + integrator};
  {
    Simulation whole(coarse_hopper(overrides));
    RunOptions options;
    options.output_directory = dir.path() / "whole";
    REQUIRE(run(whole, options) == exit_ok);
  }
  std::filesystem::path checkpoint;
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "whole" / "checkpoints")) checkpoint = e.path();
  REQUIRE(!checkpoint.empty());
  {
    Simulation continued(coarse_hopper(overrides));
    RunOptions options;
    options.output_directory = dir.path() / "continued";
    options.from_checkpoint = checkpoint;
    REQUIRE(run(continued, options) == exit_ok);
  }
  omp_set_num_threads(threads);

  // Both final states, field by field.
  ParticleStore a, b;
  const auto load = [&](const std::filesystem::path& file, ParticleStore& store) {
    Simulation s(coarse_hopper(overrides));
    std::vector<std::string> missing, ignored;
    const CheckpointInfo info = read_checkpoint(file, s.solver().store(), missing, ignored);
    CHECK(missing.empty());
    CHECK(ignored.empty());
    store = s.solver().store();
    return info;
  };
  const CheckpointInfo ia = load(dir.path() / "whole" / "final.chk", a);
  const CheckpointInfo ib = load(dir.path() / "continued" / "final.chk", b);
  CHECK(ia.clock.steps == ib.clock.steps);
  CHECK(ia.clock.time_s == ib.clock.time_s);
  CHECK(ia.clock.lagged_update_time_step_s == ib.clock.lagged_update_time_step_s);
  REQUIRE(a.size() == b.size());
  for (std::size_t f = 0; f < a.field_count(); ++f)
    for (int c = 0; c < a.field(f).spec.components; ++c) {
      CAPTURE(a.field(f).spec.name);
      const auto column_a = a.column(f, c), column_b = b.column(f, c);
      std::size_t differing = 0;
      for (std::size_t i = 0; i < a.size(); ++i) differing += std::memcmp(&column_a[i], &column_b[i], sizeof(double)) != 0;
      CHECK(differing == 0);
    }
}

}  // namespace

TEST_CASE("a run continued from a checkpoint equals the uninterrupted run bit for bit, with one thread") {
  // Both integrators: the leapfrog's checkpoint also carries its pending update of rho_b and F.
  for (const std::string integrator : {"midpoint_rk2", "leapfrog"}) {
    CAPTURE(integrator);
    check_restart_is_exact(integrator);
  }
}

TEST_CASE("a run continued into its own folder keeps the earlier series: series.csv equals the uninterrupted run's") {
  // Reference: the restart is exact with one thread (test above), so the continued run
  // writes the rows the uninterrupted run wrote after the checkpoint, character for
  // character, after the rows kept from before it.
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  test::TempDir dir("grainflow-continue-in-place");
  const std::vector<std::string> overrides = {"run.settle.enabled=false", "run.end_time_s=0.004",
                                              "output.checkpoint_interval_s=0.002", "output.snapshot_interval_s=0.001",
                                              "output.grid.enabled=false"};
  const auto read = [](const std::filesystem::path& file) {
    std::ifstream in(file);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  RunOptions options;
  options.output_directory = dir.path() / "run";
  {
    Simulation whole(coarse_hopper(overrides));
    REQUIRE(run(whole, options) == exit_ok);
  }
  const std::string series = read(dir.path() / "run" / "series.csv"),
                    snapshots = read(dir.path() / "run" / "particles.pvd");
  std::vector<std::filesystem::path> checkpoints;  // the earliest: mid-run, about t = 0.002 s
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "run" / "checkpoints"))
    checkpoints.push_back(e.path());
  REQUIRE(!checkpoints.empty());
  const std::filesystem::path checkpoint = *std::min_element(checkpoints.begin(), checkpoints.end());
  {
    Simulation continued(coarse_hopper(overrides));
    options.from_checkpoint = checkpoint;
    REQUIRE(run(continued, options) == exit_ok);
  }
  omp_set_num_threads(threads);
  CHECK(std::count(series.begin(), series.end(), '\n') > 4);
  CHECK(read(dir.path() / "run" / "series.csv") == series);
  CHECK(read(dir.path() / "run" / "particles.pvd") == snapshots);
}

TEST_CASE("a damaged checkpoint is refused with exit code 2") {
  test::TempDir dir("grainflow-damaged");
  Simulation s(coarse_hopper({"run.settle.enabled=false"}));
  CheckpointInfo info;
  info.particle_mass_kg = s.solver().settings().particle_mass_kg;
  write_checkpoint(dir.path() / "good.chk", s.solver().store(), info);
  std::string bytes;
  {
    std::ifstream in(dir.path() / "good.chk", std::ios::binary);
    bytes.assign((std::istreambuf_iterator<char>(in)), {});
  }
  bytes[bytes.size() / 2] ^= 0x5a;
  std::ofstream(dir.path() / "bad.chk", std::ios::binary) << bytes;
  const auto result = test::run_cli("run '" + (test::source_dir() / "cases" / "hopper_vacuum_coarse.json").string() +
                                    "' --from '" + (dir.path() / "bad.chk").string() + "' --out '" +
                                    (dir.path() / "out").string() + "'");
  CHECK(result.exit_code == 2);
  CHECK(result.output.find("bad.chk: expected a grainflow checkpoint, found a checksum mismatch") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.path() / "out"));
}
