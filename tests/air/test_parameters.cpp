// The plugin as the core sees it: loaded by the core's plugin registry from the built
// library, its schema complete (every leaf with type, default and description, numbers
// with a unit), the model it creates identical to the solver linked directly; and the
// ParameterError messages for parameters that do not fit the domain, naming the JSON path.

#include "air_test_support.hpp"
#include "plugin_registry.hpp"

#include <doctest/doctest.h>

using namespace grainflow;
using nlohmann::json;

namespace {

/// The path and message of the ParameterError (or InputError, for the geometry) that
/// building the solver throws.
std::pair<std::string, std::string> refusal(const json& parameters, const json& geometry = air_test::hopper()) {
  try {
    air_test::make_solver(parameters, geometry);
  } catch (const ParameterError& e) {
    return {e.path(), e.what()};
  }
  return {"", "accepted"};
}

}  // namespace

TEST_CASE("the projection plugin loads through the core's registry and matches the linked solver") {
  PluginRegistry registry;
  REQUIRE(registry.load_file(GRAINFLOW_AIR_PLUGIN_FILE));
  const LoadedPlugin* plugin = registry.find(PluginKind::air, "projection");
  REQUIRE(plugin != nullptr);
  for_each_schema_leaf(plugin->parameter_schema, "", [](const std::string& path, const nlohmann::ordered_json& leaf) {
    INFO(path);
    CHECK(leaf.contains("type"));
    CHECK(leaf.contains("description"));
    // A per-patch treatment has no default of its own: the patch's type gives it.
    CHECK((leaf.contains("default") || path.find("/patches/<name>/") != std::string::npos));
    if (leaf.value("type", "") == "number" || leaf.value("type", "") == "integer") CHECK(leaf.contains("unit"));
  });

  const json parameters = json::object();
  const json resolved = air_test::resolve(plugin->parameter_schema, parameters);
  auto linked = air_test::make_solver(parameters, air_test::hopper());
  ModelContext context = linked.context();
  std::string log;
  context.log_info = [&](std::string_view line) { log += std::string(line) + "\n"; };
  ModelPtr<AirSolver> loaded(static_cast<AirSolver*>(plugin->manifest->create(context, resolved)),
                             ModelDeleter<AirSolver>{plugin->manifest->destroy});
  CHECK(loaded->grid().cells == std::array<int, 3>{80, 4, 200});
  CHECK(log.find("4 levels (80x4x200, 40x2x100, 20x1x50, 10x1x25), coarsest factorised") != std::string::npos);
  CHECK(loaded->gas_density_kg_per_m3() == doctest::Approx(101325.0 / (287 * 293)));
  CHECK(loaded->ambient_pressure_Pa() == 101325.0);
  CHECK(loaded->gas_viscosity_Pa_s() == 1.81e-5);
  // Air at rest before the first step.
  double speed = 0;
  for (const auto& u : loaded->velocity_m_per_s())
    for (double v : u) speed = std::max(speed, std::abs(v));
  CHECK(speed == 0.0);

  air_test::Grains grains(loaded->grid());
  for (std::size_t c = 0; c < grains.rate_per_s.size(); ++c) grains.rate_per_s[c] = (c % 7 == 0) ? -1.0 : 0.0;
  loaded->advance(1e-4, grains.coupling());
  linked->advance(1e-4, grains.coupling());
  double difference = 0, scale = 0;
  for (std::size_t c = 0; c < grains.rate_per_s.size(); ++c) {
    difference = std::max(difference, std::abs(loaded->pressure_Pa()[c] - linked->pressure_Pa()[c]));
    scale = std::max(scale, std::abs(linked->pressure_Pa()[c]));
  }
  CHECK(scale > 0);
  CHECK(difference <= 1e-12 * scale);
}

TEST_CASE("parameters that do not fit the domain or the geometry are refused with their path") {
  CHECK(refusal({{"cell_size_m", 0.0013}}).first == "/cell_size_m");
  CHECK(refusal({{"patches", {{"z_max", {{"wall_velocity_m_per_s", {1.0, 0.0, 0.0}}}}}}}).first ==
        "/patches/z_max/wall_velocity_m_per_s");  // an open face cannot move
  CHECK(refusal({{"patches", {{"z_min", {{"wall_velocity_m_per_s", {0.0, 0.0, 1.0}}}}}}}).first ==
        "/patches/z_min/wall_velocity_m_per_s");  // a wall moves along itself only
  CHECK(refusal({{"patches", {{"floor", {{"treatment", "slip"}}}}}}).first == "/patches/floor");  // no such patch
  CHECK(refusal({{"patches", {{"hopper_bottom_left", {{"treatment", "open"}}}}}}).first ==
        "/patches/hopper_bottom_left/treatment");  // open is for faces
  const json periodic_x = air_test::box({0, 0, 0}, {0.1, 0.005, 0.25}, {{"x_min", "periodic"}, {"x_max", "periodic"}});
  CHECK(refusal({{"patches", {{"x_min", {{"treatment", "no_slip"}}}}}}, periodic_x).first == "/patches/x_min/treatment");
  // A plate between two planes of cell centres blocks the faces it separates; one too small
  // to separate any two cell centres is refused.
  const auto plate = [](json min_m, json max_m) {
    json g = air_test::box({0, 0, 0}, {0.1, 0.005, 0.25});
    g["patches"] = {{{"name", "p"}, {"min_m", min_m}, {"max_m", max_m}}};
    return g;
  };
  CHECK(refusal(json::object(), plate({0, 0, 0.1}, {0.05, 0.005, 0.1})).first == "");       // on the plane z = 80 cells
  CHECK(refusal(json::object(), plate({0, 0, 0.1006}, {0.05, 0.005, 0.1006})).first == "");  // between planes
  CHECK(refusal(json::object(), plate({0, 0, 0.1}, {0.0005, 0.005, 0.1})).first == "/cell_size_m");  // separates none
  // hypre needs MPI running (a run by mpirun or srun); a program started by hand has none.
  const auto hypre = refusal({{"pressure_solver", "hypre"}});
  CHECK(hypre.first == "/pressure_solver");
  CHECK(hypre.second.find(projection::hypre_available() ? "mpirun" : "no hypre") != std::string::npos);
}
