#pragma once
// One material point of a constitutive plugin driven by a prescribed deformation path, as
// the core drives a particle: history committed after each step, the reference reset when
// the law asks for it.

#include "test_support.hpp"

#include <grainflow/constitutive.hpp>

#include <doctest/doctest.h>

#include <Eigen/Dense>

#include <string>
#include <vector>

namespace grainflow::test {

constexpr double rho_p = 2500, packing = 0.6, rho_b = packing * rho_p, Dp = 2e-4, g = 9.8;

/// One material point of a plugin law, with its history committed after each step and its
/// reference configuration reset when the law asks for it (as the core does).
class MaterialPointDriver {
 public:
  explicit MaterialPointDriver(const std::string& name, const nlohmann::json& parameters = nlohmann::json::object(),
                               const PluginRegistry& plugins = registry()) {
    const LoadedPlugin* plugin = plugins.find(PluginKind::constitutive, name);
    REQUIRE(plugin != nullptr);
    parameters_ = validate_json(plugin->parameter_schema, parameters, "", ValidationContext{"test", nullptr});
    ModelContext context;
    context.particle_density_kg_per_m3 = rho_p;
    context.particle_diameter_m = Dp;
    context.gravity_m_per_s2 = Eigen::Vector3d(0, 0, -g);
    law_ = make_model<ConstitutiveLaw>(PluginKind::constitutive, name, parameters, context, plugins);
    for (const auto& f : law_->history_fields())
      for (int c = 0; c < f.components; ++c) history_.push_back(f.initial_value);
    next_.resize(history_.size());
  }

  /// Stress at total deformation F (relative to the initial configuration) and bulk
  /// density; the state is committed.
  Eigen::Matrix3d at(const Eigen::Matrix3d& F, const Eigen::Matrix3d& L = Eigen::Matrix3d::Zero(),
                     double bulk_density_kg_per_m3 = rho_b) {
    const MaterialResponse r = evaluate(F, L, bulk_density_kg_per_m3);
    history_ = next_;
    if (r.reset_reference) {
      reference_inverse_ = F.inverse();
      ++resets_;
    }
    wave_speed_ = r.wave_speed_m_per_s;
    return r.stress_Pa;
  }
  /// The stress the law would give there, nothing committed (an intermediate stage).
  Eigen::Matrix3d peek(const Eigen::Matrix3d& F, const Eigen::Matrix3d& L = Eigen::Matrix3d::Zero(),
                       double bulk_density_kg_per_m3 = rho_b) {
    return evaluate(F, L, bulk_density_kg_per_m3).stress_Pa;
  }
  double loading_state() const { return history_[0]; }
  int resets() const { return resets_; }
  double wave_speed() const { return wave_speed_; }
  const nlohmann::json& parameters() const { return parameters_; }
  const std::vector<double>& history() const { return history_; }

 private:
  MaterialResponse evaluate(const Eigen::Matrix3d& F, const Eigen::Matrix3d& L, double bulk_density_kg_per_m3) {
    MaterialPoint p;
    p.deformation_gradient = F * reference_inverse_;
    p.velocity_gradient_per_s = L;
    p.bulk_density_kg_per_m3 = bulk_density_kg_per_m3;
    p.main_direction = Eigen::Vector3d(0, 0, -1);
    MaterialResponse r;
    law_->evaluate(p, history_, next_, r);
    return r;
  }

  ModelPtr<ConstitutiveLaw> law_;
  std::vector<double> history_, next_;
  Eigen::Matrix3d reference_inverse_ = Eigen::Matrix3d::Identity();
  int resets_ = 0;
  double wave_speed_ = 0;
  nlohmann::json parameters_;
};

}  // namespace grainflow::test
