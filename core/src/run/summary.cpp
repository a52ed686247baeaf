#include "summary.hpp"

namespace grainflow {

using nlohmann::json;

std::vector<std::string> series_columns(bool with_air) {
  std::vector<std::string> columns = {"kinetic_energy_J", "max_speed_m_per_s", "wall_force_over_weight",
                                      "courant_time_step_s"};
  if (with_air)
    for (const char* name : {"air_time_step_s", "air_pressure_iterations", "air_pressure_residual",
                             "air_max_divergence_error_per_s"})
      columns.emplace_back(name);
  return columns;
}

void append_series_values(const SphSolver& solver, const GrainAirExchange* air, double wall_force_over_weight,
                          std::vector<double>& row) {
  for (double v : {solver.kinetic_energy_J(), solver.max_speed_m_per_s(), wall_force_over_weight,
                   solver.last_courant_time_step_s()})
    row.push_back(v);
  if (air) {
    const AirStepReport report = air->air().last_step();
    for (double v : {air->last_air_time_step_s(), double(report.pressure_iterations), report.pressure_residual,
                     report.max_divergence_error_per_s})
      row.push_back(v);
  }
}

std::vector<std::string> summary_keys() {
  return {"status",          "diagnosis",         "particles",          "mass_kg",           "weight_N",
          "threads",         "settle",            "end_time_s",         "steps",             "last_time_step_s",
          "max_speed_m_per_s", "kinetic_energy_J", "force_balance",     "stage_wall_time_s", "air",
          "neighbour_rebuilds", "neighbour_pairs", "run_wall_time_s"};
}

void TrailingAverage::add(double dt, const Eigen::Vector3d& value) {
  samples_.emplace_back(dt, value);
  total_dt_ += dt;
  while (samples_.size() > 1 && total_dt_ - samples_.front().first >= window_s_) {
    total_dt_ -= samples_.front().first;
    samples_.pop_front();
  }
}

std::vector<double> TrailingAverage::save() const {
  std::vector<double> state = {total_dt_};
  for (const auto& [dt, v] : samples_) state.insert(state.end(), {dt, v.x(), v.y(), v.z()});
  return state;
}

void TrailingAverage::restore(const std::vector<double>& state) {
  samples_.clear();
  total_dt_ = state.empty() ? 0.0 : state[0];
  for (std::size_t k = 1; k + 3 < state.size(); k += 4)
    samples_.emplace_back(state[k], Eigen::Vector3d(state[k + 1], state[k + 2], state[k + 3]));
}

Eigen::Vector3d TrailingAverage::mean() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& [dt, v] : samples_) sum += dt * v;
  return total_dt_ > 0 ? Eigen::Vector3d(sum / total_dt_) : sum;
}

void add_run_summary(const SphSolver& solver, const GrainAirExchange* air, const TrailingAverage& wall_force,
                     const Eigen::Vector3d& down, double weight_N, json& summary) {
  const Eigen::Vector3d mean_force = wall_force.mean();
  const double ratio = mean_force.dot(down) / weight_N;
  summary["end_time_s"] = solver.time_s();
  summary["steps"] = solver.step_count();
  summary["last_time_step_s"] = solver.last_time_step_s();
  summary["max_speed_m_per_s"] = solver.max_speed_m_per_s();
  summary["kinetic_energy_J"] = solver.kinetic_energy_J();
  summary["force_balance"] = {{"window_s", wall_force.span_s()},
                              {"wall_force_N", {mean_force[0], mean_force[1], mean_force[2]}},
                              {"vertical_force_over_weight", ratio},
                              {"error", std::abs(ratio - 1.0)}};
  const StageTimes& st = solver.stage_times();
  summary["stage_wall_time_s"] = {{"neighbour_search", st.neighbour_search}, {"ghosts", st.ghosts},
                                  {"kinematics", st.kinematics},             {"constitutive", st.constitutive},
                                  {"forces", st.forces},                     {"integration", st.integration},
                                  {"boundary", st.boundary}};
  if (air) {
    const GrainAirExchange::Totals& t = air->totals();
    const auto mean = [&](double total) { return t.exchanges > 0 ? json(total / t.exchanges) : json(); };
    summary["air"] = {{"steps", t.exchanges},
                      {"mean_time_step_s", mean(t.simulated_s)},
                      {"pressure_iterations_mean", mean(double(t.pressure_iterations))},
                      {"pressure_iterations_max", t.max_pressure_iterations},
                      {"pressure_residual_max", t.max_pressure_residual},
                      {"wall_time_s", {{"deposit", t.deposit_wall_s}, {"air_solve", t.air_solve_wall_s},
                                       {"grid_to_grains", t.grid_to_grains_wall_s}}}};
  }
  summary["neighbour_rebuilds"] = solver.neighbour_rebuilds();
  summary["neighbour_pairs"] = solver.communicator().sum(solver.neighbours().indices.size());
  if (const Communicator& comm = solver.communicator(); comm.distributed()) {
    // The decomposition at the last list build (docs/performance.md's scaling model reads it).
    const auto spread = [&](double mine) {
      return json{{"min", comm.min(mine)}, {"mean", comm.sum(mine) / comm.size()}, {"max", comm.max(mine)}};
    };
    const double owned = double(solver.store().size()), halo = double(solver.halo_size());
    summary["ranks"] = {{"count", comm.size()},
                        {"particles_per_rank", spread(owned)},
                        {"halo_per_rank", spread(halo)},
                        {"halo_over_particles", comm.sum(halo) / std::max(1.0, comm.sum(owned))}};
  }
}

}  // namespace grainflow
