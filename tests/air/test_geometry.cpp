// One geometry for the grains and the air: on the wedge hopper (walls at 30 degrees from the
// vertical, a removable slit), the air's blocked cell faces are exactly where the grains'
// boundary hides one cell centre from the next, before and after the slit opens. Reference:
// docs/model.md sections 4 and 6 (a face is blocked where a patch separates the two cell
// centres it joins; the grains' pair filter drops a pair whose segment crosses a patch).
// Tolerance: none, every interior face of the 80 x 4 x 200 grid agrees.

#include "air_test_support.hpp"
#include <grainflow/boundary.hpp>
#include "plugin_registry.hpp"

#include <doctest/doctest.h>

using namespace grainflow;
using nlohmann::json;

namespace {

/// The faces inside the box where the air and the grains disagree on whether the two cell
/// centres see each other.
int disagreements(const air_test::AirOnGeometry& air, const Boundary& grains, int& blocked) {
  const AirGrid g = air->grid();
  int differ = 0;
  blocked = 0;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < g.cells[2]; ++k)
      for (int j = 0; j < g.cells[1]; ++j)
        for (int i = 0; i < g.cells[0]; ++i) {
          std::array<int, 3> x{i, j, k};
          if (x[c] == 0) continue;  // the box's own faces
          std::array<int, 3> below = x;
          --below[c];
          const Eigen::Vector3d a = air_test::centre(g, below[0], below[1], below[2]), b = air_test::centre(g, i, j, k);
          const bool air_open = air->face_conducts(c, x), grain_open = grains.pair_visible(a, b);
          blocked += air_open ? 0 : 1;
          differ += air_open == grain_open ? 0 : 1;
        }
  return differ;
}

}  // namespace

TEST_CASE("the air and the grains see the same walls: the wedge hopper's inclined walls and its slit") {
  json geometry = air_test::box({0, 0, 0}, {0.1, 0.005, 0.25});
  geometry["hopper_bottom"] = {{"enabled", true}, {"wall_angle_from_vertical_deg", 30}};
  auto air = air_test::make_solver(json::object(), geometry);
  PluginRegistry registry;
  REQUIRE(registry.load_file(GRAINFLOW_BOUNDARY_PLUGIN_FILE));
  const LoadedPlugin* plugin = registry.find(PluginKind::boundary, "mirror_walls");
  REQUIRE(plugin != nullptr);
  const ModelContext context = air.context();
  ModelPtr<Boundary> grains(static_cast<Boundary*>(plugin->manifest->create(
                                context, air_test::resolve(plugin->parameter_schema, json::object()))),
                            ModelDeleter<Boundary>{plugin->manifest->destroy});
  int blocked = 0;
  CHECK(disagreements(air, *grains, blocked) == 0);
  const int closed = blocked;
  CHECK(closed > 32 * 4);  // the slit's 32 x 4 faces and the walls' staircases
  air.remove("slit");
  grains->geometry_changed();
  CHECK(disagreements(air, *grains, blocked) == 0);
  CHECK(blocked == closed - 32 * 4);  // the slit's faces, 40 mm over 1.25 mm cells across 4, rejoin the air
}
