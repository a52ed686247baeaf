// cases/column.json: a granular column settles in a box (issue 2).
// Reference: static equilibrium. Once settled, the forces of the grains on the walls and the
// bottom (summed over the ghost-particle interactions, averaged over the last 5 ms as a load
// cell would) equal the column's weight within 2 %; no particle is outside the box; the
// largest speed is below 0.5 mm/s (the settling criterion of section 3, "hundreds of um/s").
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <fstream>

using namespace grainflow;

namespace {

void check_column_settles(const std::vector<std::string>& overrides) {
  const CaseDocument document = read_case(test::source_dir() / "cases" / "column.json", overrides);
  const ResolvedCase resolved = resolve_case(document, test::registry());
  Simulation simulation(resolved);
  test::TempDir out("grainflow-column");
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);

  nlohmann::json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  CHECK(summary["settle"]["settled"] == true);
  MESSAGE("settled after ", summary["settle"]["time_s"].get<double>(), " s; force balance error ",
          summary["force_balance"]["error"].get<double>());
  CHECK(summary["force_balance"]["window_s"].get<double>() >= 0.005 - 1e-6);
  CHECK(summary["force_balance"]["error"].get<double>() < 0.02);

  const SphSolver& solver = simulation.solver();
  CHECK(solver.max_speed_m_per_s() < 5e-4);
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  const double width = 0.1, depth = 0.005, height = 0.12, skin = 0.2 * 1.6666667e-3;
  std::size_t outside = 0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    const double x = store.component(f.position, 0)[i], y = store.component(f.position, 1)[i],
                 z = store.component(f.position, 2)[i];
    // x and z are walls; y is periodic, where a particle may overshoot by up to the
    // neighbour skin until the next list rebuild wraps it.
    if (x < 0 || x > width || z < 0 || z > height || y < -skin || y > depth + skin) ++outside;
  }
  CHECK(outside == 0);
}

}  // namespace

TEST_CASE("the granular column settles and the walls carry its weight within 2 %") { check_column_settles({}); }

// The same equilibrium reached with the one-evaluation integrator (issue 5).
TEST_CASE("with the leapfrog integrator the column settles and the walls carry its weight within 2 %") {
  check_column_settles({"sph.integrator=leapfrog"});
}

// A bed that has not settled by run.settle.max_time_s stops (exit 1) and says why: grains still
// faster than the threshold, or below it for less than the hold time. 0.002 s of a 2-D column.
TEST_CASE("an unsettled bed stops with exit 1 and says whether it was too fast or held too briefly") {
  const std::string column = "run '" + (test::source_dir() / "cases" / "column.json").string() +
                             "' --set dimensions=2 --set bed.spacing_m=0.0025 --set bed.counts=[12,1,20]"
                             " --set geometry.domain.max_m=[0.03,0.005,0.12] --set run.settle.max_time_s=0.002";
  test::TempDir out("grainflow-unsettled");
  const auto fast = test::run_cli(column + " --set run.settle.max_speed_m_per_s=1e-12 --out '" +
                                  (out.path() / "fast").string() + "'");
  CHECK(fast.exit_code == 1);
  CHECK(fast.output.find("the bed did not settle in 0.002 s: the largest speed is still") != std::string::npos);
  // Below a threshold of 10 m/s from the start, but the hold (10 ms) is longer than the 2 ms allowed.
  const auto brief = test::run_cli(column + " --set run.settle.max_speed_m_per_s=10 --set run.settle.hold_time_s=0.01"
                                   " --out '" + (out.path() / "brief").string() + "'");
  CHECK(brief.exit_code == 1);
  CAPTURE(brief.output);
  CHECK(brief.output.find("has stayed below the threshold 1e+04 mm/s for only the last 2 ms of the 10 ms it must hold") !=
        std::string::npos);
}
