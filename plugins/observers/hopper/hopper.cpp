// Observer "hopper": the measurements of the paper's hopper and bin (sections 5.1-5.2):
// the mass discharged through the outlet, the flow rate Q as the load cell sees it, the
// masses in the hopper and the bin, the grain velocity at the outlet's centre (Fig. 7), the
// free surface's angle in the hopper (Fig. 5), the width of the falling stream, in air the
// interaction term S_pz over the gravity term, the flow pattern (the share of the hopper's
// grains at rest, and how fast its sides move against its middle), the piles' history (the
// bin's flank angle and top, the stress ratios of bin and hopper), and at the end the angles
// of repose, the stress ratio in the quasi-static zones and the speeds left in the interior.
//
// "Vertical" is against gravity (the case's gravity_m_per_s2, any direction); "horizontal"
// is profile_axis, along which the free surface's profile and the stream's width are
// taken. The outlet is a flat patch of the geometry (the slit) perpendicular to gravity.

#include "flow_rate.hpp"
#include "frame.hpp"
#include "json_number.hpp"
#include "surface.hpp"

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

namespace {

using grainflow::ObserverView;
using grainflow::ParameterError;
using grainflow::SurfaceProfile;
using grainflow::component;
using grainflow::surface_height;
using Eigen::Vector3d;
using nlohmann::json;

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "outlet_patch": {"type": "string", "default": "slit",
      "description": "The patch of the geometry that is the outlet (flat, perpendicular to gravity): the mass that crosses it is discharged."},
    "profile_axis": {"type": "array", "unit": "1", "minItems": 3, "maxItems": 3, "items": {"type": "number"}, "default": [1, 0, 0],
      "description": "Horizontal direction (perpendicular to gravity) along which the free surfaces' profiles and the stream's width are taken."},
    "flow_rate_window_s": {"type": "number", "unit": "s", "default": 0.01, "exclusiveMinimum": 0,
      "description": "Q is the mass through the outlet over this window (the load cell's 10 ms sampling)."},
    "probe_cell_m": {"type": "number", "unit": "m", "default": 1.25e-3, "exclusiveMinimum": 0,
      "description": "The outlet-centre velocity is sampled at the centre of a cell of this size just above the outlet (Fig. 7)."},
    "surface_column_width_m": {"type": "number", "unit": "m", "default": 2.5e-3, "exclusiveMinimum": 0,
      "description": "Width of the columns whose tops trace a free surface."},
    "quasi_static_speed_m_per_s": {"type": "number", "unit": "m/s", "default": 1.0e-3, "exclusiveMinimum": 0,
      "description": "Hopper particles slower than this are at rest: the quasi-static zones of the stress ratio (beside the outlet), and the flow pattern's still fraction."},
    "settled_speed_m_per_s": {"type": "number", "unit": "m/s", "default": 4.0e-4, "exclusiveMinimum": 0,
      "description": "Section 5.1: speeds away from free surfaces at the end below 400 um/s."},
    "stress_ratio_time_s": {"type": "number", "unit": "s", "default": 0.2, "minimum": 0,
      "description": "When the quasi-static stress ratio is taken (also at the end)."},
    "discharged_fraction_time_s": {"type": "number", "unit": "s", "default": 0.4, "minimum": 0,
      "description": "When the discharged fraction is taken (section 5.1: more than half by 0.4 s)."},
    "mean_flow_rate_window_s": {"type": "array", "unit": "s", "minItems": 2, "maxItems": 2,
      "items": {"type": "number", "minimum": 0}, "default": [0.05, 0.33],
      "description": "The mean Q and the stream widths are taken over this window (section 5.1: Q nearly constant over 0.05-0.33 s)."},
    "stream_depths_below_outlet_m": {"type": "array", "unit": "m", "default": [0.02, 0.05, 0.08],
      "items": {"type": "number", "exclusiveMinimum": 0},
      "description": "Depths below the outlet where the width of the falling stream is measured (section 5.2)."},
    "stream_packing_threshold": {"type": "number", "unit": "1", "default": 0.05, "exclusiveMinimum": 0,
      "description": "The stream is where the sampled packing fraction exceeds this."},
    "stream_min_fall_speed_m_per_s": {"type": "number", "unit": "m/s", "default": 0.1, "minimum": 0,
      "description": "... and the grains fall faster than this, so that the pile growing in the bin does not count as stream."},
    "interaction_region_m": {"type": "array", "unit": "m", "minItems": 2, "maxItems": 2,
      "items": {"type": "number"}, "default": [0.02, 0.08],
      "description": "Range along profile_axis of the interaction term S_pz over the gravity term (section 5.2: x from 20 to 80 mm)."},
    "interaction_height_above_outlet_m": {"type": "number", "unit": "m", "default": 0.02,
      "description": "Height above the outlet of that layer of air cells (section 5.2: 20 mm)."},
    "interaction_time_s": {"type": "number", "unit": "s", "default": 0.2, "minimum": 0,
      "description": "When the interaction term is reported in summary.json (section 5.2: 0.2 s), with the grains' and the air's vertical velocity in its layer and their slip."},
    "bin_pressure_times_s": {"type": "array", "unit": "s", "default": [0.17, 0.2], "items": {"type": "number", "minimum": 0},
      "description": "In air: when the bin's pressure is taken (the median gauge pressure of the air cells below the outlet plane: the air a sealed bin lets out only through the slit and the hopper's bed)."},
    "vacuum_reference": {"type": "string", "default": "",
      "description": "Output folder of the vacuum run from the same settled bed, relative to the case file: summary.json then gives peak Q vacuum over this run's."}
  }
})json";

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using grainflow::number_or_null;

double previous_component(const grainflow::ParticleView& v, std::size_t i, const Vector3d& e) {
  return e[0] * v.previous_position_m[0][i] + e[1] * v.previous_position_m[1][i] + e[2] * v.previous_position_m[2][i];
}
double speed_squared(const grainflow::ParticleView& v, std::size_t i) {
  double s2 = 0;
  for (int a = 0; a < 3; ++a) s2 += std::pow(v.velocity_m_per_s[a][i], 2);
  return s2;
}
/// e . sigma e, the normal stress along e.
double normal_stress(const grainflow::ParticleView& v, std::size_t i, const Vector3d& e) {
  const Eigen::Matrix3d s = v.stress(i);
  double sum = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) sum += e[a] * s(a, b) * e[b];
  return sum;
}

class Hopper final : public grainflow::Observer {
 public:
  Hopper(const grainflow::ModelContext& context, const json& p)
      : rho_p_(context.particle_density_kg_per_m3),
        h0_(context.initial_spacing_m),
        air_(context.with_air),
        flow_(p.at("flow_rate_window_s").get<double>()) {
    const grainflow::Geometry& geometry = *context.geometry;
    const grainflow::VerticalFrame frame(context.gravity_m_per_s2, p.at("profile_axis"), "/profile_axis");
    gravity_m_per_s2_ = context.gravity_m_per_s2.norm();
    up_ = frame.up;
    across_ = frame.across;
    depth_ = frame.depth;
    const std::string outlet = p.at("outlet_patch");
    const int k = geometry.find(outlet);
    if (k < 0) throw ParameterError("/outlet_patch", fmt::format("expected the name of a patch of the geometry, found \"{}\"", outlet));
    const grainflow::Patch& patch = geometry.patches[std::size_t(k)];
    if (std::abs(std::abs(patch.normal.dot(up_)) - 1) > 1e-9)
      throw ParameterError("/outlet_patch", fmt::format("expected a patch perpendicular to gravity (the outlet plane), "
                                                        "found \"{}\" with normal [{:.3g}, {:.3g}, {:.3g}]",
                                                        outlet, patch.normal[0], patch.normal[1], patch.normal[2]));
    plane_ = patch.vertices_m[0].dot(up_);
    outlet_across_ = {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    outlet_depth_ = outlet_across_;
    for (const Vector3d& v : patch.vertices_m) {
      extend(outlet_across_, v.dot(across_));
      extend(outlet_depth_, v.dot(depth_));
    }
    domain_across_ = grainflow::domain_range(geometry, across_);
    domain_up_ = grainflow::domain_range(geometry, up_);
    probe_cell_m_ = p.at("probe_cell_m");
    quasi_static_speed_ = p.at("quasi_static_speed_m_per_s");
    column_width_m_ = p.at("surface_column_width_m");
    settled_speed_ = p.at("settled_speed_m_per_s");
    stress_ratio_time_s_ = p.at("stress_ratio_time_s");
    fraction_time_s_ = p.at("discharged_fraction_time_s");
    mean_from_s_ = p.at("mean_flow_rate_window_s")[0];
    mean_to_s_ = p.at("mean_flow_rate_window_s")[1];
    stream_depths_m_ = p.at("stream_depths_below_outlet_m").get<std::vector<double>>();
    stream_width_sums_m_.assign(stream_depths_m_.size(), 0.0);
    stream_threshold_ = p.at("stream_packing_threshold");
    stream_min_fall_speed_m_per_s_ = p.at("stream_min_fall_speed_m_per_s");
    interaction_from_m_ = p.at("interaction_region_m")[0];
    interaction_to_m_ = p.at("interaction_region_m")[1];
    interaction_height_m_ = p.at("interaction_height_above_outlet_m");
    interaction_time_s_ = p.at("interaction_time_s");
    for (double t : p.at("bin_pressure_times_s")) bin_pressures_.push_back({t, std::nullopt});
    if (const std::string reference = p.at("vacuum_reference"); !reference.empty())
      vacuum_reference_ = (std::filesystem::path(context.case_directory) / reference).lexically_normal().string();
    // The air's cells are axis-aligned: the layer of S_pz needs gravity along an axis.
    for (int a = 0; a < 3; ++a) {
      if (up_[a] == 1) air_up_axis_ = a;
      if (across_[a] == 1) air_across_axis_ = a;
    }
    if (air_ && (air_up_axis_ < 0 || air_across_axis_ < 0))
      context.log_warning("hopper: S_pz over the gravity term is taken on the air's cells, which needs gravity along "
                          "-x, -y or -z and profile_axis along +x, +y or +z; its column holds NaN");
  }

  std::vector<std::string> columns() const override {
    std::vector<std::string> names = {"discharged_mass_kg", "flow_rate_kg_per_s", "mass_hopper_kg", "mass_bin_kg",
                                      "outlet_centre_velocity_z_m_per_s", "hopper_surface_angle_deg",
                                      "hopper_still_fraction", "hopper_outer_over_middle_speed",
                                      "bin_surface_angle_deg", "bin_top_m", "bin_stress_ratio", "hopper_stress_ratio"};
    if (air_) names.emplace_back("interaction_over_gravity");
    return names;
  }

  void start(const ObserverView& view) override {
    initial_hopper_mass_kg_ = mass_above(view);
    flow_.start(view.time_s);
  }

  void after_step(const ObserverView& view) override {
    // Mass crossing the outlet plane inside the outlet, downward positive.
    const grainflow::ParticleView& v = view.particles;
    long long net = 0;
#pragma omp parallel for schedule(static) reduction(+ : net)
    for (std::size_t i = 0; i < v.count; ++i) {
      const double before = previous_component(v, i, up_) - plane_, after = component(v, i, up_) - plane_;
      if ((before > 0) == (after > 0)) continue;
      // Where the step crossed the plane: inside the outlet, it counts.
      const double t = before / (before - after);
      const double a0 = previous_component(v, i, across_), d0 = previous_component(v, i, depth_);
      const double a = a0 + t * (component(v, i, across_) - a0);
      const double d = d0 + t * (component(v, i, depth_) - d0);
      if (a < outlet_across_[0] || a > outlet_across_[1] || d < outlet_depth_[0] || d > outlet_depth_[1]) continue;
      net += before > 0 ? 1 : -1;
    }
    crossings_ += static_cast<long long>(view.ranks.sum_of(double(net)));
    m0_ = view.particle_mass_kg;
    const double t = view.time_s;
    if (!discharged_at_fraction_time_ && t >= fraction_time_s_) discharged_at_fraction_time_ = discharged_mass_kg();
    if (!discharged_at_mean_from_ && t >= mean_from_s_) discharged_at_mean_from_ = discharged_mass_kg();
    if (!discharged_at_mean_to_ && t >= mean_to_s_) discharged_at_mean_to_ = discharged_mass_kg();
    if (stress_ratio_at_time_.is_null() && t >= stress_ratio_time_s_) {
      stress_ratio_at_time_ = stress_ratio(view);
      stress_ratio_at_time_["time_s"] = t;
    }
  }

  void row(const ObserverView& view, std::vector<double>& values) override {
    const double t = view.time_s, discharged = discharged_mass_kg();
    if (t >= mean_from_s_ && t <= mean_to_s_) measure_stream(view);
    // Q over the last window, as the paper's load cell (10 ms sampling).
    const double flow = flow_.add(t, discharged);
    const double above = mass_above(view);
    // Fig. 7: the vertical grain velocity in the air cell just above the outlet's centre.
    const Vector3d probe = point(0.5 * (outlet_across_[0] + outlet_across_[1]),
                                 0.5 * (outlet_depth_[0] + outlet_depth_[1]), plane_ + 0.5 * probe_cell_m_);
    const auto s = view.sample(probe);
    const double probe_velocity = s.weight > 0 ? s.velocity_m_per_s.dot(up_) : 0.0;
    const FlowPattern pattern = flow_pattern(view);
    if (t >= mean_from_s_ && t <= mean_to_s_) pattern_sums_.add(pattern);
    for (double value : {discharged, flow, above, view.total_mass_kg - above, probe_velocity,
                         flank_angles(surface(view, true), outlet_centre()).mean_deg(), pattern.still_fraction,
                         pattern.outer_over_middle_speed})
      values.push_back(value);
    const SurfaceProfile bin = surface(view, false);
    const auto [bin_ratio, hopper_ratio] = stress_ratios(view);
    values.push_back(flank_angles(bin, outlet_centre()).mean_deg());
    values.push_back(bin.top_m.empty() ? kNaN : *std::max_element(bin.top_m.begin(), bin.top_m.end()));
    values.push_back(bin_ratio);
    values.push_back(hopper_ratio);
    if (air_) {
      const OutletLayer layer = outlet_layer(view);
      if (!layer_at_time_ && t >= interaction_time_s_) layer_at_time_ = layer;
      for (BinPressure& b : bin_pressures_)
        if (!b.pressure_Pa && t >= b.time_s) b.pressure_Pa = bin_pressure_Pa(*view.air);
      values.push_back(layer.interaction_over_gravity);
    }
  }

  json summary(const ObserverView& view) const override {
    const auto bin = flank_angles(surface(view, false), outlet_centre());
    const auto hopper = flank_angles(surface(view, true), outlet_centre());
    const double above = mass_above(view);
    json s;
    s["angle_of_repose_bin_deg"] = {{"mean", number_or_null(bin.mean_deg())},
                                    {"left", number_or_null(bin.left_deg)},
                                    {"right", number_or_null(bin.right_deg)}};
    s["angle_of_repose_hopper_deg"] = {{"mean", number_or_null(hopper.mean_deg())},
                                       {"left", number_or_null(hopper.left_deg)},
                                       {"right", number_or_null(hopper.right_deg)}};
    s["initial_hopper_mass_kg"] = initial_hopper_mass_kg_;
    s["discharged_mass_kg"] = discharged_mass_kg();
    s["discharged_fraction"] = initial_hopper_mass_kg_ > 0 ? discharged_mass_kg() / initial_hopper_mass_kg_ : 0.0;
    s["discharged_fraction_at"] = {
        {"time_s", fraction_time_s_},
        {"fraction", discharged_at_fraction_time_ && initial_hopper_mass_kg_ > 0
                         ? json(*discharged_at_fraction_time_ / initial_hopper_mass_kg_)
                         : json()}};
    s["peak_flow_rate_kg_per_s"] = flow_.peak_kg_per_s();
    s["peak_flow_rate_time_s"] = flow_.peak_time_s();
    s["mean_flow_rate_kg_per_s"] = {
        {"from_s", mean_from_s_},
        {"to_s", mean_to_s_},
        {"value", discharged_at_mean_from_ && discharged_at_mean_to_
                      ? json((*discharged_at_mean_to_ - *discharged_at_mean_from_) / (mean_to_s_ - mean_from_s_))
                      : json()}};
    s["stress_ratio_quasi_static"] = {{"at_time", stress_ratio_at_time_}, {"at_end", stress_ratio(view)}};
    json widths = json::array();
    for (std::size_t d = 0; d < stream_depths_m_.size(); ++d)
      widths.push_back({{"depth_below_outlet_m", stream_depths_m_[d]},
                        {"width_m", stream_samples_ > 0 ? json(stream_width_sums_m_[d] / stream_samples_) : json()}});
    s["stream_width"] = {{"from_s", mean_from_s_}, {"to_s", mean_to_s_}, {"samples", stream_samples_}, {"at", widths}};
    s["flow_pattern"] = {{"from_s", mean_from_s_}, {"to_s", mean_to_s_}, {"samples", pattern_sums_.still_samples},
                         {"still_fraction", pattern_sums_.mean_still()},
                         {"outer_over_middle_speed", pattern_sums_.mean_ratio()}};
    if (layer_at_time_) {
      const OutletLayer& l = *layer_at_time_;
      const double slip = l.air_velocity_up_m_per_s - l.grain_velocity_up_m_per_s;
      s["interaction_over_gravity"] = {
          {"time_s", interaction_time_s_},
          {"value", number_or_null(l.interaction_over_gravity)},
          {"grain_velocity_up_m_per_s", number_or_null(l.grain_velocity_up_m_per_s)},
          {"air_velocity_up_m_per_s", number_or_null(l.air_velocity_up_m_per_s)},
          {"slip_m_per_s", number_or_null(slip)},
          {"value_over_slip_s_per_m", number_or_null(slip != 0 ? l.interaction_over_gravity / slip : kNaN)}};
    }
    if (air_) {
      json bin = json::array();
      for (const BinPressure& b : bin_pressures_)
        bin.push_back({{"time_s", b.time_s}, {"median_gauge_pressure_Pa", b.pressure_Pa ? json(*b.pressure_Pa) : json()}});
      s["bin_pressure"] = bin;
    }
    if (!vacuum_reference_.empty()) s["vacuum_reference"] = vacuum_comparison();
    s["interior_speed_at_end"] = interior_speed(view);
    // Grains leave the hopper through the outlet and nowhere else: the bin gains exactly what
    // crossed the outlet plane inside the outlet.
    s["mass_conservation"] = {{"hopper_loss_kg", initial_hopper_mass_kg_ - above},
                              {"discharged_kg", discharged_mass_kg()},
                              {"total_kg", view.total_mass_kg}};
    return s;
  }

  json save_state() const override {
    json s = {{"crossings", crossings_},
              {"stream_width_sums_m", stream_width_sums_m_},
              {"stream_samples", stream_samples_},
              {"initial_hopper_mass_kg", initial_hopper_mass_kg_},
              {"stress_ratio_at_time", stress_ratio_at_time_},
              {"flow_pattern_sums", pattern_sums_.state()}};
    s.update(flow_.state());
    if (discharged_at_fraction_time_) s["discharged_at_fraction_time"] = *discharged_at_fraction_time_;
    if (discharged_at_mean_from_) s["discharged_at_mean_from"] = *discharged_at_mean_from_;
    if (discharged_at_mean_to_) s["discharged_at_mean_to"] = *discharged_at_mean_to_;
    if (layer_at_time_)
      s["outlet_layer_at_time"] = {layer_at_time_->interaction_over_gravity, layer_at_time_->grain_velocity_up_m_per_s,
                                   layer_at_time_->air_velocity_up_m_per_s};
    json bin = json::array();
    for (const BinPressure& b : bin_pressures_) bin.push_back(b.pressure_Pa ? json(*b.pressure_Pa) : json());
    s["bin_pressures_Pa"] = bin;
    return s;
  }

  void restore_state(const json& s) override {
    crossings_ = s.at("crossings");
    stream_width_sums_m_ = s.value("stream_width_sums_m", std::vector<double>(stream_depths_m_.size(), 0.0));
    stream_samples_ = s.value("stream_samples", 0);
    initial_hopper_mass_kg_ = s.at("initial_hopper_mass_kg");
    flow_.restore(s);
    stress_ratio_at_time_ = s.at("stress_ratio_at_time");
    if (s.contains("flow_pattern_sums")) pattern_sums_.restore(s["flow_pattern_sums"]);
    if (s.contains("discharged_at_fraction_time")) discharged_at_fraction_time_ = s["discharged_at_fraction_time"].get<double>();
    if (s.contains("discharged_at_mean_from")) discharged_at_mean_from_ = s["discharged_at_mean_from"].get<double>();
    if (s.contains("discharged_at_mean_to")) discharged_at_mean_to_ = s["discharged_at_mean_to"].get<double>();
    if (s.contains("outlet_layer_at_time")) {
      const json& l = s["outlet_layer_at_time"];
      layer_at_time_ = OutletLayer{l.at(0), l.at(1), l.at(2)};
    } else if (s.contains("interaction_at_time")) {  // a checkpoint of before the layer's velocities
      layer_at_time_ = OutletLayer{s["interaction_at_time"].get<double>(), kNaN, kNaN};
    }
    if (s.contains("bin_pressures_Pa"))
      for (std::size_t b = 0; b < bin_pressures_.size() && b < s["bin_pressures_Pa"].size(); ++b)
        if (s["bin_pressures_Pa"][b].is_number()) bin_pressures_[b].pressure_Pa = s["bin_pressures_Pa"][b].get<double>();
  }

 private:
  /// The flow pattern of one instant (section 5.1: mass flow or funnel flow). Of the grains
  /// above the outlet plane: the share slower than quasi_static_speed, and the median speed of
  /// those in the outer quarters of their extent along the profile axis over that of those in
  /// the middle half. In funnel flow a stagnant zone stays beside the outlet while a core
  /// drains above it (a share at rest, a ratio well below one); in mass flow every grain in
  /// the hopper moves. NaN where the hopper is empty (the ratio also where its middle is still).
  struct FlowPattern {
    double still_fraction, outer_over_middle_speed;
  };

  /// The means of FlowPattern over the rows of the mean flow rate's window.
  struct FlowPatternSums {
    double still = 0, ratio = 0;
    int still_samples = 0, ratio_samples = 0;
    void add(const FlowPattern& p) {
      if (std::isfinite(p.still_fraction)) still += p.still_fraction, ++still_samples;
      if (std::isfinite(p.outer_over_middle_speed)) ratio += p.outer_over_middle_speed, ++ratio_samples;
    }
    json mean_still() const { return still_samples > 0 ? json(still / still_samples) : json(); }
    json mean_ratio() const { return ratio_samples > 0 ? json(ratio / ratio_samples) : json(); }
    json state() const { return {still, ratio, still_samples, ratio_samples}; }
    void restore(const json& s) {
      still = s.at(0), ratio = s.at(1);
      still_samples = s.at(2), ratio_samples = s.at(3);
    }
  };

  /// The piles' stress ratios: the sum of the horizontal normal stress over the sum of the
  /// vertical one, over the bin's particles (below the outlet plane) and the hopper's (the
  /// paper's "roughly two thirds", section 5.1); NaN where no vertical stress is carried.
  std::pair<double, double> stress_ratios(const ObserverView& view) const {
    const grainflow::ParticleView& v = view.particles;
    std::array<double, 4> sums{};  // the bin's horizontal and vertical, then the hopper's
    for (std::size_t i = 0; i < v.count; ++i) {
      const std::size_t in = component(v, i, up_) < plane_ ? 0 : 2;
      sums[in] += normal_stress(v, i, across_);
      sums[in + 1] += normal_stress(v, i, up_);
    }
    view.ranks.sum(sums);
    return {sums[1] != 0 ? sums[0] / sums[1] : kNaN, sums[3] != 0 ? sums[2] / sums[3] : kNaN};
  }

  /// The median (of an even count, the mean of the two middle values); values is reordered.
  static double median(std::vector<double>& values) {
    const auto middle = values.begin() + std::ptrdiff_t(values.size() / 2);
    std::nth_element(values.begin(), middle, values.end());
    if (values.size() % 2 == 1) return *middle;
    return 0.5 * (*middle + *std::max_element(values.begin(), middle));
  }

  FlowPattern flow_pattern(const ObserverView& view) const {
    const grainflow::ParticleView& v = view.particles;
    // The extent's lower end is kept negated, so that one maximum over ranks gives both ends.
    std::array<double, 2> extent = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    std::array<double, 2> counts{};  // above the outlet plane, and of those still
    for (std::size_t i = 0; i < v.count; ++i) {
      if (component(v, i, up_) <= plane_) continue;
      extent[0] = std::max(extent[0], -component(v, i, across_));
      extent[1] = std::max(extent[1], component(v, i, across_));
      counts[0] += 1;
      counts[1] += speed_squared(v, i) < quasi_static_speed_ * quasi_static_speed_ ? 1 : 0;
    }
    view.ranks.sum(counts);
    if (counts[0] == 0) return {kNaN, kNaN};
    view.ranks.max(extent);
    const double lowest = -extent[0], quarter = 0.25 * (extent[1] - lowest);
    std::vector<double> outer, middle;
    for (std::size_t i = 0; i < v.count; ++i) {
      if (component(v, i, up_) <= plane_) continue;
      const double a = component(v, i, across_);
      (a < lowest + quarter || a > extent[1] - quarter ? outer : middle).push_back(std::sqrt(speed_squared(v, i)));
    }
    outer = view.ranks.gather(outer);
    middle = view.ranks.gather(middle);
    double ratio = kNaN;
    if (!outer.empty() && !middle.empty())
      if (const double m = median(middle); m > 0) ratio = median(outer) / m;
    return {counts[1] / counts[0], ratio};
  }

  static void extend(std::array<double, 2>& range, double v) {
    range[0] = std::min(range[0], v);
    range[1] = std::max(range[1], v);
  }
  Vector3d point(double across, double depth, double up) const { return across_ * across + depth_ * depth + up_ * up; }
  double outlet_centre() const { return 0.5 * (outlet_across_[0] + outlet_across_[1]); }
  double discharged_mass_kg() const { return m0_ * double(crossings_); }

  double mass_above(const ObserverView& view) const {
    double above = 0;
    for (std::size_t i = 0; i < view.particles.count; ++i) above += component(view.particles, i, up_) > plane_ ? 1 : 0;
    return view.particle_mass_kg * view.ranks.sum_of(above);
  }

  /// The free surface of the material in the hopper (above the outlet plane) or the bin.
  SurfaceProfile surface(const ObserverView& view, bool hopper) const {
    const grainflow::ParticleView& v = view.particles;
    std::vector<double> across(v.count), up(v.count);
    for (std::size_t i = 0; i < v.count; ++i) {
      across[i] = component(v, i, across_);
      up[i] = component(v, i, up_);
    }
    return grainflow::surface_profile(across, up, domain_across_[0], domain_across_[1],
                                      hopper ? plane_ : domain_up_[0], hopper ? domain_up_[1] : plane_,
                                      column_width_m_, view.ranks);
  }

  void measure_stream(const ObserverView& view) {
    // The width of the falling stream at each depth below the outlet: the length along the
    // profile axis, in the outlet's mid-plane, where the sampled packing fraction exceeds
    // the threshold and the grains fall (the pile in the bin, at rest, is not stream).
    const double step = 0.25e-3, depth = 0.5 * (outlet_depth_[0] + outlet_depth_[1]);
    std::vector<Vector3d> points;
    for (std::size_t d = 0; d < stream_depths_m_.size(); ++d)
      for (double a = domain_across_[0] + 0.5 * step; a < domain_across_[1]; a += step)
        points.push_back(point(a, depth, plane_ - stream_depths_m_[d]));
    const std::vector<grainflow::FieldSample> samples = view.samples(points);
    const std::size_t per_depth = samples.size() / std::max<std::size_t>(1, stream_depths_m_.size());
    for (std::size_t d = 0; d < stream_depths_m_.size(); ++d) {
      double width = 0;
      for (std::size_t k = d * per_depth; k < (d + 1) * per_depth; ++k) {
        const grainflow::FieldSample& s = samples[k];
        if (s.packing_fraction > stream_threshold_ && s.velocity_m_per_s.dot(up_) < -stream_min_fall_speed_m_per_s_)
          width += step;
      }
      stream_width_sums_m_[d] += width;
    }
    ++stream_samples_;
  }

  /// The air in the layer of S_pz (section 5.2): the layer of air cells interaction_height
  /// above the outlet plane, within interaction_region along the profile axis.
  struct OutletLayer {
    double interaction_over_gravity;   ///< S_pz over the gravity term rho_b g: the sum of one over the other's
    double grain_velocity_up_m_per_s;  ///< the grains' velocity up, sampled at the cells, weighted by their solid fraction
    double air_velocity_up_m_per_s;    ///< the air's (interstitial) velocity up, weighted the same
  };

  OutletLayer outlet_layer(const ObserverView& view) const {
    const grainflow::AirView& air = *view.air;
    OutletLayer layer{kNaN, kNaN, kNaN};
    if (air_up_axis_ < 0 || air_across_axis_ < 0) return layer;
    const grainflow::AirGrid g = air.solver->grid();
    const double dx = g.cell_size_m;
    const int up = air_up_axis_, across = air_across_axis_, other = 3 - up - across;
    const int k = int(std::floor((plane_ + interaction_height_m_ - g.origin_m[std::size_t(up)]) / dx));
    if (k < 0 || k >= g.cells[std::size_t(up)]) return layer;
    const auto drag = air.solver->drag_on_grains_N_per_m3();
    const auto air_velocity = air.solver->velocity_m_per_s();
    double force = 0, solid = 0, gas = 0;
    std::vector<Vector3d> centres;
    std::vector<double> phis;
    for (int j = 0; j < g.cells[std::size_t(other)]; ++j)
      for (int i = 0; i < g.cells[std::size_t(across)]; ++i) {
        const double x = g.origin_m[std::size_t(across)] + (i + 0.5) * dx;
        if (x < interaction_from_m_ || x > interaction_to_m_) continue;
        std::array<int, 3> cell{};
        cell[std::size_t(up)] = k;
        cell[std::size_t(across)] = i;
        cell[std::size_t(other)] = j;
        const std::size_t c = (std::size_t(cell[2]) * g.cells[1] + cell[1]) * g.cells[0] + cell[0];
        Vector3d centre;
        for (int a = 0; a < 3; ++a) centre[a] = g.origin_m[std::size_t(a)] + (cell[std::size_t(a)] + 0.5) * dx;
        const double phi = air.solid_fraction[c];
        force += drag[std::size_t(up)][c];
        solid += phi;
        centres.push_back(centre);
        phis.push_back(phi);
        gas += phi * air_velocity[std::size_t(up)][c];
      }
    const std::vector<grainflow::FieldSample> samples = view.samples(centres);
    double grains = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) grains += phis[k] * samples[k].velocity_m_per_s[up];
    if (solid > 0) layer = {force / (solid * rho_p_ * gravity_m_per_s2_), grains / solid, gas / solid};
    return layer;
  }

  /// The median gauge pressure of the air cells whose centres lie below the outlet plane.
  double bin_pressure_Pa(const grainflow::AirView& air) const {
    if (air_up_axis_ < 0) return kNaN;
    const grainflow::AirGrid g = air.solver->grid();
    const auto pressure = air.solver->pressure_Pa();
    const int up = air_up_axis_;
    std::vector<double> below;
    for (int z = 0; z < g.cells[2]; ++z)
      for (int y = 0; y < g.cells[1]; ++y)
        for (int x = 0; x < g.cells[0]; ++x) {
          const std::array<int, 3> cell = {x, y, z};
          if (g.origin_m[std::size_t(up)] + (cell[std::size_t(up)] + 0.5) * g.cell_size_m >= plane_) continue;
          below.push_back(pressure[(std::size_t(z) * g.cells[1] + y) * g.cells[0] + x]);
        }
    return below.empty() ? kNaN : median(below);
  }

  json stress_ratio(const ObserverView& view) const {
    // Quasi-static zones: hopper particles beside the outlet (more than 5 mm from its edges),
    // slower than quasi_static_speed, at least two lattice spacings above the bottom and
    // below the free surface of their column. Ratio of the sums of the horizontal and the
    // vertical normal stress; the same over every particle, hopper and bin (the paper's
    // "roughly two thirds" is said of the whole field of Fig. 9, section 5.1).
    const grainflow::ParticleView& v = view.particles;
    const auto profile = surface(view, true);
    // The quasi-static zones' horizontal and vertical sums and their particles, the field's two.
    std::array<double, 5> sums{};
    for (std::size_t i = 0; i < v.count; ++i) {
      const double horizontal = normal_stress(v, i, across_), vertical = normal_stress(v, i, up_);
      const double x = component(v, i, across_), z = component(v, i, up_);
      sums[3] += horizontal;
      sums[4] += vertical;
      if (z < plane_ + 2 * h0_ || (x > outlet_across_[0] - 0.005 && x < outlet_across_[1] + 0.005)) continue;
      if (speed_squared(v, i) >= quasi_static_speed_ * quasi_static_speed_) continue;
      if (z > surface_height(profile, x, column_width_m_) - 2 * h0_) continue;
      sums[0] += horizontal;
      sums[1] += vertical;
      sums[2] += 1;
    }
    view.ranks.sum(sums);
    const auto [sxx, szz, count, field_xx, field_zz] = sums;
    return {{"horizontal_over_vertical", count > 0 && szz != 0 ? json(sxx / szz) : json()},
            {"particles", std::size_t(count)},
            {"whole_field_horizontal_over_vertical", field_zz != 0 ? json(field_xx / field_zz) : json()}};
  }

  json interior_speed(const ObserverView& view) const {
    // Speeds away from free surfaces (section 5.1: below 400 um/s at t = 1 s "except on the
    // free surfaces and in the small flows from the hopper outlet"): particles at packing
    // above 0.5 and at least three lattice spacings below the surface of their column.
    const grainflow::ParticleView& v = view.particles;
    const auto hopper = surface(view, true), bin = surface(view, false);
    double max_speed = 0;
    std::array<double, 2> counts{};  // the interior's particles, and of those faster than settled_speed
    for (std::size_t i = 0; i < v.count; ++i) {
      if (v.bulk_density_kg_per_m3[i] < 0.5 * rho_p_) continue;
      const double x = component(v, i, across_), z = component(v, i, up_);
      if (z > surface_height(z > plane_ ? hopper : bin, x, column_width_m_) - 3 * h0_) continue;
      const double speed2 = speed_squared(v, i);
      max_speed = std::max(max_speed, std::sqrt(speed2));
      counts[1] += speed2 > settled_speed_ * settled_speed_ ? 1 : 0;
      counts[0] += 1;
    }
    view.ranks.max(std::span<double>(&max_speed, 1));
    view.ranks.sum(counts);
    return {{"max_m_per_s", max_speed},
            {"particles", std::size_t(counts[0])},
            {"faster_than_settled_speed", std::size_t(counts[1])},
            {"settled_speed_m_per_s", settled_speed_}};
  }

  /// The vacuum run from the same settled bed: its peak flow rate over this one's. A missing
  /// or unreadable file is reported in the summary, not thrown: the run's own results stand
  /// without the comparison.
  json vacuum_comparison() const {
    std::ifstream file(std::filesystem::path(vacuum_reference_) / "summary.json");
    const json vacuum = file ? json::parse(file, nullptr, /*allow_exceptions=*/false) : json();
    if (!vacuum.is_object() || !vacuum.contains("hopper"))
      return {{"folder", vacuum_reference_}, {"error", "no hopper summary.json there"}};
    const double peak = vacuum["hopper"]["peak_flow_rate_kg_per_s"];
    return {{"folder", vacuum_reference_},
            {"peak_flow_rate_kg_per_s", peak},
            {"peak_flow_rate_time_s", vacuum["hopper"]["peak_flow_rate_time_s"]},
            {"peak_flow_rate_vacuum_over_this", flow_.peak_kg_per_s() > 0 ? json(peak / flow_.peak_kg_per_s()) : json()}};
  }

  double rho_p_, h0_, gravity_m_per_s2_ = 0, m0_ = 0;
  bool air_ = false;
  Vector3d up_, across_, depth_;
  double plane_ = 0;
  std::array<double, 2> outlet_across_{}, outlet_depth_{}, domain_across_{}, domain_up_{};
  int air_up_axis_ = -1, air_across_axis_ = -1;
  double probe_cell_m_, quasi_static_speed_, column_width_m_, settled_speed_;
  double stress_ratio_time_s_, fraction_time_s_, mean_from_s_, mean_to_s_;
  long long crossings_ = 0;  ///< net particles through the outlet, downward positive
  double initial_hopper_mass_kg_ = 0;
  grainflow::FlowRateWindow flow_;
  std::optional<double> discharged_at_fraction_time_, discharged_at_mean_from_, discharged_at_mean_to_;
  json stress_ratio_at_time_;
  std::vector<double> stream_depths_m_, stream_width_sums_m_;
  double stream_threshold_ = 0.05, stream_min_fall_speed_m_per_s_ = 0;
  int stream_samples_ = 0;
  double interaction_from_m_, interaction_to_m_, interaction_height_m_, interaction_time_s_;
  std::optional<OutletLayer> layer_at_time_;
  struct BinPressure {
    double time_s;
    std::optional<double> pressure_Pa;
  };
  std::vector<BinPressure> bin_pressures_;
  FlowPatternSums pattern_sums_;
  std::string vacuum_reference_;
};

}  // namespace

GRAINFLOW_PLUGIN(Hopper, "hopper", "1.0.0",
                 "The hopper's measurements (sections 5.1-5.2): discharge, Q, piles' angles, stress ratio, stream, S_pz",
                 kSchema)
