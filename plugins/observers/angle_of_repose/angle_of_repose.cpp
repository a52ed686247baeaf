// Observer "angle_of_repose": the angles of the two flanks of a pile's free surface, in any
// region of the domain (paper section 5.1 and Fig. 5 for the hopper's and the bin's piles;
// a poured heap; a collapsed column's deposit).
//
// The free surface is traced column by column along profile_axis (horizontal), up being
// against gravity: from the particles (the top particle of each column) or from the output
// grid (the top cell of each grid column whose sampled packing fraction reaches
// surface_packing_fraction). The profile is split at its crest (its highest column) or at a
// given position, and each flank's angle is the straight-line fit of its columns in the
// middle 20-80 % of its heights (observer_common/surface.hpp). Split at the crest, each flank
// is the outer one (outer_flanks()): from its toe inward as far as the surface rises, so that
// a heap whose stream dug a crater between two crests is measured on its outer slopes.

#include "frame.hpp"
#include "json_number.hpp"
#include "surface.hpp"

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace {

using grainflow::ObserverView;
using grainflow::ParameterError;
using grainflow::SurfaceProfile;
using Eigen::Vector3d;
using nlohmann::json;

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "profile_axis": {"type": "array", "unit": "1", "minItems": 3, "maxItems": 3, "items": {"type": "number"}, "default": [1, 0, 0],
      "description": "Horizontal direction (perpendicular to gravity) along which the free surface is traced."},
    )json" GRAINFLOW_REGION_SCHEMA_PROPERTIES R"json(
    "column_width_m": {"type": "number", "unit": "m", "default": 2.5e-3, "exclusiveMinimum": 0,
      "description": "Width of the particle columns whose tops trace the surface (surface_from particles)."},
    "surface_from": {"type": "string", "enum": ["particles", "grid"], "default": "particles",
      "description": "particles: the top particle of each column; grid: the top cell of each column of the output grid with the packing fraction at or above surface_packing_fraction (needs gravity and profile_axis along grid axes)."},
    "surface_packing_fraction": {"type": "number", "unit": "1", "default": 0.3, "exclusiveMinimum": 0, "maximum": 1,
      "description": "The packing fraction that marks the free surface on the grid."},
    "split_m": {"type": "number", "unit": "m",
      "description": "Position along profile_axis that divides the two flanks.",
      "absent": "the crest (the highest column), each flank then the outer one: from its toe inward as far as the surface rises, leaving out a crater between two crests"}
  }
})json";

class AngleOfRepose final : public grainflow::Observer {
 public:
  AngleOfRepose(const grainflow::ModelContext& context, const json& p)
      : name_(context.name),
        frame_(context.gravity_m_per_s2, p.at("profile_axis"), "/profile_axis"),
        region_(*context.geometry, p) {
    column_width_m_ = p.at("column_width_m");
    from_grid_ = p.at("surface_from") == "grid";
    surface_packing_ = p.at("surface_packing_fraction");
    if (p.contains("split_m")) split_m_ = p["split_m"].get<double>();
    for (int a = 0; a < 3; ++a) {
      if (std::abs(std::abs(frame_.up[a]) - 1) < 1e-12) up_axis_ = a;
      if (std::abs(std::abs(frame_.across[a]) - 1) < 1e-12) across_axis_ = a;
    }
    if (from_grid_ && (up_axis_ < 0 || across_axis_ < 0))
      throw ParameterError("/surface_from", "expected gravity and profile_axis along axes of the grid for a surface "
                                            "from the grid, found them oblique (use \"particles\")");
  }

  std::vector<std::string> columns() const override {
    return {name_ + "_left_deg", name_ + "_right_deg", name_ + "_crest_height_m"};
  }

  void start(const ObserverView&) override {}

  void row(const ObserverView& view, std::vector<double>& values) override {
    const Measurement m = measure(view);
    values.push_back(m.angles.left_deg);
    values.push_back(m.angles.right_deg);
    values.push_back(m.crest_height_m);
  }

  json summary(const ObserverView& view) const override {
    const Measurement m = measure(view);
    using grainflow::number_or_null;
    json profile = {{"along_m", m.profile.x_m}, {"height_m", m.profile.top_m}};
    return {{"left_deg", number_or_null(m.angles.left_deg)},   {"right_deg", number_or_null(m.angles.right_deg)},
            {"mean_deg", number_or_null(m.angles.mean_deg())}, {"split_m", number_or_null(m.split_m)},
            {"crest_height_m", number_or_null(m.crest_height_m)}, {"profile", profile}};
  }

  json save_state() const override { return json::object(); }  // measures the present state only
  void restore_state(const json&) override {}

 private:
  struct Measurement {
    SurfaceProfile profile;
    grainflow::FlankAngles angles{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    double split_m = std::numeric_limits<double>::quiet_NaN();
    double crest_height_m = std::numeric_limits<double>::quiet_NaN();
  };

  Measurement measure(const ObserverView& view) const {
    Measurement m;
    m.profile = from_grid_ ? grid_profile(view.grid()) : particle_profile(view);
    if (m.profile.x_m.empty()) return m;
    const auto crest = std::max_element(m.profile.top_m.begin(), m.profile.top_m.end());
    m.crest_height_m = *crest;
    m.split_m = split_m_ ? *split_m_ : m.profile.x_m[std::size_t(crest - m.profile.top_m.begin())];
    m.angles = grainflow::flank_angles(split_m_ ? m.profile : grainflow::outer_flanks(m.profile, m.split_m), m.split_m);
    return m;
  }

  SurfaceProfile particle_profile(const ObserverView& view) const {
    const grainflow::ParticleView& v = view.particles;
    std::vector<double> across, up;
    for (std::size_t i = 0; i < v.count; ++i) {
      if (!region_.contains(v.position(i))) continue;
      across.push_back(grainflow::component(v, i, frame_.across));
      up.push_back(grainflow::component(v, i, frame_.up));
    }
    const std::array<double, 2> range = region_.range(frame_.across), height = region_.range(frame_.up);
    return grainflow::surface_profile(across, up, range[0], range[1], height[0], height[1], column_width_m_, view.ranks);
  }

  /// Per grid column along the profile axis (over the region's depth), the top of the
  /// highest cell at or above the surface packing fraction.
  SurfaceProfile grid_profile(const grainflow::FieldGrid& grid) const {
    const int depth_axis = 3 - up_axis_ - across_axis_;
    const bool forward = frame_.across[across_axis_] > 0;
    SurfaceProfile profile;
    for (int c = 0; c < grid.cells[across_axis_]; ++c) {
      double top = -std::numeric_limits<double>::infinity();
      std::array<int, 3> cell{};
      cell[across_axis_] = c;
      for (int d = 0; d < grid.cells[depth_axis]; ++d) {
        cell[depth_axis] = d;
        for (int u = 0; u < grid.cells[up_axis_]; ++u) {
          cell[up_axis_] = u;
          const Vector3d centre = grid.centre(cell[0], cell[1], cell[2]);
          if (!region_.contains(centre) || grid.at(cell[0], cell[1], cell[2]).packing_fraction < surface_packing_) continue;
          top = std::max(top, centre.dot(frame_.up) + 0.5 * grid.cell_size_m);
        }
      }
      if (!std::isfinite(top)) continue;
      cell[depth_axis] = 0;
      cell[up_axis_] = 0;
      profile.x_m.push_back(grid.centre(cell[0], cell[1], cell[2]).dot(frame_.across));
      profile.top_m.push_back(top);
    }
    if (!forward) {  // the profile axis runs against the grid's: ascending along the profile
      std::reverse(profile.x_m.begin(), profile.x_m.end());
      std::reverse(profile.top_m.begin(), profile.top_m.end());
    }
    return profile;
  }

  std::string name_;
  grainflow::VerticalFrame frame_;
  grainflow::Region region_;
  double column_width_m_ = 2.5e-3, surface_packing_ = 0.3;
  bool from_grid_ = false;
  std::optional<double> split_m_;
  int up_axis_ = -1, across_axis_ = -1;
};

}  // namespace

GRAINFLOW_PLUGIN(AngleOfRepose, "angle_of_repose", "1.1.0",
                 "Angles of a pile's two flanks from its free surface (particles or the output grid), in any region",
                 kSchema)
