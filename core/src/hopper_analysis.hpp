#pragma once
// The measurements of the hopper case (issue "hopper in a vacuum"; paper sections 5.1-5.2):
// mass discharged through the outlet, the flow rate Q as a load cell sees it, the masses in
// the hopper and the bin, the vertical grain velocity at the outlet's centre (Fig. 7), the
// free-surface angle in the hopper (Fig. 5), and at the end the angles of repose, the stress
// ratio in the quasi-static zones and the other targets of summary.json.

#include "grain_air_exchange.hpp"
#include "sampler.hpp"
#include "sph_solver.hpp"
#include "surface.hpp"

#include <nlohmann/json.hpp>

#include <deque>
#include <optional>

namespace grainflow {

class HopperAnalysis {
 public:
  /// `config` is the case's "analysis" object, with the core's additions: "outlet" (the
  /// outlet wall's rectangle), "gravity_m_per_s2" (its magnitude) and "vacuum_reference"
  /// made absolute.
  HopperAnalysis(const nlohmann::json& config, double particle_mass_kg, double particle_density_kg_per_m3,
                 double lattice_spacing_m, const Eigen::Vector3d& domain_min_m, const Eigen::Vector3d& domain_max_m);

  /// Column names (with units) this analysis adds to series.csv, and their values now
  /// (the air's interaction term when `air` is not null).
  static std::vector<std::string> columns(bool with_air);
  std::vector<double> row(const SphSolver& solver, const ParticleSampler& sampler, const GrainAirExchange* air);

  /// At t = 0: the bed in the hopper.
  void start(const SphSolver& solver);
  /// After every step: mass crossing the outlet plane inside the outlet, and the captures
  /// at set times.
  void after_step(SphSolver& solver);

  nlohmann::json summary(const SphSolver& solver) const;
  /// State that a checkpoint carries so that a continued run measures on.
  nlohmann::json state() const;
  void restore(const nlohmann::json& state);

  double discharged_mass_kg() const { return m0_ * double(crossings_); }

 private:
  double mass_above(const SphSolver& solver) const;
  /// The free surface of the material in the hopper (above the outlet plane) or the bin.
  SurfaceProfile surface(const SphSolver& solver, bool hopper) const;
  double hopper_surface_angle_deg(const SphSolver& solver) const;
  nlohmann::json stress_ratio(const SphSolver& solver) const;
  nlohmann::json interior_speed(const SphSolver& solver) const;
  double interaction_over_gravity(const GrainAirExchange& air) const;
  void measure_stream(const ParticleSampler& sampler);

  double m0_, rho_p_, h0_, gravity_m_per_s2_ = 0;
  Eigen::Vector3d lower_, upper_;
  double plane_z_, outlet_x0_, outlet_x1_, outlet_y0_, outlet_y1_;
  double window_s_, probe_cell_m_, quasi_static_speed_, column_width_m_, settled_speed_;
  double stress_ratio_time_s_, fraction_time_s_, mean_from_s_, mean_to_s_;
  long long crossings_ = 0;          ///< net particles through the outlet, downward positive
  double initial_hopper_mass_kg_ = 0;
  std::deque<std::pair<double, double>> history_;  ///< (t, discharged) for the flow-rate window
  double peak_flow_ = 0, peak_time_ = 0;
  std::optional<double> discharged_at_fraction_time_, discharged_at_mean_from_, discharged_at_mean_to_;
  nlohmann::json stress_ratio_at_time_;
  // The falling stream and the air.
  std::vector<double> stream_depths_m_, stream_width_sums_m_;
  double stream_threshold_ = 0.05;
  double stream_min_fall_speed_m_per_s_ = 0;
  int stream_samples_ = 0;
  double interaction_x0_, interaction_x1_, interaction_height_m_, interaction_time_s_;
  std::optional<double> interaction_at_time_;
  std::string vacuum_reference_;
};

}  // namespace grainflow
