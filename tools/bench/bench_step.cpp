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
// (deposit), air solve and grid-to-grains.

#include "case.hpp"
#include "input_error.hpp"
#include "simulation.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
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

}  // namespace

int main(int argc, char** argv) {
  std::string case_file, csv, from;
  std::vector<std::string> overrides;
  int steps = 200, repeats = 5, warmup = 50;
  std::vector<int> thread_counts = {1, 2};
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw InputError(a + " expects a value");
        return argv[++i];
      };
      if (a == "--set") overrides.push_back(value());
      else if (a == "--steps") steps = std::stoi(value());
      else if (a == "--repeats") repeats = std::stoi(value());
      else if (a == "--warmup") warmup = std::stoi(value());
      else if (a == "--csv") csv = value();
      else if (a == "--from") from = value();
      else if (a == "--threads") {
        thread_counts.clear();
        std::stringstream list(value());
        std::string item;
        while (std::getline(list, item, ',')) thread_counts.push_back(std::stoi(item));
      } else if (case_file.empty()) case_file = a;
      else throw InputError("unexpected argument " + a);
    }
    if (case_file.empty())
      throw InputError("usage: grainflow-bench CASE [--set k=v]... [--from CHECKPOINT] [--steps N] [--repeats R] "
                       "[--warmup W] [--threads 1,2] [--csv FILE]");
    spdlog::set_level(spdlog::level::warn);
    PluginRegistry registry;
    load_default_plugins(registry);
    const ResolvedCase resolved = resolve_case(read_case(case_file, overrides), registry);

    fmt::print("case {}{}, {} steps x {} repeats after {} warm-up steps; {}\n", case_file,
               from.empty() ? "" : " from " + from, steps, repeats, warmup, cpu_model());
    fmt::print("{:>7} {:>9} {:>12} {:>14} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "threads", "particles",
               "ms/step", "steps*N/s/core", "search", "ghosts", "kinem.", "constit.", "forces", "integr.", "boundary");
    std::ofstream out;
    if (!csv.empty()) {
      const bool fresh = !std::ifstream(csv).good();
      out.open(csv, std::ios::app);
      if (fresh)
        out << "date,git_revision,cpu,case,integrator,threads,particles,steps,repeats,ms_per_step_median,"
               "ms_per_step_min,particle_steps_per_s_per_core,share_neighbour_search,share_ghosts,share_kinematics,"
               "share_constitutive,share_forces,share_integration,share_boundary,air_steps,ms_per_air_step,"
               "share_deposit,share_air_solve,share_grid_to_grains,air_share_of_wall_time,peak_memory_bytes_per_particle\n";
    }
    double single_thread_ms = 0;
    for (int threads : thread_counts) {
      omp_set_num_threads(threads);
      Simulation simulation(resolved);
      SphSolver& solver = simulation.solver();
      GrainAirExchange* air = simulation.exchange();
      if (!from.empty()) simulation.restore(from);
      else if (air) air->start_at(solver.time_s());
      for (int s = 0; s < warmup; ++s) simulation.step();
      std::vector<double> ms;
      const StageTimes before = solver.stage_times();
      const GrainAirExchange::Totals air_before = air ? air->totals() : GrainAirExchange::Totals{};
      double wall_s = 0;
      for (int r = 0; r < repeats; ++r) {
        const double start = omp_get_wtime();
        for (int s = 0; s < steps; ++s) simulation.step();
        const double elapsed_s = omp_get_wtime() - start;
        wall_s += elapsed_s;
        ms.push_back(1e3 * elapsed_s / steps);
      }
      const StageTimes& after = solver.stage_times();
      const double stages[7] = {after.neighbour_search - before.neighbour_search, after.ghosts - before.ghosts,
                                after.kinematics - before.kinematics,             after.constitutive - before.constitutive,
                                after.forces - before.forces,                     after.integration - before.integration,
                                after.boundary - before.boundary};
      double total = 0;
      for (double s : stages) total += s;
      const double med = median(ms);
      const std::size_t n = solver.store().size();
      const double rate = double(n) / (med * 1e-3) / threads;
      fmt::print("{:>7} {:>9} {:>12.3f} {:>14.3e}", threads, n, med, rate);
      for (double s : stages) fmt::print(" {:>8.1f}%", 100 * s / total);
      fmt::print(" [{} list entries, {:.1f} per particle, {} rebuilds; peak memory {:.0f} bytes per particle]",
                 solver.neighbours().indices.size(), double(solver.neighbours().indices.size()) / double(n),
                 solver.neighbour_rebuilds(), peak_resident_bytes() / double(n));
      if (threads == 1) single_thread_ms = med;
      if (threads > 1 && single_thread_ms > 0)
        fmt::print("   parallel efficiency {:.2f} of {}", single_thread_ms / med / threads, threads);
      fmt::print("\n");
      // The air step: its stages, from the coupling's own clocks over the timed steps.
      std::uint64_t air_steps = 0;
      double air_ms = 0, air_stages[3] = {0, 0, 0}, air_total = 0;
      if (air && air->totals().exchanges > air_before.exchanges) {
        const GrainAirExchange::Totals& now = air->totals();
        air_steps = now.exchanges - air_before.exchanges;
        air_stages[0] = now.deposit_wall_s - air_before.deposit_wall_s;
        air_stages[1] = now.air_solve_wall_s - air_before.air_solve_wall_s;
        air_stages[2] = now.grid_to_grains_wall_s - air_before.grid_to_grains_wall_s;
        air_total = air_stages[0] + air_stages[1] + air_stages[2];
        air_ms = 1e3 * air_total / double(air_steps);
        fmt::print("        air: {} air steps, {:.2f} ms per air step (deposit {:.1f}%, air solve {:.1f}%, grid to "
                   "grains {:.1f}%), {:.1f}% of the wall time; {:.2f} pressure iterations per air step\n",
                   air_steps, air_ms, 100 * air_stages[0] / air_total, 100 * air_stages[1] / air_total,
                   100 * air_stages[2] / air_total, 100 * air_total / wall_s,
                   double(now.pressure_iterations - air_before.pressure_iterations) / double(air_steps));
      }
      if (out) {
        char host[256] = {0};
        gethostname(host, sizeof host - 1);
        const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
        char date[32];
        std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
        out << fmt::format("{},{},\"{}\",{},{},{},{},{},{},{:.4f},{:.4f},{:.4e}", date, git_revision(), cpu_model(),
                           case_file, resolved.config["sph"]["integrator"].get<std::string>(), threads, n, steps,
                           repeats, med, *std::min_element(ms.begin(), ms.end()), rate);
        for (double s : stages) out << fmt::format(",{:.4f}", s / total);
        if (air_steps > 0)
          out << fmt::format(",{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}", air_steps, air_ms, air_stages[0] / air_total,
                             air_stages[1] / air_total, air_stages[2] / air_total, air_total / wall_s);
        else
          out << ",0,,,,,";
        out << fmt::format(",{:.0f}\n", peak_resident_bytes() / double(n));
      }
    }
    return 0;
  } catch (const InputError& e) {
    std::cerr << "grainflow-bench: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "grainflow-bench: " << e.what() << "\n";
    return 1;
  }
}
