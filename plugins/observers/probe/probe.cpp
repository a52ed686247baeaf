// Observer "probe": the particle fields at fixed points or along a line (packing fraction,
// velocity, stress), by SPH interpolation over the particles and the wall ghosts (Eq 15),
// at every row of series.csv.

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

namespace {

using grainflow::ObserverView;
using grainflow::ParameterError;
using Eigen::Vector3d;
using nlohmann::json;

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "points_m": {"type": "array", "unit": "m", "default": [],
      "items": {"type": "array", "minItems": 3, "maxItems": 3, "items": {"type": "number"}},
      "description": "Points to sample, each [x, y, z]."},
    "line": {"type": "object", "description": "Points evenly spaced along a segment, after points_m.", "properties": {
      "from_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"}, "default": [0, 0, 0],
        "description": "First point of the line."},
      "to_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"}, "default": [0, 0, 0],
        "description": "Last point of the line."},
      "points": {"type": "integer", "unit": "1", "default": 0, "minimum": 0, "maximum": 10000,
        "description": "Points along it, both ends included; 0: no line."}
    }},
    "fields": {"type": "array", "default": ["packing_fraction", "velocity", "stress"],
      "items": {"type": "string", "enum": ["packing_fraction", "velocity", "stress"]},
      "description": "What each point reports: packing_fraction (1 column), velocity (x, y, z, m/s), stress (xx yy zz xy yz zx, Pa)."}
  }
})json";

class Probe final : public grainflow::Observer {
 public:
  Probe(const grainflow::ModelContext& context, const json& p) : name_(context.name) {
    for (const auto& q : p.at("points_m")) points_.emplace_back(q[0], q[1], q[2]);
    const json& line = p.at("line");
    const int n = line.at("points");
    const Vector3d from(line["from_m"][0], line["from_m"][1], line["from_m"][2]);
    const Vector3d to(line["to_m"][0], line["to_m"][1], line["to_m"][2]);
    for (int k = 0; k < n; ++k) points_.push_back(n == 1 ? from : Vector3d(from + (to - from) * (double(k) / (n - 1))));
    if (points_.empty()) throw ParameterError("/points_m", "expected at least one point (points_m or line), found none");
    const grainflow::Geometry& g = *context.geometry;
    for (std::size_t k = 0; k < points_.size(); ++k)
      for (int a = 0; a < 3; ++a)
        if (points_[k][a] < g.domain_min_m[a] || points_[k][a] > g.domain_max_m[a])
          throw ParameterError(k < p.at("points_m").size() ? fmt::format("/points_m/{}", k) : std::string("/line"),
                               fmt::format("expected points inside the domain, found one at [{}, {}, {}] m",
                                           points_[k][0], points_[k][1], points_[k][2]));
    for (const auto& f : p.at("fields")) {
      const std::string field = f;
      packing_ = packing_ || field == "packing_fraction";
      velocity_ = velocity_ || field == "velocity";
      stress_ = stress_ || field == "stress";
    }
  }

  std::vector<std::string> columns() const override {
    std::vector<std::string> names;
    for (std::size_t k = 0; k < points_.size(); ++k) {
      const std::string at = fmt::format("{}_{}_", name_, k);
      if (packing_) names.push_back(at + "packing_fraction");
      if (velocity_)
        for (const char* c : {"x", "y", "z"}) names.push_back(at + "velocity_" + c + "_m_per_s");
      if (stress_)
        for (const char* c : {"xx", "yy", "zz", "xy", "yz", "zx"}) names.push_back(at + "stress_" + c + "_Pa");
    }
    return names;
  }

  void start(const ObserverView&) override {}

  void row(const ObserverView& view, std::vector<double>& values) override {
    // All points at once: on many ranks one exchange a row, not one a point.
    for (const grainflow::FieldSample& s : view.samples(points_)) {
      if (packing_) values.push_back(s.packing_fraction);
      if (velocity_)
        for (int a = 0; a < 3; ++a) values.push_back(s.velocity_m_per_s[a]);
      if (stress_)
        for (double v : s.stress_Pa) values.push_back(v);
    }
  }

  json summary(const ObserverView&) const override {
    json points = json::array();
    for (const Vector3d& x : points_) points.push_back({x[0], x[1], x[2]});
    return {{"points_m", points}, {"columns_in", "series.csv"}};
  }

  json save_state() const override { return json::object(); }
  void restore_state(const json&) override {}

 private:
  std::string name_;
  std::vector<Vector3d> points_;
  bool packing_ = false, velocity_ = false, stress_ = false;
};

}  // namespace

GRAINFLOW_PLUGIN(Probe, "probe", "1.0.0", "Particle fields (packing, velocity, stress) at points or along a line", kSchema)
