#include "memory_estimate.hpp"

#include "allocation_error.hpp"
#include "input_error.hpp"
#include "model_factory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include <sys/resource.h>
#include <unistd.h>

namespace grainflow {

using nlohmann::json;

namespace {

constexpr double kBytesPerSearchCell = 16;  // the cell's start and count in the sorted lists
constexpr double kBytesPerGridCell = 8 * 20;  // the sampled fields, about 20 doubles a cell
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

/// A count or size for messages: "3.5e+06", or "more than 1.8e308" where it overflowed.
std::string amount_text(double value) {
  return std::isfinite(value) ? fmt::format("{:.3g}", value) : std::string("more than 1.8e308");
}

}  // namespace

double MemoryEstimate::total_bytes() const {
  double bytes = particle_bytes + search_cells * kBytesPerSearchCell + grid_cells * kBytesPerGridCell;
  for (const ModelGrid& g : model_grids) bytes += g.cells * g.bytes_per_cell;
  return bytes;
}

std::string MemoryEstimate::breakdown() const {
  std::string text = fmt::format("{} particles x {:.3g} KB", amount_text(particles),
                                 particle_bytes / std::max(particles, 1.0) / 1e3);
  text += fmt::format(", {} neighbour-search cells, {} output-grid cells", amount_text(search_cells),
                      amount_text(grid_cells));
  for (const ModelGrid& g : model_grids)
    if (g.cells > 0) text += fmt::format(", {} {} cells", amount_text(g.cells), g.name);
  return text;
}

std::pair<std::string, std::string> MemoryEstimate::largest_part() const {
  std::vector<std::pair<double, std::pair<std::string, std::string>>> parts = {
      {particle_bytes, {"/bed/counts", "the bed's particles"}},
      {search_cells * kBytesPerSearchCell, {"/bed/spacing_m over /geometry/domain", "the neighbour search's grid"}},
      {grid_cells * kBytesPerGridCell, {"/output/grid/cell_size_m over /geometry/domain", "the output grid"}},
  };
  for (const ModelGrid& g : model_grids)
    parts.push_back({g.cells * g.bytes_per_cell, {g.set_by + " over /geometry/domain", "the " + g.name + "'s grid"}});
  const auto* largest = &parts[0];
  for (const auto& part : parts)
    if (part.first > largest->first) largest = &part;
  return largest->second;
}

namespace {

/// What each chosen model's plugin says its grid will take (an air solver's cells), asked
/// through the SDK before any model is built.
std::vector<ModelGrid> model_grids(const ResolvedCase& resolved) {
  const json& domain = resolved.config["geometry"]["domain"];
  DomainBox box;
  for (int a = 0; a < 3; ++a) {
    box.min_m[a] = domain["min_m"][a].get<double>();
    box.max_m[a] = domain["max_m"][a].get<double>();
  }
  box.dimensions = resolved.config["dimensions"];
  std::vector<ModelGrid> grids;
  for (const ModelChoice* choice : resolved.models()) {
    const auto memory_need = choice->plugin->manifest->memory_need;
    if (!memory_need) continue;
    const MemoryNeed need = call_plugin(*choice, resolved.source, [&] { return memory_need(choice->parameters, box); });
    grids.push_back({choice->name, choice->json_path + "/parameters" + need.set_by, need.cells, need.bytes_per_cell});
  }
  return grids;
}

}  // namespace

MemoryEstimate estimate_memory(const ResolvedCase& resolved) {
  const json& config = resolved.config;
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
  e.model_grids = model_grids(resolved);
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

namespace {

/// A run.max_memory_GiB raised past what this process may use is honoured as far as the
/// system gives the memory: the estimate is allocated once, untouched, and freed. Where
/// the system refuses it (more than the machine's memory and swap, an address-space limit),
/// the case is refused now, by `check` too, instead of failing part way into building it.
void refuse_memory_the_system_refuses(const MemoryEstimate& e, const ResolvedCase& resolved) {
  const ProcessMemoryLimit process = process_memory_limit();
  if (e.total_bytes() <= process.bytes) return;
  void* (*volatile allocate)(std::size_t) = std::malloc;  // volatile: the probe is not optimised away
  if (void* probe = allocate(std::size_t(e.total_bytes()))) {
    std::free(probe);
    return;
  }
  throw AllocationError(fmt::format(
      "{}: /run/max_memory_GiB: cannot allocate about {}, this case's estimate ({}), which run.max_memory_GiB = {:.3g} "
      "GiB admits beyond the {} this process may use ({}): the system refused it; nothing was written",
      resolved.source, memory_text(e.total_bytes()), e.breakdown(), resolved.config["run"]["max_memory_GiB"].get<double>(),
      memory_text(process.bytes), process.source));
}

}  // namespace

void refuse_case_beyond_memory(const ResolvedCase& resolved) {
  const MemoryEstimate e = estimate_memory(resolved);
  double limit_GiB = resolved.config["run"]["max_memory_GiB"];
  std::string limited_by = "run.max_memory_GiB";
  if (limit_GiB == 0) {
    const ProcessMemoryLimit process = process_memory_limit();
    limit_GiB = process.bytes / kGiB;
    limited_by = process.source;
  }
  const double need_GiB = e.total_bytes() / kGiB;
  if (!(e.total_bytes() < kAddressableBytes)) {
    const auto [pointer, part] = e.largest_part();
    throw InputError(fmt::format(
        "{}: {}: expected a case that a 64-bit machine can hold (at most 2^64 bytes, {:.3g} GiB), found one that needs "
        "about {} GiB, most of it for {} ({}): the case is impossible, whatever run.max_memory_GiB says",
        resolved.source, pointer, kAddressableBytes / kGiB, amount_text(need_GiB), part, e.breakdown()));
  }
  if (need_GiB > limit_GiB)
    throw InputError(fmt::format(
        "{}: /run/max_memory_GiB: expected a case that needs at most {:.3g} GiB ({}), found one that needs about {:.3g} "
        "GiB ({}); raise run.max_memory_GiB if the estimate is too high for this case",
        resolved.source, limit_GiB, limited_by, need_GiB, e.breakdown()));
  refuse_memory_the_system_refuses(e, resolved);
}

}  // namespace grainflow
