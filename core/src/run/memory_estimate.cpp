#include "memory_estimate.hpp"

#include "input_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <sys/resource.h>
#include <unistd.h>

namespace grainflow {

using nlohmann::json;

namespace {

constexpr double kBytesPerSearchCell = 16;  // the cell's start and count in the sorted lists
constexpr double kBytesPerGridCell = 8 * 20;  // the sampled fields, about 20 doubles a cell
constexpr double kBytesPerAirCell = 8 * 40;   // the air's fields and the solver's work arrays
constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;

/// Cells of size `cell_m` over the domain (one across y in the plane).
double cells_over_domain(const json& config, double cell_m) {
  const json& domain = config["geometry"]["domain"];
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    if (a == 1 && config["dimensions"] == 2) continue;
    const double extent = domain["max_m"][a].get<double>() - domain["min_m"][a].get<double>();
    cells *= std::max(1.0, std::floor(extent / cell_m));
  }
  return cells;
}

}  // namespace

double MemoryEstimate::total_bytes() const {
  return particle_bytes + search_cells * kBytesPerSearchCell + grid_cells * kBytesPerGridCell +
         air_cells * kBytesPerAirCell;
}

std::string MemoryEstimate::breakdown() const {
  std::string text = fmt::format("{:.3g} particles x {:.3g} KB", particles, particle_bytes / std::max(particles, 1.0) / 1e3);
  text += fmt::format(", {:.3g} neighbour-search cells, {:.3g} output-grid cells", search_cells, grid_cells);
  if (air_cells > 0) text += fmt::format(", {:.3g} air cells", air_cells);
  return text;
}

MemoryEstimate estimate_memory(const json& config) {
  MemoryEstimate e;
  const bool plane = config["dimensions"] == 2;
  e.particles = 1;
  for (const auto& n : config["bed"]["counts"]) e.particles *= n.get<double>();
  e.particle_bytes = e.particles * (plane ? kBytesPerParticle2d : kBytesPerParticle3d);
  // The search's cells are at least the kernel's support, 2 h >= 2 h_min = 2 min_factor eta spacing.
  const json& sph = config["sph"];
  const double h_min_m = sph["smoothing_length_min_factor"].get<double>() * sph["smoothing_length_factor"].get<double>() *
                         config["bed"]["spacing_m"].get<double>();
  e.search_cells = cells_over_domain(config, 2 * h_min_m);
  e.grid_cells = cells_over_domain(config, config["output"]["grid"]["cell_size_m"].get<double>());
  if (config.contains("air") && config["air"]["parameters"].contains("cell_size_m"))
    e.air_cells = cells_over_domain(config, config["air"]["parameters"]["cell_size_m"].get<double>());
  return e;
}

namespace {

/// A limit in bytes read from a cgroup file ("max" or a huge value: none).
double cgroup_limit_bytes(const std::string& file) {
  std::ifstream in(file);
  std::string text;
  if (!(in >> text) || text == "max") return HUGE_VAL;
  try {
    const double bytes = std::stod(text);
    return bytes > 0 && bytes < 1e18 ? bytes : HUGE_VAL;
  } catch (const std::exception&) {
    return HUGE_VAL;
  }
}

/// The memory limit of this process's cgroup (a container, a Slurm task's --mem), v2 or v1.
double cgroup_memory_limit_bytes() {
  std::ifstream in("/proc/self/cgroup");
  double limit = HUGE_VAL;
  for (std::string line; std::getline(in, line);) {
    const auto first = line.find(':'), second = line.find(':', first + 1);
    if (first == std::string::npos || second == std::string::npos) continue;
    const std::string controllers = line.substr(first + 1, second - first - 1), path = line.substr(second + 1);
    if (controllers.empty())
      limit = std::min(limit, cgroup_limit_bytes("/sys/fs/cgroup" + path + "/memory.max"));
    else if (controllers == "memory")
      limit = std::min(limit, cgroup_limit_bytes("/sys/fs/cgroup/memory" + path + "/memory.limit_in_bytes"));
  }
  return limit;
}

}  // namespace

ProcessMemoryLimit process_memory_limit() {
  ProcessMemoryLimit limit{double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE)), "this machine's memory"};
  if (const double cgroup = cgroup_memory_limit_bytes(); cgroup < limit.bytes)
    limit = {cgroup, "this process's cgroup memory limit (a container's, a Slurm task's --mem)"};
  rlimit address_space{};
  if (getrlimit(RLIMIT_AS, &address_space) == 0 && address_space.rlim_cur != RLIM_INFINITY &&
      double(address_space.rlim_cur) < limit.bytes)
    limit = {double(address_space.rlim_cur), "this process's address-space limit (ulimit -v)"};
  return limit;
}

void refuse_case_beyond_memory(const ResolvedCase& resolved) {
  const MemoryEstimate e = estimate_memory(resolved.config);
  double limit_GiB = resolved.config["run"]["max_memory_GiB"];
  std::string limited_by = "run.max_memory_GiB";
  if (limit_GiB == 0) {
    const ProcessMemoryLimit process = process_memory_limit();
    limit_GiB = process.bytes / kGiB;
    limited_by = process.source;
  }
  const double need_GiB = e.total_bytes() / kGiB;
  if (need_GiB > limit_GiB)
    throw InputError(fmt::format(
        "{}: /run/max_memory_GiB: expected a case that needs at most {:.3g} GiB ({}), found one that needs about {:.3g} "
        "GiB ({}); raise run.max_memory_GiB if the estimate is too high for this case",
        resolved.source, limit_GiB, limited_by, need_GiB, e.breakdown()));
}

}  // namespace grainflow
