// grainflow-bench: times the grain step of a case.
//
//   grainflow-bench CASE [--set path=value]... [--from CHECKPOINT] [--steps N] [--repeats R]
//                   [--warmup W] [--threads 1,2] [--csv FILE]
//
// For each thread count: W warm-up steps from the case's initial state (or a checkpoint, to
// time a flowing state), then R repeats of
// N steps; prints the median milliseconds per step, particle-steps per second per core and
// the share of each stage, and appends one CSV row per thread count (with the date, the git
// revision and the machine) so that two versions can be compared in one table.

#include "case.hpp"
#include "checkpoint.hpp"
#include "input_error.hpp"
#include "simulation.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <spdlog/spdlog.h>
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
        out << "date,git_revision,cpu,case,threads,particles,steps,repeats,ms_per_step_median,ms_per_step_min,"
               "particle_steps_per_s_per_core,share_neighbour_search,share_ghosts,share_kinematics,"
               "share_constitutive,share_forces,share_integration,share_boundary\n";
    }
    double single_thread_ms = 0;
    for (int threads : thread_counts) {
      omp_set_num_threads(threads);
      Simulation simulation(resolved);
      SphSolver& solver = simulation.solver();
      if (!from.empty()) {
        std::vector<std::string> missing, ignored;
        const CheckpointInfo info = read_checkpoint(from, solver.store(), missing, ignored);
        solver.restore_clock_state(info.clock);
        for (const auto& wall : info.removed_walls) solver.boundary().remove_wall(wall);
      }
      for (int s = 0; s < warmup; ++s) solver.step();
      std::vector<double> ms;
      StageTimes before = solver.stage_times();
      for (int r = 0; r < repeats; ++r) {
        const double start = omp_get_wtime();
        for (int s = 0; s < steps; ++s) solver.step();
        ms.push_back(1e3 * (omp_get_wtime() - start) / steps);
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
      fmt::print(" [{} list entries, {:.1f} per particle, {} rebuilds]", solver.neighbours().indices.size(), double(solver.neighbours().indices.size()) / double(n), solver.neighbour_rebuilds());
      if (threads == 1) single_thread_ms = med;
      if (threads > 1 && single_thread_ms > 0)
        fmt::print("   parallel efficiency {:.2f} of {}", single_thread_ms / med / threads, threads);
      fmt::print("\n");
      if (out) {
        char host[256] = {0};
        gethostname(host, sizeof host - 1);
        const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
        char date[32];
        std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
        out << fmt::format("{},{},\"{}\",{},{},{},{},{},{:.4f},{:.4f},{:.4e}", date, git_revision(), cpu_model(),
                           case_file, threads, n, steps, repeats, med, *std::min_element(ms.begin(), ms.end()), rate);
        for (double s : stages) out << fmt::format(",{:.4f}", s / total);
        out << "\n";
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
