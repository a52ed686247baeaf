#pragma once
// What the core itself writes of a run: its columns of series.csv and its entries of
// summary.json (the observers add theirs beside them).

#include "grain_air_exchange.hpp"
#include "sph_solver.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <deque>
#include <string>
#include <utility>
#include <vector>

namespace grainflow {

/// The core's columns of series.csv after t_s and the observers' (with air: the air's too).
std::vector<std::string> series_columns(bool with_air);
/// Their values now.
void append_series_values(const SphSolver& solver, const GrainAirExchange* air, double wall_force_over_weight,
                          std::vector<double>& row);
/// The keys of summary.json that the core writes (no observer may take one as its name).
std::vector<std::string> summary_keys();

/// Time average of a signal over the last `window_s` of simulated time (the wall force, as
/// a load cell would report it).
class TrailingAverage {
 public:
  explicit TrailingAverage(double window_s) : window_s_(window_s) {}
  void add(double dt, const Eigen::Vector3d& value);
  Eigen::Vector3d mean() const;
  double span_s() const { return total_dt_; }
  /// Its state, exactly (for a checkpoint): [total_dt, dt0, x0, y0, z0, dt1, ...].
  std::vector<double> save() const;
  void restore(const std::vector<double>& state);

 private:
  double window_s_;
  double total_dt_ = 0;
  std::deque<std::pair<double, Eigen::Vector3d>> samples_;
};

/// The core's entries of summary.json at the end of a run (status aside): the clock, the
/// energies, the force balance, the stages' wall times, the air's totals, the neighbours.
void add_run_summary(const SphSolver& solver, const GrainAirExchange* air, const TrailingAverage& wall_force,
                     const Eigen::Vector3d& down, double weight_N, nlohmann::json& summary);

}  // namespace grainflow
