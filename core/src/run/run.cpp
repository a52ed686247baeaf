#include "run.hpp"

#include "input_error.hpp"
#include "json_reader.hpp"
#include "output.hpp"
#include "output_file.hpp"
#include "output_schedule.hpp"
#include "progress.hpp"
#include "replicate.hpp"
#include "sampler.hpp"
#include "sph_settings.hpp"
#include "summary.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <iostream>

#include <unistd.h>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::atomic<int> g_interrupts{0};

extern "C" void on_interrupt(int) { g_interrupts.fetch_add(1); }

std::string utc_now() {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return text;
}

/// What a run writes into its folder (and --overwrite clears).
constexpr const char* kRunOutputs[] = {"run.json",  "summary.json", "series.csv",      "settle.csv",     "grainflow.log",
                                       "particles.pvd", "settle.pvd", "grids.pvd",     "settled.chk",    "final.chk",
                                       "interrupted.chk", "snapshots", "grids",        "checkpoints"};

std::vector<fs::path> earlier_run_outputs(const fs::path& folder) {
  std::error_code ec;
  std::vector<fs::path> present;
  for (const char* name : kRunOutputs)
    if (fs::exists(folder / name, ec)) present.push_back(folder / name);
  return present;
}

/// Where the output folder was named, for the messages: --out, or the case's key.
std::string output_folder_named_by(const ResolvedCase& resolved, const RunOptions& options) {
  return options.output_directory.empty() ? resolved.source + ": /output/directory" : "--out";
}

/// The case of a run.json, for comparing runs: what may differ between a run and its
/// continuation (the end time, --until) left out, and what does not change results.
json comparable_case(json config) {
  config = results_relevant_case(std::move(config));
  if (config.contains("run")) config["run"].erase("end_time_s");
  return config;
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
  void make_output_folder() const;
  void clear_earlier_outputs() const;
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
  /// On many ranks: each rank's piece and rank 0's PVTU over them; returns the PVTU's path.
  std::string write_snapshot_pieces(const std::string& file);
  /// A snapshot's derived arrays (packing fraction, speed) for `store`'s particles.
  std::vector<ExtraArray> snapshot_extras(const ParticleStore& store) const;
  void write_grid(std::size_t index);
  void append_air_fields(std::vector<GridArray>& arrays) const;
  void write_checkpoint_file(const fs::path& file);
  /// On many ranks: each rank's particles in a piece of its own (checkpoint.hpp).
  void write_checkpoint_in_pieces(const fs::path& file, CheckpointInfo info);
  /// What a checkpoint keeps of the run loop, and where a continued run takes it back.
  json run_state() const;
  void restore_run_state(const json& state);
  double vertical_ratio(const Eigen::Vector3d& force) const { return force.dot(down_) / weight_N_; }

  Simulation& sim_;
  SphSolver& solver_;
  const json& c_;
  const RunOptions& options_;
  fs::path out_dir_;
  std::shared_ptr<spdlog::sinks::sink> file_sink_;
  PvdCollection pvd_, settle_pvd_, grid_pvd_;
  bool continuing_ = false;  ///< from a checkpoint of the run proper once begun: the folder's earlier output is kept
  bool resume_settling_ = false;  ///< from a checkpoint taken while settling: settling goes on
  bool settling_ = false;         ///< in the settling phase now (what a checkpoint records)
  json restored_run_state_ = json::object();  ///< the checkpoint's run state, if continued
  /// Settling's schedule and stillness clock (kept in its checkpoints).
  double quiet_since_s_ = 0, next_settle_row_s_ = 0, next_settle_snapshot_s_ = 0;
  TrailingAverage wall_force_;
  double series_interval_ = 0, snapshot_interval_ = 0, progress_interval_ = 0;
  double end_time_ = 0, weight_N_ = 0;
  Eigen::Vector3d down_;
  int snapshot_index_ = 0, settle_index_ = 0;
  double run_wall_start_ = 0;  ///< omp_get_wtime() at the start of the time loop (0 before)
  fs::path last_checkpoint_;   ///< the last checkpoint written whole, if any
  double interrupt_wall_s_ = -1;  ///< omp_get_wtime() at the first interrupt (-1: none yet)
  static constexpr double kInterruptGrace_s = 5;
  double last_log_flush_s_ = 0;  ///< omp_get_wtime() of the last flush of the log
  static constexpr double kLogFlush_s = 2;
  bool run_started_ = false;  ///< the run proper has written its start (its first row and snapshot)
  json summary_;
};

Run::Run(Simulation& simulation, const RunOptions& options)
    : sim_(simulation),
      solver_(simulation.solver()),
      c_(simulation.config()),
      options_(options),
      out_dir_(run_output_folder(simulation.resolved(), options)),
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
    resume_settling_ = info.phase == "settling";
    restored_run_state_ = info.run_state;
    spdlog::info("continuing {} from {} at t = {:.6f} s (step {})", resume_settling_ ? "to settle" : "the run",
                 options_.from_checkpoint.string(), info.clock.time_s, info.clock.steps);
  } else {
    sim_.refuse_unrunnable_start();
    const ArtificialViscosityEstimate viscosity = sim_.artificial_viscosity_estimate();
    if (viscosity.dominates_dense_flow)
      spdlog::warn("{}", viscosity.text);
    else
      spdlog::info("{}", viscosity.text);
  }
  prepare_output();
  summary_["stabilisation"] = stabilisation_name(solver_.settings().stabilisation);
  summary_["particles"] = solver_.communicator().sum(solver_.store().size());
  summary_["mass_kg"] = solver_.total_mass_kg();
  summary_["weight_N"] = weight_N_;
  summary_["threads"] = omp_get_max_threads();
  spdlog::info("grainflow {} ({}), case {}, {} particles, {} threads{}", GRAINFLOW_VERSION, git_revision(),
               sim_.resolved().file.string(), summary_["particles"].get<std::size_t>(), omp_get_max_threads(),
               solver_.communicator().distributed() ? fmt::format(" on each of {} ranks", solver_.communicator().size())
                                                    : std::string());
  sim_.warn_unoptimised_plugins();  // here, where the run's log file receives it
  try {
    if (options_.from_checkpoint.empty()) {
      write_snapshot("snapshots/initial.vtu");
      if (!c_["run"]["settle"]["enabled"].get<bool>()) sim_.start_measurements();
      else if (const int code = settle(); code != exit_ok) return code;
    } else if (resume_settling_) {
      if (const int code = settle(); code != exit_ok) return code;
    }
    if (!continuing_) perturb_at_start();
    return run_to_end();
  } catch (const InstabilityError& e) {
    spdlog::error("{}", e.what());
    summary_["diagnosis"] = e.what();
    if (run_wall_start_ > 0) summary_["run_wall_time_s"] = omp_get_wtime() - run_wall_start_;
    write_snapshot("snapshots/failed.vtu");
    return finish(exit_failed, "unstable");
  } catch (const OutputError& e) {
    // A full disk, a file-size limit: stop, say which file and why, keep the last good
    // checkpoint (a checkpoint that failed left no partial file).
    const std::string why = fmt::format("{}; the run stopped at t = {:.6f} s (step {}); {}", e.what(), solver_.time_s(),
                                        solver_.step_count(),
                                        last_checkpoint_.empty() ? std::string("it wrote no checkpoint")
                                                                 : "its last checkpoint is " + last_checkpoint_.string());
    spdlog::error("{}", why);
    spdlog::default_logger()->flush();
    std::cerr << "grainflow: error: " << why << "\n";  // the log is on stdout, which a script may not show
    // On many ranks only rank 0 writes, so only it meets this: the others would wait for it
    // in their next collective (the summary's sums among them), so all end here.
    if (solver_.communicator().distributed()) solver_.communicator().abort(exit_output);
    summary_["diagnosis"] = e.what();
    try {
      finish(exit_output, "output failed");
    } catch (const OutputError&) {  // the summary cannot be written either: the log has said it
    }
    return exit_output;
  }
}

void Run::prepare_output() {
  refuse_another_runs_folder(sim_.resolved(), options_);  // again: the folder may have changed since main's check
  if (options_.overwrite && writes_files()) clear_earlier_outputs();
  make_output_folder();
  // A continued run keeps what its folder already holds from before the checkpoint's time
  // (the run it came from, if the folder is that run's): the log, the series rows
  // (run_to_end()) and the snapshot collections' entries. A checkpoint of the run proper continues it (settled.chk, taken before the run proper
  // began, starts a run afresh from t = 0); one from before the run state was kept
  // continues where its time is past 0.
  continuing_ = !options_.from_checkpoint.empty() && !resume_settling_ &&
                restored_run_state_.value("run_started", solver_.time_s() > 0);
  if (!options_.from_checkpoint.empty()) restore_run_state(restored_run_state_);
  if (writes_files()) {
    file_sink_ = std::make_shared<spdlog::sinks::basic_file_sink_mt>((out_dir_ / "grainflow.log").string(),
                                                                     !continuing_ && !resume_settling_);
    spdlog::default_logger()->sinks().push_back(file_sink_);
  }
  // The log reaches the file at once for a warning, else every kLogFlush_s while stepping
  // (advance()) and at every checkpoint: a killed run keeps its log. (On this thread: a
  // flushing thread would race the sinks' list, which a Run changes.)
  spdlog::default_logger()->flush_on(spdlog::level::warn);
  write_run_info();
}

void Run::clear_earlier_outputs() const {
  const std::vector<fs::path> present = earlier_run_outputs(out_dir_);
  if (present.empty()) return;
  std::error_code ec;
  for (const fs::path& p : present) fs::remove_all(p, ec);
  if (ec)
    throw InputError(fmt::format("{}: --overwrite could not clear {}: {}", output_folder_named_by(sim_.resolved(), options_),
                                 out_dir_.string(), ec.message()));
  spdlog::info("--overwrite: cleared the outputs of the run before in {}", out_dir_.string());
}

/// The output folder made (and checked writable) before anything is written into it; a
/// folder that cannot be is bad input.
void Run::make_output_folder() const {
  const std::string named_by = output_folder_named_by(sim_.resolved(), options_);
  std::error_code ec;
  fs::create_directories(out_dir_ / "snapshots", ec);
  if (!ec && ::access(out_dir_.c_str(), W_OK) != 0) ec = std::error_code(errno, std::generic_category());
  if (ec)
    throw InputError(fmt::format("{}: expected a folder that can be made and written, found \"{}\" ({})", named_by,
                                 bounded_excerpt(out_dir_.string(), 200), ec.message()));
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
  run_info["opened_libraries"] = sim_.resolved().opened_libraries;
  json case_copy = c_;
  case_copy["run"]["end_time_s"] = end_time_;
  run_info["case"] = case_copy;
  write_file_atomically(out_dir_ / "run.json", run_info.dump(2) + '\n');
}

template <class Done, class Observe, class Extra>
bool Run::advance(Progress& progress, Done done, Observe observe, Extra extra) {
  while (!done()) {
    // An interrupt stops the run where the next step would rebuild the neighbour lists
    // anyway, so that the run continued from interrupted.chk takes the steps the
    // uninterrupted run takes, bit for bit. A still bed rebuilds rarely: after
    // kInterruptGrace_s of wall time it stops where it is (its continuation then differs from
    // the uninterrupted run in the last bits); a second interrupt stops at once.
    // On many ranks every rank stops at the same step: the decisions are collective.
    const Communicator& ranks = solver_.communicator();
    if (ranks.any(interrupt_requested())) {
      if (interrupt_wall_s_ < 0) {
        interrupt_wall_s_ = omp_get_wtime();
        spdlog::info("interrupted: stopping at the next rebuild of the neighbour lists, within {} s "
                     "(interrupt again to stop at once)",
                     kInterruptGrace_s);
      }
      const bool at_rebuild = solver_.next_step_rebuilds_neighbours();
      if (ranks.any(at_rebuild || g_interrupts.load() >= 2 || omp_get_wtime() - interrupt_wall_s_ > kInterruptGrace_s)) {
        if (!at_rebuild)
          spdlog::warn("stopped between rebuilds of the neighbour lists: a run continued from interrupted.chk "
                       "will differ from an uninterrupted one in the last bits");
        progress.finish();
        return false;
      }
    }
    const double dt = sim_.step();
    wall_force_.add(dt, solver_.total_wall_force_N());
    observe(dt);
    progress.update(solver_.time_s(), solver_.step_count(), dt, extra());
    if (const double now = omp_get_wtime(); now - last_log_flush_s_ > kLogFlush_s) {
      spdlog::default_logger()->flush();
      last_log_flush_s_ = now;
    }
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
  // A settling continued from its interrupted.chk goes on with its rows, snapshots and clocks.
  CsvSeries series(out_dir_ / "settle.csv",
                   {"t_settle_s", "kinetic_energy_J", "max_speed_m_per_s", "wall_force_over_weight",
                    "courant_time_step_s"},
                   resume_settling_ ? std::optional<double>(solver_.time_s()) : std::nullopt);
  if (!resume_settling_) next_settle_snapshot_s_ = snapshot_interval_;
  settling_ = true;
  Progress progress("settling", 0, 0, progress_interval_);
  const double wall_start = omp_get_wtime();
  double vmax = 0;
  bool settled = false, gave_up = false;
  const bool completed = advance(
      progress, [&] { return settled || gave_up; },
      [&](double dt) {
        const double t = solver_.time_s();
        vmax = solver_.max_speed_m_per_s();
        if (vmax >= threshold) quiet_since_s_ = t;
        if (t >= next_settle_row_s_) {
          series.add_row({t, solver_.kinetic_energy_J(), vmax, vertical_ratio(solver_.total_wall_force_N()), dt});
          next_settle_row_s_ += series_interval_;
        }
        if (snapshot_interval_ > 0 && t >= next_settle_snapshot_s_) {
          write_snapshot("settle");
          next_settle_snapshot_s_ += snapshot_interval_;
        }
        settled = t >= min_time && t - quiet_since_s_ >= hold;
        gave_up = !settled && t >= max_time;
      },
      [&] { return fmt::format("max speed {:.3g} mm/s", 1e3 * vmax); });
  summary_["settle"] = {{"settled", settled}, {"time_s", solver_.time_s()}, {"steps", solver_.step_count()},
                        {"wall_time_s", omp_get_wtime() - wall_start},
                        {"force_balance_error", std::abs(vertical_ratio(wall_force_.mean()) - 1.0)}};
  if (!completed) {
    write_snapshot("snapshots/interrupted.vtu");
    write_checkpoint_file(out_dir_ / "interrupted.chk");
    return finish(exit_interrupted, "interrupted while settling");
  }
  // Why it gave up: still too fast, or below the threshold for less than the hold time.
  const auto unsettled_reason = [&] {
    if (vmax >= threshold)
      return fmt::format("the largest speed is still {:.3g} mm/s (threshold {:.3g} mm/s)", 1e3 * vmax, 1e3 * threshold);
    return fmt::format("the largest speed, {:.3g} mm/s, has stayed below the threshold {:.3g} mm/s for only the last "
                       "{:.3g} ms of the {:.3g} ms it must hold (run.settle.hold_time_s)",
                       1e3 * vmax, 1e3 * threshold, 1e3 * (solver_.time_s() - quiet_since_s_), 1e3 * hold);
  };
  if (gave_up && settle["on_timeout"] == "continue") {
    spdlog::warn("the bed has not settled in {} s: {}; going on as run.settle.on_timeout says", max_time,
                 unsettled_reason());
  } else if (gave_up) {
    write_snapshot("snapshots/unsettled.vtu");
    spdlog::error("the bed did not settle in {} s: {}; raise run.settle.max_time_s or look at snapshots/unsettled.vtu",
                  max_time, unsettled_reason());
    return finish(exit_failed, "not settled");
  }
  spdlog::info("settled after {:.4f} s of simulated time ({} steps, {:.1f} s of wall time)", solver_.time_s(),
               solver_.step_count(), omp_get_wtime() - wall_start);
  solver_.set_velocity_damping_time_s(0);
  settling_ = false;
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
  // On one rank keyed by the place in the store, as always (the same bits); on many ranks by
  // the particle's id, since the places are each rank's: another draw of the same seed.
  const bool by_id = solver_.communicator().distributed();
  perturb_velocities(solver_.particle_view(), seed, velocity, sim_.context().dimensions,
                     by_id ? solver_.store().component(solver_.fields().particle_id, 0) : nullptr);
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
  // The state at the start: a continued run's start is no time of the schedule (its rows
  // and snapshots up to there are the run's it continues).
  if (!continuing_) {
    solver_.evaluate_diagnostics_of_state();
    write_snapshot("");
    write_row(series);
  }
  run_started_ = true;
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
  if (!completed) {  // the state where it stopped, outside the run's collection of snapshots
    write_snapshot("snapshots/interrupted.vtu");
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

std::vector<ExtraArray> Run::snapshot_extras(const ParticleStore& store) const {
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
  return {packing, speed};
}

void Run::write_snapshot(const std::string& name) {
  const std::string file = name.empty()       ? fmt::format("snapshots/particles_{:06d}.vtu", snapshot_index_++)
                           : name == "settle" ? fmt::format("snapshots/settle_{:06d}.vtu", settle_index_++)
                                              : name;
  const auto& f = solver_.fields();
  const bool series = name.empty() || name == "settle";
  std::string listed = file;
  if (series && solver_.communicator().distributed()) {
    listed = write_snapshot_pieces(file);
  } else {
    ParticleStore gathered;
    const ParticleStore& store = solver_.particles_of_all_ranks(gathered);
    write_particles_vtu(out_dir_ / file, store, f.position, snapshot_extras(store));
  }
  if (name.empty()) pvd_.add(solver_.time_s(), listed);
  if (name == "settle") settle_pvd_.add(solver_.time_s(), listed);
}

std::string Run::write_snapshot_pieces(const std::string& file) {
  // snapshots/particles_000002.vtu -> snapshots/particles_000002.pvtu over
  // snapshots/particles_000002/rank_00000.vtu, ... (ParaView's parallel files: each rank
  // writes its own particles; rank 0 the file that lists them, once every piece is written).
  const Communicator& comm = solver_.communicator();
  const fs::path vtu(file);
  const std::string stem = vtu.stem().string();
  const fs::path pieces_folder = vtu.parent_path() / stem;
  if (std::error_code error; !fs::create_directories(out_dir_ / pieces_folder, error) && error)
    throw OutputError(fmt::format("cannot write {}: creating the folder failed: {}", (out_dir_ / pieces_folder).string(),
                                  error.message()));
  const auto piece_of = [&](int rank) { return fmt::format("{}/rank_{:05d}.vtu", stem, rank); };
  const ParticleStore& own = solver_.store();
  const std::vector<ExtraArray> extras = snapshot_extras(own);
  write_particles_vtu_piece(out_dir_ / vtu.parent_path() / piece_of(comm.rank()), own, solver_.fields().position, extras);
  comm.sum(0.0);  // every piece is whole before the parallel file names it
  std::vector<std::string> pieces;
  for (int r = 0; r < comm.size(); ++r) pieces.push_back(piece_of(r));
  const std::string listed = (vtu.parent_path() / (stem + ".pvtu")).string();
  write_particles_pvtu(out_dir_ / listed, pieces, own, solver_.fields().position, extras);
  return listed;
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

json Run::run_state() const {
  json state = {{"wall_force_average", wall_force_.save()},
                {"snapshots", pvd_.entries_json()},
                {"snapshot_index", snapshot_index_},
                {"grids", grid_pvd_.entries_json()},
                {"settle_snapshots", settle_pvd_.entries_json()},
                {"settle_snapshot_index", settle_index_},
                {"neighbour_rebuilds", solver_.neighbour_rebuilds()},
                {"run_started", run_started_}};
  if (summary_.contains("settle")) {  // without its wall time: checkpoints hold no wall times
    state["settle_summary"] = summary_["settle"];
    state["settle_summary"].erase("wall_time_s");
  }
  if (settling_)
    state["settling"] = {{"quiet_since_s", quiet_since_s_},
                         {"next_row_s", next_settle_row_s_},
                         {"next_snapshot_s", next_settle_snapshot_s_}};
  return state;
}

/// A run from a checkpoint takes back the run loop's state (a branch from settled.chk its
/// averages and counters too, so that it equals the run that settled); the collections keep
/// the entries whose files are in this folder, and new snapshots are numbered after every
/// one the run had written, so that none is overwritten. A checkpoint written before the
/// run state was kept has none: a continued run's collections then come from the folder's
/// files.
void Run::restore_run_state(const json& state) {
  if (!state.contains("snapshots")) {
    if (continuing_)
      for (PvdCollection* collection : {&pvd_, &grid_pvd_}) collection->keep_entries_until(solver_.time_s());
    snapshot_index_ = int(pvd_.size());
    return;
  }
  wall_force_.restore(state.at("wall_force_average").get<std::vector<double>>());
  pvd_.keep_existing_entries(state.at("snapshots"));
  grid_pvd_.keep_existing_entries(state.at("grids"));
  settle_pvd_.keep_existing_entries(state.at("settle_snapshots"));
  snapshot_index_ = state.at("snapshot_index").get<int>();
  settle_index_ = state.at("settle_snapshot_index").get<int>();
  solver_.set_neighbour_rebuilds(state.at("neighbour_rebuilds").get<std::size_t>());
  if (state.contains("settle_summary")) summary_["settle"] = state["settle_summary"];
  if (state.contains("settling")) {
    const json& settling = state["settling"];
    quiet_since_s_ = settling.at("quiet_since_s");
    next_settle_row_s_ = settling.at("next_row_s");
    next_settle_snapshot_s_ = settling.at("next_snapshot_s");
  }
}

void Run::write_checkpoint_file(const fs::path& file) {
  CheckpointInfo info = sim_.checkpoint_info();
  info.phase = settling_ ? "settling" : "running";
  info.run_state = run_state();
  if (solver_.communicator().distributed()) {
    write_checkpoint_in_pieces(file, info);
  } else {
    write_checkpoint(file, solver_.store(), info);
    // The pieces of an earlier checkpoint of this name on many ranks, which this one replaces.
    fs::remove_all(file.parent_path() / piece_file(file, 0).parent_path());
  }
  last_checkpoint_ = file;
  spdlog::default_logger()->flush();
  // The run goes on from freshly built neighbour lists, exactly as one continued from
  // this checkpoint does: that is what makes the two agree bit for bit.
  solver_.invalidate_neighbours();
  spdlog::info("checkpoint {} at t = {:.6f} s", file.string(), solver_.time_s());
}

void Run::write_checkpoint_in_pieces(const fs::path& file, CheckpointInfo info) {
  // Each rank writes its own particles as a checkpoint of its own, which the file lists with
  // each piece's particles and checksum (what is whole before rank 0 names it).
  const Communicator& comm = solver_.communicator();
  CheckpointInfo own = info;
  own.air_state.clear();  // the file's alone, with the clock's, the observers' and the run's
  own.observers = json::object();
  own.run_state = json::object();
  const std::string bytes = checkpoint_bytes(solver_.store(), own);
  fs::create_directories(file.parent_path() / piece_file(file, 0).parent_path());
  write_own_file_atomically(file.parent_path() / piece_file(file, comm.rank()), bytes, /*durable=*/true);
  const std::uint64_t checksum = stored_checksum(bytes);
  // The count and the checksum's two 32-bit halves, each exact in a double.
  const double mine[3] = {double(solver_.store().size()), double(checksum >> 32), double(checksum & 0xffffffffu)};
  const std::vector<double> all = comm.gather_all(mine);
  for (int r = 0; r < comm.size(); ++r)
    info.pieces.push_back({{"file", piece_file(file, r).generic_string()},
                           {"particles", std::size_t(all[3 * std::size_t(r)])},
                           {"checksum", std::uint64_t(all[3 * std::size_t(r) + 1]) << 32 |
                                            std::uint64_t(all[3 * std::size_t(r) + 2])}});
  write_checkpoint(file, solver_.store().same_fields(), info);
  // The pieces of an earlier checkpoint of this name on more ranks, which this one does not list.
  for (int r = comm.size(); writes_files() && fs::exists(file.parent_path() / piece_file(file, r)); ++r)
    fs::remove(file.parent_path() / piece_file(file, r));
}

int Run::finish(int code, const std::string& status) {
  summary_["status"] = status;
  add_run_summary(solver_, sim_.exchange(), wall_force_, down_, weight_N_, summary_);
  sim_.observers().add_summaries(sim_.observer_view(), summary_);
  write_file_atomically(out_dir_ / "summary.json", summary_.dump(2) + '\n');
  spdlog::info("{}: t = {:.6f} s after {} steps; summary in {}", status, solver_.time_s(), solver_.step_count(),
               (out_dir_ / "summary.json").string());
  return code;
}

}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}
bool interrupt_requested() { return g_interrupts.load() > 0; }

fs::path run_output_folder(const ResolvedCase& resolved, const RunOptions& options) {
  return options.output_directory.empty() ? fs::path(resolved.config["output"]["directory"].get<std::string>())
                                          : options.output_directory;
}

bool checkpoint_of_run_folder(const fs::path& checkpoint, const fs::path& run_folder) {
  std::error_code checkpoint_error, folder_error;
  const fs::path holder = fs::weakly_canonical(checkpoint, checkpoint_error).parent_path();
  const fs::path folder = fs::weakly_canonical(run_folder, folder_error);
  if (checkpoint_error || folder_error) return false;
  return holder == folder || (holder.filename() == "checkpoints" && holder.parent_path() == folder);
}

namespace {
void refuse_another_runs_folder_here(const ResolvedCase& resolved, const RunOptions& options);
}  // namespace

void refuse_another_runs_folder(const ResolvedCase& resolved, const RunOptions& options) {
  // On many ranks rank 0 looks and every rank refuses alike: the others would find the
  // folder rank 0 has begun.
  const Communicator world = Communicator::world();
  std::string refusal;
  if (world.rank() == 0) try {
      refuse_another_runs_folder_here(resolved, options);
    } catch (const InputError& e) {
      refusal = e.what();
    }
  refusal = world.broadcast(refusal, 0);
  if (!refusal.empty()) throw InputError(refusal);
}

namespace {
void refuse_another_runs_folder_here(const ResolvedCase& resolved, const RunOptions& options) {
  const fs::path out_dir = run_output_folder(resolved, options);
  const std::vector<fs::path> present = earlier_run_outputs(out_dir);
  if (present.empty() || options.overwrite) return;
  const bool from_this_folder = !options.from_checkpoint.empty() && checkpoint_of_run_folder(options.from_checkpoint, out_dir);
  std::string recorded_case = "no run.json";
  if (fs::exists(out_dir / "run.json")) {
    try {
      const json earlier = read_json_file(out_dir / "run.json");
      if (from_this_folder && comparable_case(earlier.at("case")) == comparable_case(resolved.config)) return;  // its continuation
      recorded_case = "run.json of " + bounded_excerpt(earlier.at("grainflow").value("case_file", "?"), 200) +
                      (from_this_folder ? ", another resolved case" : "");
    } catch (const std::exception& e) {
      recorded_case = fmt::format("a run.json that cannot be read ({})", bounded_excerpt(e.what(), 200));
    }
  }
  throw InputError(fmt::format(
      "{}: expected a folder without another run's outputs, found them in {} ({}; {}): --overwrite clears them; "
      "--from {} continues that run",
      output_folder_named_by(resolved, options), bounded_excerpt(out_dir.string(), 200), recorded_case,
      present.front().filename().string(), (out_dir / "interrupted.chk").string()));
}
}  // namespace

int run(Simulation& simulation, const RunOptions& options) {
  const int threads = simulation.config()["run"]["threads"].get<int>();
  if (threads > 0) omp_set_num_threads(threads);
  Run run(simulation, options);
  return run.execute();
}

}  // namespace grainflow
