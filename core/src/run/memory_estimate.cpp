#include "memory_estimate.hpp"

#include "input_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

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
  // The search's cells are at least the kernel's support, 2 h >= 2 h_min.
  const double spacing = config["bed"]["spacing_m"];
  e.search_cells = cells_over_domain(config, 2 * config["sph"]["smoothing_length_min_factor"].get<double>() * spacing);
  e.grid_cells = cells_over_domain(config, config["output"]["grid"]["cell_size_m"].get<double>());
  if (config.contains("air") && config["air"]["parameters"].contains("cell_size_m"))
    e.air_cells = cells_over_domain(config, config["air"]["parameters"]["cell_size_m"].get<double>());
  return e;
}

void refuse_case_beyond_memory(const ResolvedCase& resolved) {
  const MemoryEstimate e = estimate_memory(resolved.config);
  double limit_GiB = resolved.config["run"]["max_memory_GiB"];
  const bool machine = limit_GiB == 0;
  if (machine) limit_GiB = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE)) / kGiB;
  const double need_GiB = e.total_bytes() / kGiB;
  if (need_GiB > limit_GiB)
    throw InputError(fmt::format(
        "{}: /run/max_memory_GiB: expected a case that needs at most {:.3g} GiB ({}), found one that needs about {:.3g} "
        "GiB ({}); raise run.max_memory_GiB if the estimate is too high for this case",
        resolved.source, limit_GiB, machine ? "this machine's memory" : "run.max_memory_GiB", need_GiB, e.breakdown()));
}

}  // namespace grainflow
