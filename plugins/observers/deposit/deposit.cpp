// Observer "deposit": the shape and state of a granular deposit in a region: how far it has
// run out along a horizontal axis (its front), how high it stands, how densely its grains
// are packed and whether they have come to rest. For the column collapse (run-out and final
// height, Lube et al. 2005), the bin's pile and any poured heap.
//
// The front is where along profile_axis all but a small fraction of the deposit's particles
// lie behind (front_mass_fraction, default 99 %: a few grains that slide off ahead of the
// deposit do not move it); the height is the highest particle against gravity. Both within
// the region, as is the largest speed, taken over the grains behind the front. The packing is rho_b / rho_p averaged over the particles
// at least `interior_depth_m` below the free surface of their column (a surface particle's
// kernel reaches into the void and under-reads it).

#include "frame.hpp"
#include "json_number.hpp"
#include "surface.hpp"

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace {

using grainflow::ObserverView;
using grainflow::ParameterError;
using Eigen::Vector3d;
using nlohmann::json;

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "profile_axis": {"type": "array", "unit": "1", "minItems": 3, "maxItems": 3, "items": {"type": "number"}, "default": [1, 0, 0],
      "description": "Horizontal direction (perpendicular to gravity) along which the run-out is measured."},
    )json" GRAINFLOW_REGION_SCHEMA_PROPERTIES R"json(
    "front_mass_fraction": {"type": "number", "unit": "1", "default": 0.99, "exclusiveMinimum": 0, "maximum": 1,
      "description": "The front lies ahead of this fraction of the deposit's particles (1: the farthest particle)."},
    "column_width_m": {"type": "number", "unit": "m", "default": 2.5e-3, "exclusiveMinimum": 0,
      "description": "Width of the columns whose tops trace the free surface."},
    "interior_depth_m": {"type": "number", "unit": "m", "default": 5e-3, "minimum": 0,
      "description": "Particles at least this far below the surface of their column count for the packing."}
  }
})json";

class Deposit final : public grainflow::Observer {
 public:
  Deposit(const grainflow::ModelContext& context, const json& p)
      : name_(context.name),
        frame_(context.gravity_m_per_s2, p.at("profile_axis"), "/profile_axis"),
        rho_p_(context.particle_density_kg_per_m3),
        region_(*context.geometry, p) {
    front_fraction_ = p.at("front_mass_fraction");
    column_width_m_ = p.at("column_width_m");
    interior_depth_m_ = p.at("interior_depth_m");
  }

  std::vector<std::string> columns() const override {
    return {name_ + "_front_m", name_ + "_height_m", name_ + "_packing", name_ + "_max_speed_m_per_s"};
  }

  void start(const ObserverView& view) override { initial_ = measure(view); }

  void row(const ObserverView& view, std::vector<double>& values) override {
    const Measurement m = measure(view);
    values.insert(values.end(), {m.front_m, m.height_m, m.packing, m.max_speed_m_per_s});
  }

  json summary(const ObserverView& view) const override {
    const Measurement m = measure(view);
    using grainflow::number_or_null;
    return {{"front_m", number_or_null(m.front_m)},
            {"height_m", number_or_null(m.height_m)},
            {"packing", number_or_null(m.packing)},
            {"max_speed_m_per_s", number_or_null(m.max_speed_m_per_s)},
            {"particles", m.particles},
            {"initial", {{"front_m", number_or_null(initial_.front_m)}, {"height_m", number_or_null(initial_.height_m)},
                         {"packing", number_or_null(initial_.packing)}}}};
  }

  // The region may be empty at the start (a heap poured onto an empty floor): NaN, kept as null.
  json save_state() const override {
    using grainflow::number_or_null;
    return {{"front_m", number_or_null(initial_.front_m)},
            {"height_m", number_or_null(initial_.height_m)},
            {"packing", number_or_null(initial_.packing)}};
  }
  void restore_state(const json& s) override {
    using grainflow::number_or_nan;
    initial_.front_m = number_or_nan(s.at("front_m"));
    initial_.height_m = number_or_nan(s.at("height_m"));
    initial_.packing = number_or_nan(s.at("packing"));
  }

 private:
  struct Measurement {
    double front_m = std::numeric_limits<double>::quiet_NaN(), height_m = std::numeric_limits<double>::quiet_NaN();
    double packing = std::numeric_limits<double>::quiet_NaN(), max_speed_m_per_s = 0;
    std::size_t particles = 0;
  };

  Measurement measure(const ObserverView& view) const {
    const grainflow::ParticleView& v = view.particles;
    std::vector<double> across, up;
    std::vector<std::size_t> index;
    Measurement m;
    for (std::size_t i = 0; i < v.count; ++i) {
      const Vector3d x = v.position(i);
      if (!region_.contains(x)) continue;
      across.push_back(x.dot(frame_.across));
      up.push_back(x.dot(frame_.up));
      index.push_back(i);
    }
    // The front is a quantile of every rank's particles in the region.
    std::vector<double> sorted = view.ranks.gather(across);
    m.particles = sorted.size();
    if (sorted.empty()) return m;
    const std::size_t behind = std::min(sorted.size() - 1, std::size_t(std::ceil(front_fraction_ * double(sorted.size()))) - 1);
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(behind), sorted.end());
    m.front_m = sorted[behind];
    // The height and the largest speed behind the front (each rank's, then the largest).
    std::array<double, 2> largest = {-std::numeric_limits<double>::infinity(), 0.0};
    for (std::size_t k = 0; k < index.size(); ++k) {
      largest[0] = std::max(largest[0], up[k]);
      if (across[k] > m.front_m) continue;
      double speed2 = 0;
      for (int a = 0; a < 3; ++a) speed2 += v.velocity_m_per_s[a][index[k]] * v.velocity_m_per_s[a][index[k]];
      largest[1] = std::max(largest[1], std::sqrt(speed2));
    }
    view.ranks.max(largest);
    m.height_m = largest[0];
    m.max_speed_m_per_s = largest[1];
    // The packing below the surface of each column.
    const auto along = region_.range(frame_.across), height = region_.range(frame_.up);
    const grainflow::SurfaceProfile surface =
        grainflow::surface_profile(across, up, along[0], along[1], height[0], height[1], column_width_m_, view.ranks);
    std::array<double, 2> interior{};  // the packing's sum and its particles
    for (std::size_t k = 0; k < index.size(); ++k) {
      if (up[k] > grainflow::surface_height(surface, across[k], column_width_m_) - interior_depth_m_) continue;
      interior[0] += v.bulk_density_kg_per_m3[index[k]] / rho_p_;
      interior[1] += 1;
    }
    view.ranks.sum(interior);
    if (interior[1] > 0) m.packing = interior[0] / interior[1];
    return m;
  }

  std::string name_;
  grainflow::VerticalFrame frame_;
  double rho_p_;
  grainflow::Region region_;
  double front_fraction_ = 0.99, column_width_m_ = 2.5e-3, interior_depth_m_ = 5e-3;
  Measurement initial_;
};

}  // namespace

GRAINFLOW_PLUGIN(Deposit, "deposit", "1.0.1",
                 "A deposit's run-out front, height, interior packing and largest speed (column collapse, piles)", kSchema)
