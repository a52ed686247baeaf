#include "simulation.hpp"

#include "input_error.hpp"
#include "output.hpp"
#include "progress.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <deque>
#include <fstream>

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
  const Eigen::Vector3d lower = vector3(c["domain"]["min_m"]), upper = vector3(c["domain"]["max_m"]);
  for (int a = 0; a < 3; ++a)
    if (!(upper[a] > lower[a]))
      throw InputError(fmt::format("{}: /domain/max_m/{}: expected a coordinate above min_m ({} m), found {} m", source,
                                   a, lower[a], upper[a]));
  const json& bed = c["bed"];
  const double spacing = bed["spacing_m"];
  const double packing = bed["packing_fraction"];
  const Eigen::Vector3d bed_lower = vector3(bed["min_m"]);
  std::array<long, 3> counts{};
  for (int a = 0; a < 3; ++a) counts[a] = bed["counts"][a].get<long>();
  for (int a = 0; a < 3; ++a) {
    const double top = bed_lower[a] + double(counts[a]) * spacing;
    if (bed_lower[a] < lower[a] - 1e-3 * spacing || top > upper[a] + 1e-3 * spacing)
      throw InputError(fmt::format("{}: /bed: expected the lattice inside the domain, found it spanning {} to {} m on "
                                   "axis {} (domain {} to {} m)",
                                   source, bed_lower[a], top, a, lower[a], upper[a]));
  }

  const double rho_p = c["material"]["particle_density_kg_per_m3"];
  context_.particle_diameter_m = c["material"]["particle_diameter_m"];
  context_.particle_density_kg_per_m3 = rho_p;
  context_.gravity_m_per_s2 = vector3(c["gravity_m_per_s2"]);
  context_.domain_min_m = lower;
  context_.domain_max_m = upper;
  context_.initial_spacing_m = spacing;
  context_.initial_bulk_density_kg_per_m3 = packing * rho_p;
  context_.log_info = [](std::string_view m) { spdlog::info("{}", m); };
  context_.log_warning = [](std::string_view m) { spdlog::warn("{}", m); };
  law_ = create_model<ConstitutiveLaw>(resolved_.constitutive, context_, source);
  boundary_ = create_model<Boundary>(resolved_.boundary, context_, source);
  if (resolved_.drag || resolved_.air)
    throw InputError(fmt::format("{}: {}: expected no air or drag model in this version (the coupling is not built "
                                 "yet), found one",
                                 source, resolved_.air ? "/air" : "/drag"));

  const json& sph = c["sph"];
  SphSettings s;
  s.particle_density_kg_per_m3 = rho_p;
  s.particle_mass_kg = packing * rho_p * spacing * spacing * spacing;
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

  std::vector<Eigen::Vector3d> positions;
  positions.reserve(std::size_t(counts[0] * counts[1] * counts[2]));
  for (long k = 0; k < counts[2]; ++k)
    for (long j = 0; j < counts[1]; ++j)
      for (long i = 0; i < counts[0]; ++i)
        positions.push_back(bed_lower + spacing * Eigen::Vector3d(double(i) + 0.5, double(j) + 0.5, double(k) + 0.5));
  solver_->add_particles(positions, packing * rho_p);
}

Simulation::~Simulation() {
  solver_.reset();  // before the models it refers to
}

int Simulation::run(const RunOptions& options) {
  const json& c = resolved_.config;
  const json& out_cfg = c["output"];
  const fs::path out_dir = options.output_directory.empty() ? fs::path(out_cfg["directory"].get<std::string>())
                                                            : options.output_directory;
  fs::create_directories(out_dir / "snapshots");
  auto file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>((out_dir / "grainflow.log").string(), true);
  spdlog::default_logger()->sinks().push_back(file_sink);
  struct SinkGuard {
    std::shared_ptr<spdlog::sinks::sink> sink;
    ~SinkGuard() {
      auto& sinks = spdlog::default_logger()->sinks();
      sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
    }
  } guard{file_sink};

  const int threads = c["run"]["threads"].get<int>();
  if (threads > 0) omp_set_num_threads(threads);
  const int used_threads = omp_get_max_threads();

  // run.json: the resolved case and what built the run, so that it can be repeated.
  {
    json run_info;
    run_info["grainflow"] = {{"version", GRAINFLOW_VERSION},
                             {"git_revision", git_revision()},
                             {"plugin_abi_version", GRAINFLOW_PLUGIN_ABI_VERSION},
                             {"build_fingerprint", GRAINFLOW_BUILD_FINGERPRINT},
                             {"case_file", fs::absolute(resolved_.file).string()},
                             {"command_line", options.command_line},
                             {"started_utc", utc_now()},
                             {"threads", used_threads}};
    json plugins = json::array();
    for (const ModelChoice* choice : {&resolved_.constitutive, &resolved_.boundary}) {
      const PluginManifest* m = choice->plugin->manifest;
      plugins.push_back({{"kind", kind_name(m->kind)}, {"name", m->name}, {"version", m->version},
                         {"file", choice->plugin->file.string()}});
    }
    run_info["plugins"] = plugins;
    json case_copy = c;
    if (options.until_s) case_copy["run"]["end_time_s"] = *options.until_s;
    run_info["case"] = case_copy;
    std::ofstream(out_dir / "run.json") << run_info.dump(2) << '\n';
  }

  SphSolver& solver = *solver_;
  const double weight_N = solver.total_mass_kg() * context_.gravity_m_per_s2.norm();
  const Eigen::Vector3d down = context_.gravity_m_per_s2.norm() > 0
                                   ? Eigen::Vector3d(context_.gravity_m_per_s2.normalized())
                                   : Eigen::Vector3d(0, 0, -1);
  const double series_interval = out_cfg["series_interval_s"];
  const double snapshot_interval = out_cfg["snapshot_interval_s"];
  const double progress_interval = out_cfg["progress_interval_s"];
  const double end_time = options.until_s ? *options.until_s : c["run"]["end_time_s"].get<double>();
  TrailingAverage wall_force(out_cfg["force_balance_window_s"].get<double>());

  spdlog::info("grainflow {} ({}), case {}, {} particles, {} threads", GRAINFLOW_VERSION, git_revision(),
               resolved_.file.string(), store_.size(), used_threads);

  PvdCollection pvd(out_dir / "particles.pvd"), settle_pvd(out_dir / "settle.pvd");
  int snapshot_index = 0, settle_snapshot_index = 0;
  // name empty: the next snapshot of the run; "settle": the next of the settling; else that file.
  const auto write_snapshot = [&](double t, const std::string& name) {
    const std::size_t n = store_.size();
    ExtraArray packing{"packing_fraction", 1, std::vector<double>(n)};
    ExtraArray speed{"speed_m_per_s", 1, std::vector<double>(n)};
    const double* rho = store_.component(solver.fields().bulk_density, 0);
    for (std::size_t i = 0; i < n; ++i) {
      packing.values[i] = rho[i] / context_.particle_density_kg_per_m3;
      double s2 = 0;
      for (int a = 0; a < 3; ++a) s2 += std::pow(store_.component(solver.fields().velocity, a)[i], 2);
      speed.values[i] = std::sqrt(s2);
    }
    const std::string file = name.empty()       ? fmt::format("snapshots/particles_{:06d}.vtu", snapshot_index++)
                             : name == "settle" ? fmt::format("snapshots/settle_{:06d}.vtu", settle_snapshot_index++)
                                                : name;
    write_particles_vtu(out_dir / file, store_, solver.fields().position, {packing, speed});
    if (name.empty()) pvd.add(t, file);
    if (name == "settle") settle_pvd.add(t, file);
  };
  const auto vertical_ratio = [&](const Eigen::Vector3d& force) { return force.dot(down) / weight_N; };

  json summary;
  summary["particles"] = store_.size();
  summary["mass_kg"] = solver.total_mass_kg();
  summary["weight_N"] = weight_N;
  summary["threads"] = used_threads;
  const auto finish = [&](int code, const std::string& status) {
    const Eigen::Vector3d mean_force = wall_force.mean();
    summary["status"] = status;
    summary["end_time_s"] = solver.time_s();
    summary["steps"] = solver.step_count();
    summary["last_time_step_s"] = solver.last_time_step_s();
    summary["max_speed_m_per_s"] = solver.max_speed_m_per_s();
    summary["kinetic_energy_J"] = solver.kinetic_energy_J();
    summary["force_balance"] = {{"window_s", wall_force.span_s()},
                                {"wall_force_N", {mean_force[0], mean_force[1], mean_force[2]}},
                                {"vertical_force_over_weight", vertical_ratio(mean_force)},
                                {"error", std::abs(vertical_ratio(mean_force) - 1.0)}};
    const StageTimes& st = solver.stage_times();
    summary["stage_wall_time_s"] = {{"neighbour_search", st.neighbour_search}, {"ghosts", st.ghosts},
                                    {"kinematics", st.kinematics},             {"constitutive", st.constitutive},
                                    {"forces", st.forces},                     {"integration", st.integration},
                                    {"boundary", st.boundary}};
    summary["neighbour_rebuilds"] = solver.neighbour_rebuilds();
    summary["neighbour_pairs"] = solver.neighbours().indices.size();
    std::ofstream(out_dir / "summary.json") << summary.dump(2) << '\n';
    spdlog::info("{}: t = {:.6f} s after {} steps; summary in {}", status, solver.time_s(), solver.step_count(),
                 (out_dir / "summary.json").string());
    return code;
  };

  try {
    write_snapshot(0.0, "snapshots/initial.vtu");
    // Settling (section 3): from the lattice at rest, under gravity, until the largest
    // speed has stayed below the threshold for hold_time_s.
    const json& settle = c["run"]["settle"];
    if (settle["enabled"].get<bool>()) {
      const double threshold = settle["max_speed_m_per_s"], hold = settle["hold_time_s"];
      const double min_time = settle["min_time_s"], max_time = settle["max_time_s"];
      solver.set_velocity_damping_time_s(settle["damping_time_s"].get<double>());
      CsvSeries series(out_dir / "settle.csv", {"t_settle_s", "kinetic_energy_J", "max_speed_m_per_s",
                                                "wall_force_over_weight", "time_step_s"});
      Progress progress("settling", 0, 0, progress_interval);
      const double wall_start = omp_get_wtime();
      double quiet_since = 0, next_row = 0, next_snapshot = snapshot_interval;
      bool settled = false;
      while (!settled) {
        if (interrupt_requested()) {
          progress.finish();
          write_snapshot(solver.time_s(), "snapshots/interrupted.vtu");
          return finish(exit_interrupted, "interrupted while settling");
        }
        const double dt = solver.step();
        wall_force.add(dt, solver.wall_force_N());
        const double t = solver.time_s();
        const double vmax = solver.max_speed_m_per_s();
        if (vmax >= threshold) quiet_since = t;
        if (t >= next_row) {
          series.add_row({t, solver.kinetic_energy_J(), vmax, vertical_ratio(solver.wall_force_N()), dt});
          next_row += series_interval;
        }
        if (snapshot_interval > 0 && t >= next_snapshot) {
          write_snapshot(t, "settle");
          next_snapshot += snapshot_interval;
        }
        progress.update(t, solver.step_count(), dt, fmt::format("max speed {:.3g} mm/s", 1e3 * vmax));
        settled = t >= min_time && t - quiet_since >= hold;
        if (!settled && t >= max_time) {
          progress.finish();
          summary["settle"] = {{"settled", false}, {"time_s", t}, {"steps", solver.step_count()}};
          write_snapshot(t, "snapshots/unsettled.vtu");
          spdlog::error("the bed did not settle in {} s: the largest speed is still {:.3g} mm/s (threshold {:.3g} "
                        "mm/s); raise run.settle.max_time_s or look at snapshots/unsettled.vtu",
                        max_time, 1e3 * vmax, 1e3 * threshold);
          return finish(exit_failed, "not settled");
        }
      }
      progress.finish();
      summary["settle"] = {{"settled", true},
                           {"time_s", solver.time_s()},
                           {"steps", solver.step_count()},
                           {"wall_time_s", omp_get_wtime() - wall_start},
                           {"force_balance_error", std::abs(vertical_ratio(wall_force.mean()) - 1.0)}};
      spdlog::info("settled after {:.4f} s of simulated time ({} steps, {:.1f} s of wall time)", solver.time_s(),
                   solver.step_count(), omp_get_wtime() - wall_start);
      solver.set_velocity_damping_time_s(0);
      solver.set_time_s(0.0);  // t = 0 is the settled state
    }

    // The run proper, from t = 0.
    CsvSeries series(out_dir / "series.csv",
                     {"t_s", "kinetic_energy_J", "max_speed_m_per_s", "wall_force_over_weight", "time_step_s"});
    write_snapshot(solver.time_s(), "");
    Progress progress("run", solver.time_s(), end_time, progress_interval);
    const double wall_start = omp_get_wtime();
    double next_row = solver.time_s(), next_snapshot = solver.time_s() + snapshot_interval;
    series.add_row({solver.time_s(), solver.kinetic_energy_J(), solver.max_speed_m_per_s(),
                    vertical_ratio(solver.wall_force_N()), solver.last_time_step_s()});
    next_row += series_interval;
    while (solver.time_s() < end_time) {
      if (interrupt_requested()) {
        progress.finish();
          write_snapshot(solver.time_s(), "");
        return finish(exit_interrupted, "interrupted");
      }
      const double dt = solver.step();
      wall_force.add(dt, solver.wall_force_N());
      const double t = solver.time_s();
      if (t >= next_row) {
        series.add_row(
            {t, solver.kinetic_energy_J(), solver.max_speed_m_per_s(), vertical_ratio(solver.wall_force_N()), dt});
        next_row += series_interval;
      }
      if (snapshot_interval > 0 && t >= next_snapshot && t < end_time) {
        write_snapshot(t, "");
        next_snapshot += snapshot_interval;
      }
      progress.update(t, solver.step_count(), dt);
    }
    progress.finish();
    if (end_time > 0) write_snapshot(solver.time_s(), "");
    summary["run_wall_time_s"] = omp_get_wtime() - wall_start;
  } catch (const InstabilityError& e) {
    spdlog::error("{}", e.what());
    summary["diagnosis"] = e.what();
    write_snapshot(solver.time_s(), "snapshots/failed.vtu");
    return finish(exit_failed, "unstable");
  }
  return finish(exit_ok, "done");
}

}  // namespace grainflow
