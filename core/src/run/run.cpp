#include "run.hpp"

#include "input_error.hpp"
#include "output.hpp"
#include "output_schedule.hpp"
#include "progress.hpp"
#include "replicate.hpp"
#include "sampler.hpp"
#include "summary.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::atomic<bool> g_interrupt{false};

extern "C" void on_interrupt(int) { g_interrupt.store(true); }

std::string utc_now() {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return text;
}

/// One run: its output folder, its files and their schedules, and the phases.
class Run {
 public:
  Run(Simulation& simulation, const RunOptions& options);
  ~Run();
  int execute();

 private:
  // Phases.
  void prepare_output();
  void write_run_info() const;
  int settle();
  /// run.seed's perturbation of the velocities at t = 0 (after settling, or on the t = 0
  /// checkpoint the run branches from).
  void perturb_at_start();
  int run_to_end();
  int finish(int code, const std::string& status);
  /// Steps until `done()`; after each step `observe(dt)`. False if interrupted first.
  template <class Done, class Observe, class Extra>
  bool advance(Progress& progress, Done done, Observe observe, Extra extra);
  // Outputs.
  void apply_events();
  void write_row(CsvSeries& series);
  /// name empty: the next snapshot of the run; "settle": the next of the settling; else that file.
  void write_snapshot(const std::string& name);
  void write_grid(std::size_t index);
  void append_air_fields(std::vector<GridArray>& arrays) const;
  void write_checkpoint_file(const fs::path& file);
  double vertical_ratio(const Eigen::Vector3d& force) const { return force.dot(down_) / weight_N_; }

  Simulation& sim_;
  SphSolver& solver_;
  const json& c_;
  const RunOptions& options_;
  fs::path out_dir_;
  std::shared_ptr<spdlog::sinks::sink> file_sink_;
  PvdCollection pvd_, settle_pvd_, grid_pvd_;
  bool continuing_ = false;  ///< from a checkpoint after t = 0: the folder's earlier output is kept
  TrailingAverage wall_force_;
  double series_interval_ = 0, snapshot_interval_ = 0, progress_interval_ = 0;
  double end_time_ = 0, weight_N_ = 0;
  Eigen::Vector3d down_;
  int snapshot_index_ = 0, settle_index_ = 0;
  double run_wall_start_ = 0;  ///< omp_get_wtime() at the start of the time loop (0 before)
  json summary_;
};

Run::Run(Simulation& simulation, const RunOptions& options)
    : sim_(simulation),
      solver_(simulation.solver()),
      c_(simulation.config()),
      options_(options),
      out_dir_(options.output_directory.empty() ? fs::path(c_["output"]["directory"].get<std::string>())
                                                : options.output_directory),
      pvd_(out_dir_ / "particles.pvd"),
      settle_pvd_(out_dir_ / "settle.pvd"),
      grid_pvd_(out_dir_ / "grids.pvd"),
      wall_force_(c_["output"]["force_balance_window_s"].get<double>()) {
  const json& out = c_["output"];
  series_interval_ = out["series_interval_s"];
  snapshot_interval_ = out["snapshot_interval_s"];
  progress_interval_ = out["progress_interval_s"];
  end_time_ = options.until_s ? *options.until_s : c_["run"]["end_time_s"].get<double>();
  const Eigen::Vector3d g = sim_.context().gravity_m_per_s2;
  down_ = g.norm() > 0 ? Eigen::Vector3d(g.normalized()) : Eigen::Vector3d(0, 0, -1);
  weight_N_ = solver_.total_mass_kg() * g.norm();
}

Run::~Run() {
  if (file_sink_) {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), file_sink_), sinks.end());
  }
}

int Run::execute() {
  // A checkpoint is read, and refused if damaged, before anything is written.
  if (!options_.from_checkpoint.empty()) {
    const CheckpointInfo info = sim_.restore(options_.from_checkpoint);
    spdlog::info("continuing from {} at t = {:.6f} s (step {})", options_.from_checkpoint.string(), info.clock.time_s,
                 info.clock.steps);
  }
  prepare_output();
  summary_["particles"] = solver_.store().size();
  summary_["mass_kg"] = solver_.total_mass_kg();
  summary_["weight_N"] = weight_N_;
  summary_["threads"] = omp_get_max_threads();
  spdlog::info("grainflow {} ({}), case {}, {} particles, {} threads", GRAINFLOW_VERSION, git_revision(),
               sim_.resolved().file.string(), solver_.store().size(), omp_get_max_threads());
  try {
    if (options_.from_checkpoint.empty()) {
      write_snapshot("snapshots/initial.vtu");
      if (!c_["run"]["settle"]["enabled"].get<bool>()) sim_.start_measurements();
      else if (const int code = settle(); code != exit_ok) return code;
    }
    if (!continuing_) perturb_at_start();
    return run_to_end();
  } catch (const InstabilityError& e) {
    spdlog::error("{}", e.what());
    summary_["diagnosis"] = e.what();
    if (run_wall_start_ > 0) summary_["run_wall_time_s"] = omp_get_wtime() - run_wall_start_;
    write_snapshot("snapshots/failed.vtu");
    return finish(exit_failed, "unstable");
  }
}

void Run::prepare_output() {
  fs::create_directories(out_dir_ / "snapshots");
  // A run continued from a checkpoint taken after t = 0 keeps what its folder already holds
  // from before the checkpoint's time (the run it came from, if the folder is that run's):
  // the log, the series rows (run_to_end()) and the snapshot collections' entries.
  continuing_ = !options_.from_checkpoint.empty() && solver_.time_s() > 0;
  file_sink_ = std::make_shared<spdlog::sinks::basic_file_sink_mt>((out_dir_ / "grainflow.log").string(), !continuing_);
  if (continuing_) {
    for (PvdCollection* collection : {&pvd_, &grid_pvd_}) collection->keep_entries_until(solver_.time_s());
    snapshot_index_ = int(pvd_.size());  // new snapshot files after the kept ones
  }
  spdlog::default_logger()->sinks().push_back(file_sink_);
  write_run_info();
}

void Run::write_run_info() const {
  json run_info;
  run_info["grainflow"] = {{"version", GRAINFLOW_VERSION},
                           {"git_revision", git_revision()},
                           {"plugin_abi_version", GRAINFLOW_PLUGIN_ABI_VERSION},
                           {"build_fingerprint", GRAINFLOW_BUILD_FINGERPRINT},
                           {"case_file", fs::absolute(sim_.resolved().file).string()},
                           {"from_checkpoint", options_.from_checkpoint.empty()
                                                   ? json()
                                                   : json(fs::absolute(options_.from_checkpoint).string())},
                           {"command_line", options_.command_line},
                           {"started_utc", utc_now()},
                           {"threads", omp_get_max_threads()}};
  run_info["plugins"] = sim_.plugins();
  json case_copy = c_;
  case_copy["run"]["end_time_s"] = end_time_;
  run_info["case"] = case_copy;
  std::ofstream(out_dir_ / "run.json") << run_info.dump(2) << '\n';
}

template <class Done, class Observe, class Extra>
bool Run::advance(Progress& progress, Done done, Observe observe, Extra extra) {
  while (!done()) {
    if (interrupt_requested()) {
      progress.finish();
      return false;
    }
    const double dt = sim_.step();
    wall_force_.add(dt, solver_.total_wall_force_N());
    observe(dt);
    progress.update(solver_.time_s(), solver_.step_count(), dt, extra());
  }
  progress.finish();
  return true;
}

/// Settling (section 3): from the lattice at rest, under gravity, gates closed, until the
/// largest speed has stayed below the threshold for hold_time_s.
int Run::settle() {
  const json& settle = c_["run"]["settle"];
  const double threshold = settle["max_speed_m_per_s"], hold = settle["hold_time_s"];
  const double min_time = settle["min_time_s"], max_time = settle["max_time_s"];
  solver_.set_velocity_damping_time_s(settle["damping_time_s"].get<double>());
  CsvSeries series(out_dir_ / "settle.csv", {"t_settle_s", "kinetic_energy_J", "max_speed_m_per_s",
                                             "wall_force_over_weight", "courant_time_step_s"});
  Progress progress("settling", 0, 0, progress_interval_);
  const double wall_start = omp_get_wtime();
  double quiet_since = 0, next_row = 0, next_snapshot = snapshot_interval_, vmax = 0;
  bool settled = false, gave_up = false;
  const bool completed = advance(
      progress, [&] { return settled || gave_up; },
      [&](double dt) {
        const double t = solver_.time_s();
        vmax = solver_.max_speed_m_per_s();
        if (vmax >= threshold) quiet_since = t;
        if (t >= next_row) {
          series.add_row({t, solver_.kinetic_energy_J(), vmax, vertical_ratio(solver_.total_wall_force_N()), dt});
          next_row += series_interval_;
        }
        if (snapshot_interval_ > 0 && t >= next_snapshot) {
          write_snapshot("settle");
          next_snapshot += snapshot_interval_;
        }
        settled = t >= min_time && t - quiet_since >= hold;
        gave_up = !settled && t >= max_time;
      },
      [&] { return fmt::format("max speed {:.3g} mm/s", 1e3 * vmax); });
  summary_["settle"] = {{"settled", settled}, {"time_s", solver_.time_s()}, {"steps", solver_.step_count()},
                        {"wall_time_s", omp_get_wtime() - wall_start},
                        {"force_balance_error", std::abs(vertical_ratio(wall_force_.mean()) - 1.0)}};
  if (!completed) {
    write_snapshot("snapshots/interrupted.vtu");
    return finish(exit_interrupted, "interrupted while settling");
  }
  if (gave_up && settle["on_timeout"] == "continue") {
    spdlog::warn("the bed has not settled in {} s (largest speed {:.3g} mm/s); going on as run.settle.on_timeout says",
                 max_time, 1e3 * vmax);
  } else if (gave_up) {
    write_snapshot("snapshots/unsettled.vtu");
    spdlog::error("the bed did not settle in {} s: the largest speed is still {:.3g} mm/s (threshold {:.3g} mm/s); "
                  "raise run.settle.max_time_s or look at snapshots/unsettled.vtu",
                  max_time, 1e3 * vmax, 1e3 * threshold);
    return finish(exit_failed, "not settled");
  }
  spdlog::info("settled after {:.4f} s of simulated time ({} steps, {:.1f} s of wall time)", solver_.time_s(),
               solver_.step_count(), omp_get_wtime() - wall_start);
  solver_.set_velocity_damping_time_s(0);
  sim_.restart_clock();  // t = 0 is the settled state, where the measurements start
  sim_.start_measurements();
  if (settle["checkpoint"].get<bool>()) write_checkpoint_file(out_dir_ / "settled.chk");
  return exit_ok;
}

void Run::perturb_at_start() {
  const json& run = c_["run"];
  const std::uint64_t seed = run["seed"];
  if (seed == 0) return;
  const double velocity = run["perturbation"]["velocity_m_per_s"];
  perturb_velocities(solver_.particle_view(), seed, velocity, sim_.context().dimensions);
  spdlog::info("seed {}: velocities perturbed by up to {:.3g} mm/s along each axis{}", seed, 1e3 * velocity,
               options_.from_checkpoint.empty()
                   ? fmt::format(", the lattice by up to {:.3g} of the spacing",
                                 run["perturbation"]["lattice_jitter_fraction"].get<double>())
                   : "");
}

/// The run proper, from t = 0 (or the checkpoint's time) to the end time.
int Run::run_to_end() {
  std::vector<std::string> columns = {"t_s"};
  for (const auto& name : sim_.observers().columns()) columns.push_back(name);
  for (const auto& name : series_columns(sim_.exchange() != nullptr)) columns.push_back(name);
  const double start = solver_.time_s();
  CsvSeries series(out_dir_ / "series.csv", columns, continuing_ ? std::optional<double>(start) : std::nullopt);
  if (series.kept_rows() > 0)
    spdlog::info("continuing {}: kept its {} rows up to t = {:.6f} s and {} snapshots",
                 (out_dir_ / "series.csv").string(), series.kept_rows(), start, pvd_.size());
  apply_events();
  // The state at the start, unless the folder already holds it (continued in place).
  const auto held = [&](std::optional<double> t) { return continuing_ && t && same_written_time(*t, start); };
  if (!held(pvd_.last_time_s())) write_snapshot("");
  if (!held(series.last_kept_time_s())) write_row(series);
  OutputSchedule schedule(c_["output"], start, end_time_);
  if (schedule.grid_at_start()) {
    const std::size_t index = schedule.take_grid_at_start();
    if (!continuing_) write_grid(index);  // else written by the run this one continues
  }
  Progress progress("run", start, end_time_, progress_interval_);
  run_wall_start_ = omp_get_wtime();
  const bool completed = advance(
      progress, [&] { return solver_.time_s() >= end_time_; },
      [&](double) {
        const double t = solver_.time_s();
        sim_.observers().after_step(sim_.observer_view());
        apply_events();
        if (schedule.row_due(t)) write_row(series);
        if (schedule.snapshot_due(t)) write_snapshot("");
        for (std::size_t index : schedule.grids_due(t)) write_grid(index);
        if (schedule.checkpoint_due(t)) {
          fs::create_directories(out_dir_ / "checkpoints");
          write_checkpoint_file(out_dir_ / "checkpoints" / fmt::format("t_{:.6f}.chk", t));
        }
      },
      [] { return std::string(); });
  summary_["run_wall_time_s"] = omp_get_wtime() - run_wall_start_;
  if (!completed) {
    write_snapshot("");
    write_checkpoint_file(out_dir_ / "interrupted.chk");
    return finish(exit_interrupted, "interrupted");
  }
  if (solver_.time_s() > start) write_snapshot("");
  write_checkpoint_file(out_dir_ / "final.chk");
  return finish(exit_ok, "done");
}

void Run::apply_events() {
  for (const std::string& patch : sim_.apply_due_events())
    spdlog::info("t = {:.6f} s: removed the wall \"{}\"", solver_.time_s(), patch);
}

void Run::write_row(CsvSeries& series) {
  std::vector<double> row = {solver_.time_s()};
  sim_.observers().append_row(sim_.observer_view(), row);
  append_series_values(solver_, sim_.exchange(), vertical_ratio(solver_.total_wall_force_N()), row);
  series.add_row(row);
}

void Run::write_snapshot(const std::string& name) {
  const ParticleStore& store = solver_.store();
  const std::size_t n = store.size();
  ExtraArray packing{"packing_fraction", 1, std::vector<double>(n)};
  ExtraArray speed{"speed_m_per_s", 1, std::vector<double>(n)};
  const auto& f = solver_.fields();
  const double* rho = store.component(f.bulk_density, 0);
  for (std::size_t i = 0; i < n; ++i) {
    packing.values[i] = rho[i] / sim_.context().particle_density_kg_per_m3;
    double s2 = 0;
    for (int a = 0; a < 3; ++a) s2 += std::pow(store.component(f.velocity, a)[i], 2);
    speed.values[i] = std::sqrt(s2);
  }
  const std::string file = name.empty()       ? fmt::format("snapshots/particles_{:06d}.vtu", snapshot_index_++)
                           : name == "settle" ? fmt::format("snapshots/settle_{:06d}.vtu", settle_index_++)
                                              : name;
  write_particles_vtu(out_dir_ / file, store, f.position, {packing, speed});
  if (name.empty()) pvd_.add(solver_.time_s(), file);
  if (name == "settle") settle_pvd_.add(solver_.time_s(), file);
}

void Run::write_grid(std::size_t index) {
  fs::create_directories(out_dir_ / "grids");
  const std::string file = fmt::format("grids/grid_{:04d}.vti", index);
  std::vector<GridArray> arrays = grid_arrays(sim_.observer_view().grid());
  if (sim_.exchange()) append_air_fields(arrays);
  write_grid_vti(out_dir_ / file, sim_.output_grid(), arrays);
  grid_pvd_.add(solver_.time_s(), file);
}

/// The air's cell fields, where the air's grid is the output grid (Fig. 10, 11).
void Run::append_air_fields(std::vector<GridArray>& arrays) const {
  const GrainAirExchange& exchange = *sim_.exchange();
  const AirGrid air = exchange.grid();
  const GridSpec& grid = sim_.output_grid();
  if (air.cells != grid.cells || std::abs(air.cell_size_m - grid.cell_size_m) > 1e-12 * grid.cell_size_m) {
    spdlog::warn("output.grid differs from the air's grid: the grid files hold no air fields");
    return;
  }
  const AirSolver& solver = exchange.air();
  const std::size_t n = grid.count();
  const auto vector_field = [&](const char* name, std::array<std::span<const double>, 3> v) {
    GridArray a{name, 3, std::vector<double>(3 * n)};
    for (std::size_t c = 0; c < n; ++c)
      for (int k = 0; k < 3; ++k) a.values[3 * c + k] = v[k][c];
    arrays.push_back(std::move(a));
  };
  const auto scalar_field = [&](const char* name, std::span<const double> v) {
    arrays.push_back(GridArray{name, 1, std::vector<double>(v.begin(), v.end())});
  };
  vector_field("air_velocity_m_per_s", solver.velocity_m_per_s());
  scalar_field("air_pressure_Pa", solver.pressure_Pa());
  vector_field("drag_on_grains_N_per_m3", solver.drag_on_grains_N_per_m3());
  scalar_field("deposited_solid_fraction", exchange.solid_fraction());
  scalar_field("exchange_coefficient_kg_per_m3_s", exchange.exchange_coefficient_kg_per_m3_s());
}

void Run::write_checkpoint_file(const fs::path& file) {
  write_checkpoint(file, solver_.store(), sim_.checkpoint_info());
  // The run goes on from freshly built neighbour lists, exactly as one continued from
  // this checkpoint does: that is what makes the two agree bit for bit.
  solver_.invalidate_neighbours();
  spdlog::info("checkpoint {} at t = {:.6f} s", file.string(), solver_.time_s());
}

int Run::finish(int code, const std::string& status) {
  summary_["status"] = status;
  add_run_summary(solver_, sim_.exchange(), wall_force_, down_, weight_N_, summary_);
  sim_.observers().add_summaries(sim_.observer_view(), summary_);
  std::ofstream(out_dir_ / "summary.json") << summary_.dump(2) << '\n';
  spdlog::info("{}: t = {:.6f} s after {} steps; summary in {}", status, solver_.time_s(), solver_.step_count(),
               (out_dir_ / "summary.json").string());
  return code;
}

}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}
bool interrupt_requested() { return g_interrupt.load(); }

int run(Simulation& simulation, const RunOptions& options) {
  const int threads = simulation.config()["run"]["threads"].get<int>();
  if (threads > 0) omp_set_num_threads(threads);
  Run run(simulation, options);
  return run.execute();
}

}  // namespace grainflow
