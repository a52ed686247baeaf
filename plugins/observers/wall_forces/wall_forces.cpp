// Observer "wall_forces": the force of the grains on each named patch of the geometry, as a
// force sensor behind the patch would report it.
//
// The force on a patch is what the core attributes to it (ObserverView::patch_force_N): the
// pair forces of Eq 17 between the real particles and the patch's mirror ghosts, plus the
// impulse of the patch's wall friction per step (section 3). Each row of series.csv holds
// the mean over the steps since the row before (impulse over time), so that a row does not
// catch one step's noise; summary.json holds the mean over the whole run and the part of the
// grains' weight the patch carries (its force along gravity over m g).

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <cmath>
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
    "patches": {"type": "array", "items": {"type": "string"}, "uniqueItems": true,
      "description": "The patches measured, by name.", "absent": "every patch of type wall"}
  }
})json";

class WallForces final : public grainflow::Observer {
 public:
  WallForces(const grainflow::ModelContext& context, const json& p)
      : name_(context.name), geometry_(*context.geometry), gravity_m_per_s2_(context.gravity_m_per_s2) {
    if (p.contains("patches")) {
      for (std::size_t k = 0; k < p["patches"].size(); ++k) {
        const std::string patch = p["patches"][k];
        const int index = geometry_.find(patch);
        if (index < 0)
          throw ParameterError(fmt::format("/patches/{}", k),
                               fmt::format("expected the name of a patch of the geometry ({}), found \"{}\"",
                                           geometry_.names(), patch));
        patches_.push_back(std::size_t(index));
      }
    } else {
      for (std::size_t k = 0; k < geometry_.patches.size(); ++k)
        if (geometry_.patches[k].type == grainflow::PatchType::wall) patches_.push_back(k);
    }
    // 2-D: the plane x-z, no force along y.
    axes_ = context.dimensions == 2 ? std::vector<int>{0, 2} : std::vector<int>{0, 1, 2};
    interval_impulse_N_s_.assign(patches_.size(), Vector3d::Zero());
    run_impulse_N_s_.assign(patches_.size(), Vector3d::Zero());
    last_row_N_.assign(patches_.size(), Vector3d::Zero());
  }

  std::vector<std::string> columns() const override {
    std::vector<std::string> names;
    for (const std::size_t k : patches_)
      for (const int a : axes_) names.push_back(fmt::format("{}_{}_{}_N", name_, geometry_.patches[k].name, "xyz"[a]));
    return names;
  }
  bool uses_patch_forces() const override { return true; }

  void start(const ObserverView& view) override {
    last_time_s_ = view.time_s;
    interval_impulse_N_s_.assign(patches_.size(), Vector3d::Zero());
    run_impulse_N_s_.assign(patches_.size(), Vector3d::Zero());
    interval_s_ = run_s_ = 0;
  }

  void after_step(const ObserverView& view) override {
    const double dt = view.time_s - last_time_s_;
    last_time_s_ = view.time_s;
    if (!(dt > 0)) return;
    const std::vector<Vector3d>& force = view.patch_force_N();
    for (std::size_t k = 0; k < patches_.size(); ++k) {
      interval_impulse_N_s_[k] += dt * force[patches_[k]];
      run_impulse_N_s_[k] += dt * force[patches_[k]];
    }
    interval_s_ += dt;
    run_s_ += dt;
  }

  void row(const ObserverView& view, std::vector<double>& values) override {
    last_time_s_ = view.time_s;
    for (std::size_t k = 0; k < patches_.size(); ++k) {
      // No step since the last row (t = 0): the force of the last evaluation.
      last_row_N_[k] = interval_s_ > 0 ? Vector3d(interval_impulse_N_s_[k] / interval_s_)
                                       : view.patch_force_N()[patches_[k]];
      for (const int a : axes_) values.push_back(last_row_N_[k][a]);
      interval_impulse_N_s_[k].setZero();
    }
    interval_s_ = 0;
  }

  json summary(const ObserverView& view) const override {
    json s = json::object();
    const double weight_N = view.total_mass_kg * gravity_m_per_s2_.norm();
    const Vector3d down = gravity_m_per_s2_.norm() > 0 ? Vector3d(gravity_m_per_s2_.normalized()) : Vector3d::Zero();
    for (std::size_t k = 0; k < patches_.size(); ++k) {
      const Vector3d mean = run_s_ > 0 ? Vector3d(run_impulse_N_s_[k] / run_s_) : Vector3d::Zero();
      const auto vector = [&](const Vector3d& v) {
        json list = json::array();
        for (int a = 0; a < 3; ++a) list.push_back(v[a]);
        return list;
      };
      s[geometry_.patches[patches_[k]].name] = {
          {"mean_force_N", vector(mean)},
          {"last_row_force_N", vector(last_row_N_[k])},
          {"mean_load_over_weight", weight_N > 0 ? json(mean.dot(down) / weight_N) : json()}};
    }
    s["averaged_over_s"] = run_s_;
    return s;
  }

  json save_state() const override {
    json state = {{"interval_s", interval_s_}, {"run_s", run_s_}, {"last_time_s", last_time_s_},
                  {"patches", json::array()}};
    for (std::size_t k = 0; k < patches_.size(); ++k) {
      json p = json::object();
      for (int a = 0; a < 3; ++a) {
        p["interval_impulse_N_s"].push_back(interval_impulse_N_s_[k][a]);
        p["run_impulse_N_s"].push_back(run_impulse_N_s_[k][a]);
        p["last_row_N"].push_back(last_row_N_[k][a]);
      }
      state["patches"].push_back(p);
    }
    return state;
  }
  void restore_state(const json& state) override {
    if (state.at("patches").size() != patches_.size())
      throw std::invalid_argument(fmt::format("wall_forces: the checkpoint measured {} patches, this case {}",
                                              state.at("patches").size(), patches_.size()));
    interval_s_ = state.at("interval_s");
    run_s_ = state.at("run_s");
    last_time_s_ = state.at("last_time_s");
    for (std::size_t k = 0; k < patches_.size(); ++k)
      for (int a = 0; a < 3; ++a) {
        const json& p = state["patches"][k];
        interval_impulse_N_s_[k][a] = p.at("interval_impulse_N_s")[a];
        run_impulse_N_s_[k][a] = p.at("run_impulse_N_s")[a];
        last_row_N_[k][a] = p.at("last_row_N")[a];
      }
  }

 private:
  std::string name_;
  const grainflow::Geometry& geometry_;
  Vector3d gravity_m_per_s2_;
  std::vector<std::size_t> patches_;  ///< indices in the geometry
  std::vector<int> axes_;             ///< the components written
  std::vector<Vector3d> interval_impulse_N_s_, run_impulse_N_s_, last_row_N_;
  double interval_s_ = 0, run_s_ = 0, last_time_s_ = 0;
};

}  // namespace

GRAINFLOW_PLUGIN(WallForces, "wall_forces", "1.0.0",
                 "Force of the grains on each named patch (mirror ghosts' pair forces and wall friction), mean per row "
                 "of series.csv and over the run",
                 kSchema)
