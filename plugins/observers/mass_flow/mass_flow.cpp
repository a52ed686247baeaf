// Observer "mass_flow": the mass of grains through a named patch of the geometry (a gate, an
// outlet, or an "open" patch placed only to measure) and its rate over a window, as a load
// cell would report it.
//
// A particle counts when its straight path over a step crosses the patch: plus its mass
// when it crosses along `positive_direction` (by default gravity's: downward flow positive),
// minus when it crosses back.

#include "flow_rate.hpp"

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <optional>

namespace {

using grainflow::ObserverView;
using grainflow::ParameterError;
using Eigen::Vector3d;
using nlohmann::json;

const char* const kSchema = R"json({
  "type": "object",
  "required": ["patch"],
  "properties": {
    "patch": {"type": "string", "description": "The patch of the geometry the mass flows through."},
    "positive_direction": {"type": "array", "unit": "1", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
      "description": "Crossing along this direction counts positive (not parallel to the patch).",
      "absent": "gravity's direction"},
    "rate_window_s": {"type": "number", "unit": "s", "default": 0.01, "exclusiveMinimum": 0,
      "description": "The rate is the mass through over this last window (the paper's load cell: 10 ms)."},
    "mean_rate_window_s": {"type": "array", "unit": "s", "minItems": 2, "maxItems": 2,
      "items": {"type": "number", "minimum": 0}, "default": [0.05, 0.33],
      "description": "summary.json's mean rate is taken over this window of time."}
  }
})json";

class MassFlow final : public grainflow::Observer {
 public:
  MassFlow(const grainflow::ModelContext& context, const json& p)
      : name_(context.name), geometry_(*context.geometry), window_(p.at("rate_window_s").get<double>()) {
    const std::string patch = p.at("patch");
    patch_ = geometry_.find(patch);
    if (patch_ < 0)
      throw ParameterError("/patch", fmt::format("expected the name of a patch of the geometry ({}), found \"{}\"",
                                                 geometry_.names(), patch));
    Vector3d direction = context.gravity_m_per_s2;
    if (p.contains("positive_direction"))
      direction = Vector3d(p["positive_direction"][0], p["positive_direction"][1], p["positive_direction"][2]);
    const double along = direction.dot(geometry_.patches[std::size_t(patch_)].normal);
    if (!(std::abs(along) > 1e-9 * direction.norm()))
      throw ParameterError(p.contains("positive_direction") ? "/positive_direction" : "/patch",
                           fmt::format("expected a positive direction that crosses the patch \"{}\", found one along "
                                       "it (or none: no gravity)",
                                       patch));
    along_normal_ = along > 0;
    mean_from_s_ = p.at("mean_rate_window_s")[0];
    mean_to_s_ = p.at("mean_rate_window_s")[1];
  }

  std::vector<std::string> columns() const override {
    return {name_ + "_mass_kg", name_ + "_rate_kg_per_s"};
  }

  void start(const ObserverView& view) override { window_.start(view.time_s); }

  void after_step(const ObserverView& view) override {
    const grainflow::Patch& patch = geometry_.patches[std::size_t(patch_)];
    const grainflow::ParticleView& v = view.particles;
    long long net = 0;
#pragma omp parallel for schedule(static) reduction(+ : net)
    for (std::size_t i = 0; i < v.count; ++i) {
      const Vector3d before(v.previous_position_m[0][i], v.previous_position_m[1][i], v.previous_position_m[2][i]);
      const Vector3d after = v.position(i);
      if (!patch.crossed_by(before, after)) continue;
      const bool forward = patch.signed_distance_m(after) > 0;  // moved to the side the normal points to
      net += forward == along_normal_ ? 1 : -1;
    }
    crossings_ += static_cast<long long>(view.ranks.sum_of(double(net)));
    m0_ = view.particle_mass_kg;
    const double t = view.time_s;
    if (!mass_at_mean_from_ && t >= mean_from_s_) mass_at_mean_from_ = mass_kg();
    if (!mass_at_mean_to_ && t >= mean_to_s_) mass_at_mean_to_ = mass_kg();
  }

  void row(const ObserverView& view, std::vector<double>& values) override {
    values.push_back(mass_kg());
    values.push_back(window_.add(view.time_s, mass_kg()));
  }

  json summary(const ObserverView&) const override {
    return {{"patch", geometry_.patches[std::size_t(patch_)].name},
            {"mass_kg", mass_kg()},
            {"particles", crossings_},
            {"peak_rate_kg_per_s", window_.peak_kg_per_s()},
            {"peak_rate_time_s", window_.peak_time_s()},
            {"mean_rate_kg_per_s",
             {{"from_s", mean_from_s_},
              {"to_s", mean_to_s_},
              {"value", mass_at_mean_from_ && mass_at_mean_to_
                            ? json((*mass_at_mean_to_ - *mass_at_mean_from_) / (mean_to_s_ - mean_from_s_))
                            : json()}}}};
  }

  json save_state() const override {
    json s = window_.state();
    s["crossings"] = crossings_;
    if (mass_at_mean_from_) s["mass_at_mean_from"] = *mass_at_mean_from_;
    if (mass_at_mean_to_) s["mass_at_mean_to"] = *mass_at_mean_to_;
    return s;
  }
  void restore_state(const json& s) override {
    window_.restore(s);
    crossings_ = s.at("crossings");
    if (s.contains("mass_at_mean_from")) mass_at_mean_from_ = s["mass_at_mean_from"].get<double>();
    if (s.contains("mass_at_mean_to")) mass_at_mean_to_ = s["mass_at_mean_to"].get<double>();
  }

 private:
  double mass_kg() const { return m0_ * double(crossings_); }

  std::string name_;
  const grainflow::Geometry& geometry_;
  int patch_ = -1;
  bool along_normal_ = true;  ///< crossing to the normal's side counts positive
  grainflow::FlowRateWindow window_;
  long long crossings_ = 0;
  double m0_ = 0, mean_from_s_ = 0, mean_to_s_ = 0;
  std::optional<double> mass_at_mean_from_, mass_at_mean_to_;
};

}  // namespace

GRAINFLOW_PLUGIN(MassFlow, "mass_flow", "1.0.0",
                 "Mass of grains through a named patch and its rate over a window (a load cell)", kSchema)
