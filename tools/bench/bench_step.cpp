// grainflow-bench: times the grain step of a case, and the air step of a case with air.
//
//   grainflow-bench CASE [--set path=value]... [--from CHECKPOINT] [--steps N] [--repeats R]
//                   [--warmup W] [--threads 1,2] [--csv FILE]
//
// For each thread count: W warm-up steps from the case's initial state (or a checkpoint, to
// time a flowing state), then R repeats of
// N steps; prints the median milliseconds per step, particle-steps per second per core and
// the share of each stage, and appends one CSV row per thread count (with the date, the git
// revision and the machine) so that two versions can be compared in one table. With air the
// steps are the run's (the air's step every so many grain steps, see Simulation::step()), and
// the air step is reported apart: its milliseconds and the shares of particle-to-grid
// (deposit), air solve and grid-to-grains. After the timed repeats, N more steps take the
// census of the time step (SphSolver::time_step_census()): which of its two conditions sets
// it, and for how many particles the force condition is the shorter.

#include "case.hpp"
#include "input_error.hpp"
#include "run.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

namespace {

using namespace grainflow;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// The process's peak resident memory [bytes].
double peak_resident_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) * 1024.0;  // Linux: kilobytes
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

struct Options {
  std::string case_file, csv, from;
  std::vector<std::string> overrides;
  int steps = 200, repeats = 5, warmup = 50;
  std::vector<int> thread_counts = {1, 2};
};

/// A check of a count's text: a whole number >= `minimum`.
CLI::Validator at_least(int minimum) {
  const auto check = [minimum](const std::string& text) -> std::string {
    std::size_t used = 0;
    long value = minimum - 1;
    try {
      value = std::stol(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size() || value < minimum || value > std::numeric_limits<int>::max())
      return fmt::format("expected a whole number >= {}, found \"{}\"", minimum, text);
    return "";
  };
  return CLI::Validator(check, "");
}

/// The command line's options: CLI11 answers --help itself; what it refuses, or an option or
/// argument that the benchmark does not take, gives InputError.
void describe(CLI::App& app, Options& o) {
  app.name("grainflow-bench");
  app.description("grainflow-bench: milliseconds per time step of a case and the share of each stage");
  app.add_option("CASE", o.case_file, "the case file (JSON)")->type_name("")->required();
  app.add_option("--set", o.overrides, "change one value of the case (repeatable)")
      ->type_name("PATH=VALUE")
      ->allow_extra_args(false);
  app.add_option("--from", o.from, "start from a saved state, to time a flowing one")->type_name("CHECKPOINT");
  app.add_option("--steps", o.steps, "steps per repeat (>= 1)")
      ->capture_default_str()
      ->type_name("N")
      ->check(at_least(1));
  app.add_option("--repeats", o.repeats, "timed repeats, the median reported (>= 1)")
      ->capture_default_str()
      ->type_name("R")
      ->check(at_least(1));
  app.add_option("--warmup", o.warmup, "untimed steps first, from the start or the checkpoint (>= 0)")
      ->capture_default_str()
      ->type_name("W")
      ->check(at_least(0));
  app.add_option("--threads", o.thread_counts, "the thread counts to time, comma-separated (default 1,2)")
      ->type_name("LIST")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->check(at_least(1));
  app.add_option("--csv", o.csv, "append one row per thread count to this CSV file")->type_name("FILE");
}

/// The CSV file to append to (with its header when new), or none.
std::ofstream open_csv(const std::string& csv) {
  std::ofstream out;
  if (csv.empty()) return out;
  const bool fresh = !std::ifstream(csv).good();
  out.open(csv, std::ios::app);
  if (fresh)
    out << "date,git_revision,cpu,case,integrator,threads,particles,steps,repeats,ms_per_step_median,"
           "ms_per_step_min,particle_steps_per_s_per_core,share_neighbour_search,share_ghosts,share_kinematics,"
           "share_constitutive,share_forces,share_integration,share_boundary,air_steps,ms_per_air_step,"
           "share_deposit,share_air_solve,share_grid_to_grains,air_share_of_wall_time,peak_memory_bytes_per_particle,courant_step_s,"
           "force_step_s,force_set_share,force_limited_particles,state\n";
  return out;
}

/// What the timed steps of one thread count took.
struct Timing {
  int threads = 1;
  std::size_t particles = 0;
  std::vector<double> ms;   ///< per step, one per repeat
  double median_ms = 0, rate = 0, wall_s = 0;
  double stages[7] = {}, total = 0;  ///< the grain step's stages [s]
  std::uint64_t air_steps = 0, pressure_iterations = 0;
  double air_ms = 0, air_stages[3] = {0, 0, 0}, air_total = 0;  ///< deposit, air solve, grid to grains [s]
  /// The census's medians over its steps: the Courant and the force step [s], and the
  /// particles whose force step is below the Courant step; the share of steps the force sets.
  double wave_step_s = 0, force_step_s = 0, force_limited_particles = 0, force_set_share = 0;
};

/// The census of the time step over `steps` more steps (untimed).
void take_time_step_census(Simulation& simulation, int steps, Timing& t) {
  std::vector<double> wave, force, limited;
  int force_set = 0;
  for (int s = 0; s < steps; ++s) {
    simulation.step();
    const SphSolver::TimeStepCensus census = simulation.solver().time_step_census();
    wave.push_back(census.wave_time_step_s);
    force.push_back(census.force_time_step_s);
    limited.push_back(double(census.force_limited_particles));
    force_set += census.force_time_step_s < census.wave_time_step_s;
  }
  t.wave_step_s = median(wave);
  t.force_step_s = median(force);
  t.force_limited_particles = median(limited);
  t.force_set_share = double(force_set) / steps;
}

/// The air step's share, from the coupling's own clocks over the timed steps.
void add_air(Timing& t, const GrainAirExchange* air, const GrainAirExchange::Totals& before) {
  if (!air || air->totals().exchanges <= before.exchanges) return;
  const GrainAirExchange::Totals& now = air->totals();
  t.air_steps = now.exchanges - before.exchanges;
  t.pressure_iterations = now.pressure_iterations - before.pressure_iterations;
  t.air_stages[0] = now.deposit_wall_s - before.deposit_wall_s;
  t.air_stages[1] = now.air_solve_wall_s - before.air_solve_wall_s;
  t.air_stages[2] = now.grid_to_grains_wall_s - before.grid_to_grains_wall_s;
  t.air_total = t.air_stages[0] + t.air_stages[1] + t.air_stages[2];
  t.air_ms = 1e3 * t.air_total / double(t.air_steps);
}

/// Warms up, then times the repeats of `simulation`'s steps.
Timing time_steps(Simulation& simulation, const Options& o, int threads) {
  SphSolver& solver = simulation.solver();
  GrainAirExchange* air = simulation.exchange();
  if (!o.from.empty()) simulation.restore(o.from);
  else if (air) air->start_at(solver.time_s());
  for (int s = 0; s < o.warmup; ++s) simulation.step();
  Timing t;
  t.threads = threads;
  const StageTimes before = solver.stage_times();
  const GrainAirExchange::Totals air_before = air ? air->totals() : GrainAirExchange::Totals{};
  for (int r = 0; r < o.repeats; ++r) {
    const double start = omp_get_wtime();
    for (int s = 0; s < o.steps; ++s) simulation.step();
    const double elapsed_s = omp_get_wtime() - start;
    t.wall_s += elapsed_s;
    t.ms.push_back(1e3 * elapsed_s / o.steps);
  }
  const StageTimes& after = solver.stage_times();
  const double stages[7] = {after.neighbour_search - before.neighbour_search, after.ghosts - before.ghosts,
                            after.kinematics - before.kinematics,             after.constitutive - before.constitutive,
                            after.forces - before.forces,                     after.integration - before.integration,
                            after.boundary - before.boundary};
  for (int i = 0; i < 7; ++i) t.total += t.stages[i] = stages[i];
  t.median_ms = median(t.ms);
  t.particles = solver.store().size();
  t.rate = double(t.particles) / (t.median_ms * 1e-3) / threads;
  add_air(t, air, air_before);
  take_time_step_census(simulation, o.steps, t);
  return t;
}

void print_row(const Timing& t, const SphSolver& solver, double single_thread_ms) {
  const double n = double(t.particles);
  fmt::print("{:>7} {:>9} {:>12.3f} {:>14.3e}", t.threads, t.particles, t.median_ms, t.rate);
  for (double s : t.stages) fmt::print(" {:>8.1f}%", 100 * s / t.total);
  fmt::print(" [{} list entries, {:.1f} per particle, {} rebuilds; peak memory {:.0f} bytes per particle]",
             solver.neighbours().indices.size(), double(solver.neighbours().indices.size()) / n,
             solver.neighbour_rebuilds(), peak_resident_bytes() / n);
  if (t.threads > 1 && single_thread_ms > 0)
    fmt::print("   parallel efficiency {:.2f} of {}", single_thread_ms / t.median_ms / t.threads, t.threads);
  fmt::print("\n");
  fmt::print("        time step: Courant {:.3e} s, force {:.3e} s (medians); the force sets {:.0f}% of the steps; "
             "{:.0f} particles ({:.2f}%) have a force step below the Courant step\n",
             t.wave_step_s, t.force_step_s, 100 * t.force_set_share, t.force_limited_particles,
             100 * t.force_limited_particles / double(t.particles));
  if (t.air_steps == 0) return;
  fmt::print("        air: {} air steps, {:.2f} ms per air step (deposit {:.1f}%, air solve {:.1f}%, grid to "
             "grains {:.1f}%), {:.1f}% of the wall time; {:.2f} pressure iterations per air step\n",
             t.air_steps, t.air_ms, 100 * t.air_stages[0] / t.air_total, 100 * t.air_stages[1] / t.air_total,
             100 * t.air_stages[2] / t.air_total, 100 * t.air_total / t.wall_s,
             double(t.pressure_iterations) / double(t.air_steps));
}

void write_csv_row(std::ofstream& out, const Timing& t, const Options& o, const ResolvedCase& resolved) {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  out << fmt::format("{},{},\"{}\",{},{},{},{},{},{},{:.4f},{:.4f},{:.4e}", date, git_revision(), cpu_model(),
                     o.case_file, resolved.config["sph"]["integrator"].get<std::string>(), t.threads, t.particles,
                     o.steps, o.repeats, t.median_ms, *std::min_element(t.ms.begin(), t.ms.end()), t.rate);
  for (double s : t.stages) out << fmt::format(",{:.4f}", s / t.total);
  if (t.air_steps > 0)
    out << fmt::format(",{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}", t.air_steps, t.air_ms, t.air_stages[0] / t.air_total,
                       t.air_stages[1] / t.air_total, t.air_stages[2] / t.air_total, t.air_total / t.wall_s);
  else
    out << ",0,,,,,";
  out << fmt::format(",{:.0f},{:.4e},{:.4e},{:.4f},{:.0f},{}\n", peak_resident_bytes() / double(t.particles),
                     t.wave_step_s, t.force_step_s, t.force_set_share, t.force_limited_particles,
                     o.from.empty() ? "initial" : o.from);
}

int bench(const Options& o) {
  spdlog::set_level(spdlog::level::warn);
  PluginRegistry registry;
  load_default_plugins(registry);
  const ResolvedCase resolved = resolve_case(read_case(o.case_file, o.overrides), registry);

  fmt::print("case {}{}, {} steps x {} repeats after {} warm-up steps; {}\n", o.case_file,
             o.from.empty() ? "" : " from " + o.from, o.steps, o.repeats, o.warmup, cpu_model());
  fmt::print("{:>7} {:>9} {:>12} {:>14} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "threads", "particles",
             "ms/step", "steps*N/s/core", "search", "ghosts", "kinem.", "constit.", "forces", "integr.", "boundary");
  std::ofstream out = open_csv(o.csv);
  double single_thread_ms = 0;
  for (int threads : o.thread_counts) {
    omp_set_num_threads(threads);
    Simulation simulation(resolved);
    const Timing t = time_steps(simulation, o, threads);
    if (threads == 1) single_thread_ms = t.median_ms;
    print_row(t, simulation.solver(), single_thread_ms);
    if (out) write_csv_row(out, t, o, resolved);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app;
  Options options;
  describe(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "grainflow-bench: " << e.what() << "\n(grainflow-bench --help lists the options)\n";
    return 2;
  }
  try {
    return bench(options);
  } catch (const InputError& e) {
    std::cerr << "grainflow-bench: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "grainflow-bench: " << e.what() << "\n";
    return 1;
  }
}
