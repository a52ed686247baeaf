// Observer "layer_flow": a layer of grains flowing along x over a flat base z = base_m,
// periodic in x, as on a chute with gravity tilted in the plane x-z (cases/validation/
// incline_2d.json). At every row of series.csv: the depth-averaged (mass-weighted) velocity
// along x, the layer's thickness and its mean packing; in summary.json their means over the
// rows from average_from_s on, and the velocity profile over the height, in bins of the
// height over the thickness.
//
// The thickness is the one the mass gives at the mean packing, H = M / (rho_p phi W D)
// with W the domain's width along x and D its depth along y (the slab's, in 2-D), so that
// H and phi are the h and phi of a uniform layer of the same mass: what the closed-form
// solutions of a chute take (GDR MiDi, Eur. Phys. J. E 14, 2004; docs/validation.md).

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <vector>

namespace {

using grainflow::ObserverView;
using grainflow::ParameterError;
using nlohmann::json;

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "base_m": {"type": "number", "unit": "m",
      "description": "Height z of the base the layer flows on.",
      "absent": "the domain's floor, geometry.domain.min_m[2]"},
    "bins": {"type": "integer", "unit": "1", "default": 10, "minimum": 1, "maximum": 1000,
      "description": "Bins of the velocity profile, of equal height over the thickness: bin k holds the particles with (z - base_m) / H in [k / bins, (k + 1) / bins) (the top bin also those above H)."},
    "average_from_s": {"type": "number", "unit": "s", "default": 0, "minimum": 0,
      "description": "The summary's means are over the rows of series.csv from this time on (the steady part of the run)."}
  }
})json";

/// One row's measurement.
struct LayerState {
  double mean_velocity_m_per_s = 0, thickness_m = 0, packing_fraction = 0;
  std::vector<double> profile_m_per_s;  ///< mean u_x per bin (0 where a bin is empty)
};

class LayerFlow final : public grainflow::Observer {
 public:
  LayerFlow(const grainflow::ModelContext& context, const json& p)
      : name_(context.name),
        bins_(p.at("bins")),
        average_from_s_(p.at("average_from_s")),
        particle_density_kg_per_m3_(context.particle_density_kg_per_m3) {
    const grainflow::Geometry& g = *context.geometry;
    base_m_ = p.value("base_m", g.domain_min_m[2]);
    if (base_m_ < g.domain_min_m[2] || base_m_ >= g.domain_max_m[2])
      throw ParameterError("/base_m", fmt::format("expected a height inside the domain ({} to {} m), found {} m",
                                                  g.domain_min_m[2], g.domain_max_m[2], base_m_));
    base_area_m2_ = (g.domain_max_m[0] - g.domain_min_m[0]) * (g.domain_max_m[1] - g.domain_min_m[1]);
    profile_sum_.assign(std::size_t(bins_), 0.0);
  }

  std::vector<std::string> columns() const override {
    return {name_ + "_mean_velocity_m_per_s", name_ + "_thickness_m", name_ + "_packing_fraction"};
  }

  void start(const ObserverView&) override {}

  void row(const ObserverView& view, std::vector<double>& values) override {
    const LayerState s = measure(view);
    values.push_back(s.mean_velocity_m_per_s);
    values.push_back(s.thickness_m);
    values.push_back(s.packing_fraction);
    if (view.time_s + 1e-12 < average_from_s_) return;
    ++rows_;
    velocity_sum_ += s.mean_velocity_m_per_s;
    thickness_sum_ += s.thickness_m;
    packing_sum_ += s.packing_fraction;
    for (int k = 0; k < bins_; ++k) profile_sum_[std::size_t(k)] += s.profile_m_per_s[std::size_t(k)];
  }

  json summary(const ObserverView&) const override {
    const double rows = double(rows_);
    json profile = json::array();
    for (int k = 0; k < bins_; ++k)
      profile.push_back({{"height_over_thickness", (k + 0.5) / bins_},
                         {"velocity_m_per_s", rows_ ? profile_sum_[std::size_t(k)] / rows : 0.0}});
    return {{"base_m", base_m_},
            {"average_from_s", average_from_s_},
            {"rows_averaged", rows_},
            {"mean_velocity_m_per_s", rows_ ? velocity_sum_ / rows : 0.0},
            {"thickness_m", rows_ ? thickness_sum_ / rows : 0.0},
            {"packing_fraction", rows_ ? packing_sum_ / rows : 0.0},
            {"profile", profile}};
  }

  json save_state() const override {
    return {{"rows", rows_},
            {"velocity_sum", velocity_sum_},
            {"thickness_sum", thickness_sum_},
            {"packing_sum", packing_sum_},
            {"profile_sum", profile_sum_}};
  }
  void restore_state(const json& state) override {
    rows_ = state.at("rows");
    velocity_sum_ = state.at("velocity_sum");
    thickness_sum_ = state.at("thickness_sum");
    packing_sum_ = state.at("packing_sum");
    profile_sum_ = state.at("profile_sum").get<std::vector<double>>();
  }

 private:
  LayerState measure(const ObserverView& view) const {
    const grainflow::ParticleView& p = view.particles;
    LayerState s;
    s.profile_m_per_s.assign(std::size_t(bins_), 0.0);
    std::array<double, 3> sums = {double(p.count), 0, 0};  // particles, velocity, packing
    for (std::size_t i = 0; i < p.count; ++i) {
      sums[1] += p.velocity_m_per_s[0][i];
      sums[2] += p.bulk_density_kg_per_m3[i] / particle_density_kg_per_m3_;
    }
    view.ranks.sum(sums);
    if (sums[0] == 0) return s;
    // Equal masses: the mass-weighted mean is the particles' mean.
    s.mean_velocity_m_per_s = sums[1] / sums[0];
    s.packing_fraction = sums[2] / sums[0];
    s.thickness_m = view.total_mass_kg / (particle_density_kg_per_m3_ * s.packing_fraction * base_area_m2_);
    std::vector<double> count(std::size_t(bins_), 0.0);
    for (std::size_t i = 0; i < p.count; ++i) {
      const double height = (p.position_m[2][i] - base_m_) / s.thickness_m;
      const std::size_t k = std::size_t(std::clamp(int(height * bins_), 0, bins_ - 1));
      s.profile_m_per_s[k] += p.velocity_m_per_s[0][i];
      count[k] += 1;
    }
    view.ranks.sum(s.profile_m_per_s);
    view.ranks.sum(count);
    for (std::size_t k = 0; k < count.size(); ++k)
      if (count[k] > 0) s.profile_m_per_s[k] /= count[k];
    return s;
  }

  std::string name_;
  int bins_;
  double average_from_s_, particle_density_kg_per_m3_, base_m_ = 0, base_area_m2_ = 0;
  std::uint64_t rows_ = 0;
  double velocity_sum_ = 0, thickness_sum_ = 0, packing_sum_ = 0;
  std::vector<double> profile_sum_;
};

}  // namespace

GRAINFLOW_PLUGIN(LayerFlow, "layer_flow", "1.0.0",
                 "A layer flowing along x over a flat base (a chute): depth-averaged velocity, thickness, packing, "
                 "the velocity profile",
                 kSchema)
