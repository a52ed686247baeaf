#include "simulation.hpp"

#include "bed.hpp"
#include "geometry_builder.hpp"
#include "input_error.hpp"
#include "checkpoint.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "sampler.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <deque>
#include <fstream>
#include <limits>

extern "C" const char* grainflow_git_revision;

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::atomic<bool> g_interrupt{false};

extern "C" void on_interrupt(int) { g_interrupt.store(true); }

Eigen::Vector3d vector3(const json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

template <class Interface>
ModelPtr<Interface> create_model(const ModelChoice& choice, const ModelContext& context, const std::string& source) {
  const PluginManifest* m = choice.plugin->manifest;
  try {
    return ModelPtr<Interface>(static_cast<Interface*>(m->create(context, choice.parameters)),
                               ModelDeleter<Interface>{m->destroy});
  } catch (const ParameterError& e) {
    throw InputError(fmt::format("{}: {}/parameters{}: {}", source, choice.json_path, e.path(), e.what()));
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: {}: the {} plugin \"{}\" refused its parameters: {}", source, choice.json_path,
                                 kind_name(m->kind), m->name, e.what()));
  }
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return text;
}

/// Time average of a signal over the last `window_s` of simulated time.
class TrailingAverage {
 public:
  explicit TrailingAverage(double window_s) : window_s_(window_s) {}
  void add(double dt, const Eigen::Vector3d& value) {
    samples_.emplace_back(dt, value);
    total_dt_ += dt;
    while (samples_.size() > 1 && total_dt_ - samples_.front().first >= window_s_) {
      total_dt_ -= samples_.front().first;
      samples_.pop_front();
    }
  }
  Eigen::Vector3d mean() const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& [dt, v] : samples_) sum += dt * v;
    return total_dt_ > 0 ? Eigen::Vector3d(sum / total_dt_) : sum;
  }
  double span_s() const { return total_dt_; }

 private:
  double window_s_;
  double total_dt_ = 0;
  std::deque<std::pair<double, Eigen::Vector3d>> samples_;
};

}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}
bool interrupt_requested() { return g_interrupt.load(); }
const char* git_revision() { return grainflow_git_revision; }

Simulation::Simulation(const ResolvedCase& resolved) : resolved_(resolved) {
  const json& c = resolved_.config;
  const std::string& source = resolved_.source;
  geometry_ = build_geometry(c["geometry"], c["dimensions"].get<int>(), source);
  const Eigen::Vector3d lower = geometry_.domain_min_m, upper = geometry_.domain_max_m;
  const json& bed = c["bed"];
  const double spacing = bed["spacing_m"];
  const double packing = bed["packing_fraction"];
  // 2-D (docs/model.md section 9): one layer of particles on the mid-plane y, each standing
  // for the domain's whole depth.
  const int dimensions = c["dimensions"];
  const double slab_depth_m = upper[1] - lower[1];
  if (dimensions == 2) {
    const Eigen::Vector3d g = vector3(c["gravity_m_per_s2"]);
    if (g[1] != 0)
      throw InputError(fmt::format("{}: /gravity_m_per_s2/1: expected 0 with \"dimensions\": 2 (the plane x-z), "
                                   "found {} m/s^2",
                                   source, g[1]));
    if (c["sph"]["deformation_gradient"] == "half_sphere")
      throw InputError(fmt::format("{}: /sph/deformation_gradient: expected \"rate_integration\" with "
                                   "\"dimensions\": 2 (the half-sphere estimator of Appendix A is three-dimensional), "
                                   "found \"half_sphere\"",
                                   source));
  }

  const double rho_p = c["material"]["particle_density_kg_per_m3"];
  context_.dimensions = dimensions;
  context_.particle_diameter_m = c["material"]["particle_diameter_m"];
  context_.particle_density_kg_per_m3 = rho_p;
  context_.gravity_m_per_s2 = vector3(c["gravity_m_per_s2"]);
  context_.geometry = &geometry_;
  context_.initial_spacing_m = spacing;
  context_.initial_bulk_density_kg_per_m3 = packing * rho_p;
  context_.log_info = [](std::string_view m) { spdlog::info("{}", m); };
  context_.log_warning = [](std::string_view m) { spdlog::warn("{}", m); };
  law_ = create_model<ConstitutiveLaw>(resolved_.constitutive, context_, source);
  boundary_ = create_model<Boundary>(resolved_.boundary, context_, source);
  if (bool(resolved_.drag) != bool(resolved_.air))
    throw InputError(fmt::format("{}: {}: expected a {} model too (the air and the drag come together; both absent is a "
                                 "vacuum), found none",
                                 source, resolved_.air ? "/drag" : "/air", resolved_.air ? "drag" : "air"));
  if (resolved_.air) {
    drag_ = create_model<DragLaw>(*resolved_.drag, context_, source);
    air_ = create_model<AirSolver>(*resolved_.air, context_, source);
  }

  const json& sph = c["sph"];
  SphSettings s;
  s.particle_density_kg_per_m3 = rho_p;
  s.dimensions = dimensions;
  s.slab_depth_m = slab_depth_m;
  s.particle_mass_kg = packing * rho_p * spacing * spacing * (dimensions == 2 ? slab_depth_m : spacing);
  s.lattice_spacing_m = spacing;
  s.gravity_m_per_s2 = context_.gravity_m_per_s2;
  s.domain_min_m = lower;
  s.domain_max_m = upper;
  s.courant_number = sph["courant_number"];
  s.force_time_step_factor = sph["force_time_step_factor"];
  s.artificial_viscosity_alpha = sph["artificial_viscosity_alpha"];
  s.artificial_viscosity_beta = sph["artificial_viscosity_beta"];
  s.deformation_gradient = sph["deformation_gradient"] == "half_sphere" ? DeformationGradientMethod::half_sphere
                                                                        : DeformationGradientMethod::rate_integration;
  s.integrator = sph["integrator"] == "leapfrog" ? Integrator::leapfrog : Integrator::midpoint_rk2;
  s.half_sphere_radius_factor = sph["half_sphere_radius_factor"];
  s.velocity_gradient_correction = sph["velocity_gradient_correction"];
  s.smoothing_length_min_factor = sph["smoothing_length_min_factor"];
  s.smoothing_length_max_factor = sph["smoothing_length_max_factor"];
  s.neighbour_skin_factor = sph["neighbour_skin_factor"];
  try {
    solver_ = std::make_unique<SphSolver>(s, *law_, *boundary_, store_);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: /constitutive: {}", source, e.what()));
  }

  if (air_) exchange_ = std::make_unique<GrainAirExchange>(*air_, *drag_, *boundary_, context_);
  const json& events = c["run"]["events"];
  for (std::size_t e = 0; e < events.size(); ++e) {
    const std::string wall = events[e]["remove_wall"];
    const int patch = geometry_.find(wall);
    if (patch < 0 || !geometry_.patches[std::size_t(patch)].removable) {
      std::string names;
      for (const Patch& p : geometry_.patches)
        if (p.removable) names += (names.empty() ? "" : ", ") + p.name;
      throw InputError(fmt::format("{}: /run/events/{}/remove_wall: expected a removable patch of the geometry ({}), "
                                   "found \"{}\"",
                                   source, e, names.empty() ? "it has none" : "one of " + names, wall));
    }
    events_.push_back(Event{events[e]["time_s"].get<double>(), wall});
  }
  std::sort(events_.begin(), events_.end(), [](const Event& a, const Event& b) { return a.time_s < b.time_s; });

  const json& analysis = c["analysis"];
  const std::string outlet = analysis["outlet_wall"];
  if (!outlet.empty()) {
    const int patch = geometry_.find(outlet);
    if (patch < 0)
      throw InputError(fmt::format("{}: /analysis/outlet_wall: expected the name of a patch of the geometry, found "
                                   "\"{}\"",
                                   source, outlet));
    Eigen::Vector3d lo = geometry_.patches[std::size_t(patch)].vertices_m[0], hi = lo;
    for (const auto& v : geometry_.patches[std::size_t(patch)].vertices_m) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    if (lo[2] != hi[2])
      throw InputError(fmt::format("{}: /analysis/outlet_wall: expected a horizontal wall (the outlet plane), found "
                                   "\"{}\" spanning z = {} to {} m",
                                   source, outlet, lo[2], hi[2]));
    json config = analysis;
    config["outlet"] = {{"min_m", {lo[0], lo[1], lo[2]}}, {"max_m", {hi[0], hi[1], hi[2]}}};
    if (const std::string reference = analysis["vacuum_reference"]; !reference.empty())
      config["vacuum_reference"] = (fs::absolute(resolved_.file).parent_path() / reference).lexically_normal().string();
    config["gravity_m_per_s2"] = context_.gravity_m_per_s2.norm();
    analysis_ = std::make_unique<HopperAnalysis>(config, s.particle_mass_kg, rho_p, spacing, lower, upper);
  }

  const std::vector<Eigen::Vector3d> positions = bed_lattice(bed, geometry_, source);
  solver_->add_particles(positions, packing * rho_p);
}

json Simulation::plugins() const {
  json list = json::array();
  std::vector<const ModelChoice*> chosen = {&resolved_.constitutive, &resolved_.boundary};
  if (resolved_.drag) chosen.push_back(&*resolved_.drag);
  if (resolved_.air) chosen.push_back(&*resolved_.air);
  for (const ModelChoice* choice : chosen) {
    const PluginManifest* m = choice->plugin->manifest;
    list.push_back({{"kind", kind_name(m->kind)}, {"name", m->name}, {"version", m->version},
                    {"file", choice->plugin->file.string()}});
  }
  return list;
}

CheckpointInfo Simulation::restore(const fs::path& file) {
  std::vector<std::string> missing, ignored;
  const CheckpointInfo info = read_checkpoint(file, solver_->store(), missing, ignored);
  if (info.dimensions != solver_->settings().dimensions)
    throw InputError(fmt::format("{}: expected a checkpoint of a {}-D case, found one written by a {}-D case",
                                 file.string(), solver_->settings().dimensions, info.dimensions));
  if (std::abs(info.particle_mass_kg - solver_->settings().particle_mass_kg) > 1e-12 * info.particle_mass_kg)
    throw InputError(fmt::format("{}: expected particles of the case's mass {} kg (from its bed), found {} kg; the "
                                 "checkpoint was written for another bed",
                                 file.string(), solver_->settings().particle_mass_kg, info.particle_mass_kg));
  for (const auto& name : missing)
    spdlog::warn("{}: no field \"{}\" in the checkpoint; it starts from its initial value", file.string(), name);
  for (const auto& name : ignored)
    spdlog::warn("{}: the checkpoint's field \"{}\" is not used by this case", file.string(), name);
  if (info.plugins != plugins())
    spdlog::info("{}: written by the plugins {}; this run uses {}", file.string(), info.plugins.dump(),
                 plugins().dump());
  solver_->restore_clock_state(info.clock);
  for (const auto& wall : info.removed_walls) {
    const int patch = geometry_.find(wall);
    if (patch < 0 || !geometry_.patches[std::size_t(patch)].removable)
      throw InputError(fmt::format("{}: expected the removed patches to be removable patches of the case's geometry, "
                                   "found \"{}\"",
                                   file.string(), wall));
    remove_patch(std::size_t(patch));
    for (auto& e : events_)
      if (e.remove_wall == wall) e.done = true;
  }
  if (analysis_) {
    if (info.analysis.is_null()) analysis_->start(*solver_);
    else analysis_->restore(info.analysis);
  }
  // A vacuum's checkpoint starts the air at rest; an air run's goes on with its air.
  if (exchange_ && !info.air_state.empty()) exchange_->restore_state(info.air_state);
  else if (exchange_) exchange_->start_at(solver_->time_s());
  return info;
}

void Simulation::remove_patch(std::size_t patch) {
  geometry_.removed[patch] = true;
  boundary_->geometry_changed();
  if (air_) air_->geometry_changed();
  solver_->invalidate_neighbours();
}

double Simulation::step() {
  double max_dt = std::numeric_limits<double>::infinity();
  if (exchange_) {
    if (solver_->time_s() >= exchange_->next_exchange_time_s() - 1e-12)
      exchange_->exchange(*solver_, solver_->fields().air_acceleration);
    max_dt = exchange_->next_exchange_time_s() - solver_->time_s();
  }
  return solver_->step(max_dt);
}

Simulation::~Simulation() {
  exchange_.reset();  // before the models they refer to
  solver_.reset();
}

/// One run: its output folder, its files and their schedules, and the phases.
class Simulation::Run {
 public:
  Run(Simulation& simulation, const RunOptions& options)
      : sim_(simulation),
        solver_(*simulation.solver_),
        c_(simulation.resolved_.config),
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
    checkpoint_interval_ = out["checkpoint_interval_s"];
    progress_interval_ = out["progress_interval_s"];
    for (const auto& t : out["snapshot_times_s"]) snapshot_times_.push_back(t.get<double>());
    if (out["grid"]["enabled"].get<bool>())
      for (const auto& t : out["grid"]["times_s"]) grid_times_.push_back(t.get<double>());
    std::sort(snapshot_times_.begin(), snapshot_times_.end());
    std::sort(grid_times_.begin(), grid_times_.end());
    end_time_ = options.until_s ? *options.until_s : c_["run"]["end_time_s"].get<double>();
    const Eigen::Vector3d g = sim_.context_.gravity_m_per_s2;
    down_ = g.norm() > 0 ? Eigen::Vector3d(g.normalized()) : Eigen::Vector3d(0, 0, -1);
    weight_N_ = solver_.total_mass_kg() * g.norm();
    grid_.cell_size_m = out["grid"]["cell_size_m"];
    grid_.origin_m = sim_.geometry_.domain_min_m;
    for (int a = 0; a < 3; ++a)
      grid_.cells[a] = std::max(1, int(std::lround((sim_.geometry_.domain_max_m[a] - grid_.origin_m[a]) / grid_.cell_size_m)));
  }

  int execute() {
    // A checkpoint is read, and refused if damaged, before anything is written.
    if (!options_.from_checkpoint.empty()) restore(options_.from_checkpoint);
    prepare_output();
    summary_["particles"] = solver_.store().size();
    summary_["mass_kg"] = solver_.total_mass_kg();
    summary_["weight_N"] = weight_N_;
    summary_["threads"] = omp_get_max_threads();
    spdlog::info("grainflow {} ({}), case {}, {} particles, {} threads", GRAINFLOW_VERSION, git_revision(),
                 sim_.resolved_.file.string(), solver_.store().size(), omp_get_max_threads());
    try {
      if (options_.from_checkpoint.empty()) {
        write_snapshot("snapshots/initial.vtu");
        if (!c_["run"]["settle"]["enabled"].get<bool>()) {
          if (sim_.analysis_) sim_.analysis_->start(solver_);
        } else if (const int code = settle(); code != exit_ok) {
          return code;
        }
      }
      return run_to_end();
    } catch (const InstabilityError& e) {
      spdlog::error("{}", e.what());
      summary_["diagnosis"] = e.what();
      write_snapshot("snapshots/failed.vtu");
      return finish(exit_failed, "unstable");
    }
  }

 private:
  void prepare_output() {
    fs::create_directories(out_dir_ / "snapshots");
    // A run continued from a checkpoint taken after t = 0 keeps what its folder already holds
    // from before the checkpoint's time (the run it came from, if the folder is that run's):
    // the log, the series rows (run_to_end()) and the snapshot collections' entries.
    continuing_ = !options_.from_checkpoint.empty() && solver_.time_s() > 0;
    file_sink_ =
        std::make_shared<spdlog::sinks::basic_file_sink_mt>((out_dir_ / "grainflow.log").string(), !continuing_);
    if (continuing_) {
      for (PvdCollection* collection : {&pvd_, &grid_pvd_}) collection->keep_entries_until(solver_.time_s());
      snapshot_index_ = int(pvd_.size());  // new snapshot files after the kept ones
    }
    spdlog::default_logger()->sinks().push_back(file_sink_);
    json run_info;
    run_info["grainflow"] = {{"version", GRAINFLOW_VERSION},
                             {"git_revision", git_revision()},
                             {"plugin_abi_version", GRAINFLOW_PLUGIN_ABI_VERSION},
                             {"build_fingerprint", GRAINFLOW_BUILD_FINGERPRINT},
                             {"case_file", fs::absolute(sim_.resolved_.file).string()},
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

 public:
  ~Run() {
    if (file_sink_) {
      auto& sinks = spdlog::default_logger()->sinks();
      sinks.erase(std::remove(sinks.begin(), sinks.end(), file_sink_), sinks.end());
    }
  }

 private:
  double vertical_ratio(const Eigen::Vector3d& force) const { return force.dot(down_) / weight_N_; }

  /// Steps until `done()`; after each step `observe(dt)`. False if interrupted first.
  template <class Done, class Observe, class Extra>
  bool advance(Progress& progress, Done done, Observe observe, Extra extra) {
    while (!done()) {
      if (interrupt_requested()) {
        progress.finish();
        return false;
      }
      const double dt = sim_.step();
      wall_force_.add(dt, solver_.wall_force_N());
      observe(dt);
      progress.update(solver_.time_s(), solver_.step_count(), dt, extra());
    }
    progress.finish();
    return true;
  }

  /// Settling (section 3): from the lattice at rest, under gravity, gates closed, until the
  /// largest speed has stayed below the threshold for hold_time_s.
  int settle() {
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
            series.add_row({t, solver_.kinetic_energy_J(), vmax, vertical_ratio(solver_.wall_force_N()), dt});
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
      spdlog::warn("the bed has not settled in {} s (largest speed {:.3g} mm/s); going on as run.settle.on_timeout "
                   "says",
                   max_time, 1e3 * vmax);
    } else if (gave_up) {
      write_snapshot("snapshots/unsettled.vtu");
      spdlog::error("the bed did not settle in {} s: the largest speed is still {:.3g} mm/s (threshold {:.3g} "
                    "mm/s); raise run.settle.max_time_s or look at snapshots/unsettled.vtu",
                    max_time, 1e3 * vmax, 1e3 * threshold);
      return finish(exit_failed, "not settled");
    }
    spdlog::info("settled after {:.4f} s of simulated time ({} steps, {:.1f} s of wall time)", solver_.time_s(),
                 solver_.step_count(), omp_get_wtime() - wall_start);
    solver_.set_velocity_damping_time_s(0);
    solver_.set_time_s(0.0);  // t = 0 is the settled state, where the measurements start
    if (sim_.exchange_) sim_.exchange_->start_at(0.0);
    if (sim_.analysis_) sim_.analysis_->start(solver_);
    if (settle["checkpoint"].get<bool>()) write_checkpoint_file(out_dir_ / "settled.chk");
    return exit_ok;
  }

  /// The run proper, from t = 0 (or the checkpoint's time) to the end time.
  int run_to_end() {
    std::vector<std::string> columns = {"t_s"};
    if (sim_.analysis_)
      for (const auto& name : HopperAnalysis::columns(sim_.exchange_ != nullptr)) columns.push_back(name);
    for (const char* name : {"kinetic_energy_J", "max_speed_m_per_s", "wall_force_over_weight", "courant_time_step_s"})
      columns.emplace_back(name);
    if (sim_.exchange_)
      for (const char* name : {"air_time_step_s", "air_pressure_iterations", "air_pressure_residual",
                               "air_max_divergence_error_per_s"})
        columns.emplace_back(name);
    const double start = solver_.time_s();
    CsvSeries series(out_dir_ / "series.csv", columns,
                     continuing_ ? std::optional<double>(start) : std::nullopt);
    if (series.kept_rows() > 0)
      spdlog::info("continuing {}: kept its {} rows up to t = {:.6f} s and {} snapshots",
                   (out_dir_ / "series.csv").string(), series.kept_rows(), start, pvd_.size());
    apply_events();
    // The state at the start, unless the folder already holds it (continued in place).
    const auto held = [&](std::optional<double> t) { return continuing_ && t && same_written_time(*t, start); };
    if (!held(pvd_.last_time_s())) write_snapshot("");
    if (!held(series.last_kept_time_s())) write_row(series);
    Progress progress("run", start, end_time_, progress_interval_);
    const double wall_start = omp_get_wtime();
    // Rows, snapshots and checkpoints at whole multiples of their intervals, so that a
    // continued run keeps the schedule of the run it continues.
    const auto next_multiple = [&](double interval) {
      return interval > 0 ? (std::floor(start / interval * (1 + 1e-12)) + 1) * interval : start;
    };
    double next_row = next_multiple(series_interval_), next_snapshot = next_multiple(snapshot_interval_);
    double next_checkpoint = next_multiple(checkpoint_interval_);
    std::size_t snapshot_at = 0, grid_at = 0;
    while (snapshot_at < snapshot_times_.size() && snapshot_times_[snapshot_at] <= start) ++snapshot_at;
    while (grid_at < grid_times_.size() && grid_times_[grid_at] < start) ++grid_at;
    if (grid_at < grid_times_.size() && grid_times_[grid_at] <= start) {
      if (continuing_) ++grid_at;  // written by the run this one continues
      else write_grid(grid_at++);
    }
    const bool completed = advance(
        progress, [&] { return solver_.time_s() >= end_time_; },
        [&](double) {
          const double t = solver_.time_s();
          if (sim_.analysis_) sim_.analysis_->after_step(solver_);
          apply_events();
          if (t >= next_row - 1e-12) {
            write_row(series);
            next_row += series_interval_;
          }
          bool snapshot = snapshot_interval_ > 0 && t >= next_snapshot && t < end_time_;
          if (snapshot) next_snapshot += snapshot_interval_;
          while (snapshot_at < snapshot_times_.size() && t >= snapshot_times_[snapshot_at]) {
            snapshot = true;
            ++snapshot_at;
          }
          if (snapshot) write_snapshot("");
          while (grid_at < grid_times_.size() && t >= grid_times_[grid_at]) write_grid(grid_at++);
          if (checkpoint_interval_ > 0 && t >= next_checkpoint && t < end_time_) {
            fs::create_directories(out_dir_ / "checkpoints");
            write_checkpoint_file(out_dir_ / "checkpoints" / fmt::format("t_{:.6f}.chk", t));
            next_checkpoint += checkpoint_interval_;
          }
        },
        [] { return std::string(); });
    summary_["run_wall_time_s"] = omp_get_wtime() - wall_start;
    if (!completed) {
      write_snapshot("");
      write_checkpoint_file(out_dir_ / "interrupted.chk");
      return finish(exit_interrupted, "interrupted");
    }
    if (solver_.time_s() > start) write_snapshot("");
    write_checkpoint_file(out_dir_ / "final.chk");
    return finish(exit_ok, "done");
  }

  void apply_events() {
    for (auto& e : sim_.events_) {
      if (e.done || solver_.time_s() < e.time_s) continue;
      sim_.remove_patch(std::size_t(sim_.geometry_.find(e.remove_wall)));
      removed_walls_.push_back(e.remove_wall);
      e.done = true;
      spdlog::info("t = {:.6f} s: removed the wall \"{}\"", solver_.time_s(), e.remove_wall);
    }
  }

  void write_row(CsvSeries& series) {
    std::vector<double> row = {solver_.time_s()};
    if (sim_.analysis_) {
      solver_.refresh_pair_points();
      const ParticleSampler sampler(solver_.pair_points(), solver_.settings());
      for (double v : sim_.analysis_->row(solver_, sampler, sim_.exchange_.get())) row.push_back(v);
    }
    for (double v : {solver_.kinetic_energy_J(), solver_.max_speed_m_per_s(), vertical_ratio(solver_.wall_force_N()),
                     solver_.last_courant_time_step_s()})
      row.push_back(v);
    if (sim_.exchange_) {
      const AirStepReport air = sim_.exchange_->air().last_step();
      for (double v : {sim_.exchange_->last_air_time_step_s(), double(air.pressure_iterations), air.pressure_residual,
                       air.max_divergence_error_per_s})
        row.push_back(v);
    }
    series.add_row(row);
  }

  /// name empty: the next snapshot of the run; "settle": the next of the settling; else that file.
  void write_snapshot(const std::string& name) {
    const ParticleStore& store = solver_.store();
    const std::size_t n = store.size();
    ExtraArray packing{"packing_fraction", 1, std::vector<double>(n)};
    ExtraArray speed{"speed_m_per_s", 1, std::vector<double>(n)};
    const auto& f = solver_.fields();
    const double* rho = store.component(f.bulk_density, 0);
    for (std::size_t i = 0; i < n; ++i) {
      packing.values[i] = rho[i] / sim_.context_.particle_density_kg_per_m3;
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

  void write_grid(std::size_t index) {
    fs::create_directories(out_dir_ / "grids");
    solver_.refresh_pair_points();
    const ParticleSampler sampler(solver_.pair_points(), solver_.settings());
    const std::string file = fmt::format("grids/grid_{:04d}.vti", index);
    std::vector<GridArray> arrays = sample_grid(sampler, grid_);
    if (sim_.exchange_) append_air_fields(arrays);
    write_grid_vti(out_dir_ / file, grid_, arrays);
    grid_pvd_.add(solver_.time_s(), file);
  }

  /// The air's cell fields, where the air's grid is the output grid (Fig. 10, 11).
  void append_air_fields(std::vector<GridArray>& arrays) const {
    const AirGrid air = sim_.exchange_->grid();
    if (air.cells != grid_.cells || std::abs(air.cell_size_m - grid_.cell_size_m) > 1e-12 * grid_.cell_size_m) {
      spdlog::warn("output.grid differs from the air's grid: the grid files hold no air fields");
      return;
    }
    const AirSolver& solver = sim_.exchange_->air();
    const std::size_t n = grid_.count();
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
    scalar_field("deposited_solid_fraction", sim_.exchange_->solid_fraction());
    scalar_field("exchange_coefficient_kg_per_m3_s", sim_.exchange_->exchange_coefficient_kg_per_m3_s());
  }

  void write_checkpoint_file(const fs::path& file) {
    CheckpointInfo info;
    info.clock = solver_.clock_state();
    info.removed_walls = removed_walls_;
    info.plugins = sim_.plugins();
    info.particle_mass_kg = solver_.settings().particle_mass_kg;
    info.dimensions = solver_.settings().dimensions;
    if (sim_.analysis_) info.analysis = sim_.analysis_->state();
    if (sim_.exchange_) info.air_state = sim_.exchange_->save_state();
    write_checkpoint(file, solver_.store(), info);
    // The run goes on from freshly built neighbour lists, exactly as one continued from
    // this checkpoint does: that is what makes the two agree bit for bit.
    solver_.invalidate_neighbours();
    spdlog::info("checkpoint {} at t = {:.6f} s", file.string(), solver_.time_s());
  }

  void restore(const fs::path& file) {
    const CheckpointInfo info = sim_.restore(file);
    removed_walls_.insert(removed_walls_.end(), info.removed_walls.begin(), info.removed_walls.end());
    spdlog::info("continuing from {} at t = {:.6f} s (step {})", file.string(), info.clock.time_s, info.clock.steps);
  }

  int finish(int code, const std::string& status) {
    const Eigen::Vector3d mean_force = wall_force_.mean();
    summary_["status"] = status;
    summary_["end_time_s"] = solver_.time_s();
    summary_["steps"] = solver_.step_count();
    summary_["last_time_step_s"] = solver_.last_time_step_s();
    summary_["max_speed_m_per_s"] = solver_.max_speed_m_per_s();
    summary_["kinetic_energy_J"] = solver_.kinetic_energy_J();
    summary_["force_balance"] = {{"window_s", wall_force_.span_s()},
                                 {"wall_force_N", {mean_force[0], mean_force[1], mean_force[2]}},
                                 {"vertical_force_over_weight", vertical_ratio(mean_force)},
                                 {"error", std::abs(vertical_ratio(mean_force) - 1.0)}};
    if (sim_.analysis_) summary_["hopper"] = sim_.analysis_->summary(solver_);
    const StageTimes& st = solver_.stage_times();
    summary_["stage_wall_time_s"] = {{"neighbour_search", st.neighbour_search}, {"ghosts", st.ghosts},
                                     {"kinematics", st.kinematics},             {"constitutive", st.constitutive},
                                     {"forces", st.forces},                     {"integration", st.integration},
                                     {"boundary", st.boundary}};
    if (sim_.exchange_) {
      const GrainAirExchange::Totals& air = sim_.exchange_->totals();
      summary_["air"] = {
          {"steps", air.exchanges},
          {"mean_time_step_s", air.exchanges > 0 ? json(air.simulated_s / air.exchanges) : json()},
          {"pressure_iterations_mean", air.exchanges > 0 ? json(double(air.pressure_iterations) / air.exchanges) : json()},
          {"pressure_iterations_max", air.max_pressure_iterations},
          {"pressure_residual_max", air.max_pressure_residual},
          {"wall_time_s", {{"deposit", air.deposit_wall_s}, {"air_solve", air.air_solve_wall_s},
                           {"grid_to_grains", air.grid_to_grains_wall_s}}}};
    }
    summary_["neighbour_rebuilds"] = solver_.neighbour_rebuilds();
    summary_["neighbour_pairs"] = solver_.neighbours().indices.size();
    std::ofstream(out_dir_ / "summary.json") << summary_.dump(2) << '\n';
    spdlog::info("{}: t = {:.6f} s after {} steps; summary in {}", status, solver_.time_s(), solver_.step_count(),
                 (out_dir_ / "summary.json").string());
    return code;
  }

  Simulation& sim_;
  SphSolver& solver_;
  const json& c_;
  const RunOptions& options_;
  fs::path out_dir_;
  std::shared_ptr<spdlog::sinks::sink> file_sink_;
  PvdCollection pvd_, settle_pvd_, grid_pvd_;
  bool continuing_ = false;  ///< from a checkpoint after t = 0: the folder's earlier output is kept
  TrailingAverage wall_force_;
  GridSpec grid_;
  double series_interval_ = 0, snapshot_interval_ = 0, checkpoint_interval_ = 0, progress_interval_ = 0;
  double end_time_ = 0, weight_N_ = 0;
  Eigen::Vector3d down_;
  std::vector<double> snapshot_times_, grid_times_;
  std::vector<std::string> removed_walls_;
  int snapshot_index_ = 0, settle_index_ = 0;
  json summary_;
};

int Simulation::run(const RunOptions& options) {
  const int threads = resolved_.config["run"]["threads"].get<int>();
  if (threads > 0) omp_set_num_threads(threads);
  Run run(*this, options);
  return run.execute();
}

}  // namespace grainflow
