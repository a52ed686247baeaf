#pragma once
// The memory a case will need, estimated from its sizes before anything is allocated, so
// that a case beyond the machine (counts of 1000^3, a domain of a million metres, a grid of
// 1e-9 m cells) is refused with the estimate instead of ending in bad_alloc.

#include "case.hpp"

#include <string>
#include <utility>
#include <vector>

namespace grainflow {

/// A grid a model keeps (the air's), as its plugin estimates it (PluginManifest::memory_need).
struct ModelGrid {
  std::string name;    ///< the model's name in the case: "air", an observer's name
  std::string set_by;  ///< the key that sets its size, "/air/parameters/cell_size_m"
  double cells = 0;
  double bytes_per_cell = 0;
};

struct MemoryEstimate {
  double particles = 0;          ///< the bed's lattice points (an upper bound: a seed keeps fewer)
  double particle_bytes = 0;     ///< their fields, work arrays and neighbour pairs
  double search_cells = 0;       ///< cells of the neighbour search's grid over the domain
  double grid_cells = 0;         ///< cells of the output grid (output.grid)
  std::vector<ModelGrid> model_grids;  ///< the grids of the models whose plugins say what they take
  double total_bytes() const;
  /// "9000 particles x 3.5 KB + ..." for the message.
  std::string breakdown() const;
  /// The part that needs the most, as the keys that set it and its name ("/bed/spacing_m
  /// over /geometry/domain", "the neighbour search's grid"), for a case no machine can hold.
  std::pair<std::string, std::string> largest_part() const;
};

/// The most bytes a 64-bit machine can address: a case that needs more is impossible,
/// whatever run.max_memory_GiB says.
constexpr double kAddressableBytes = 18446744073709551616.0;  // 2^64

/// Bytes per particle, measured as the peak resident memory of runs of the column at 9000
/// and 72,000 particles (3-D: 2.9 KB) and of a plane column of 30,000 (2-D: 1.7 KB), with a
/// margin of a fifth for walls' ghosts and laws with more state.
constexpr double kBytesPerParticle3d = 3.5e3, kBytesPerParticle2d = 2.1e3;

/// From the case's sizes and what its models' plugins say they will take, before any model
/// is built. Throws InputError where a plugin refuses its parameters.
MemoryEstimate estimate_memory(const ResolvedCase& resolved);

/// The memory this process may use: the least of the machine's physical memory, its
/// cgroup's limit (a container, a Slurm task's --mem) and its address-space limit.
struct ProcessMemoryLimit {
  double bytes;
  std::string source;  ///< which of the three, for messages
};
ProcessMemoryLimit process_memory_limit();

/// Throws InputError, naming /run/max_memory_GiB and the estimate, when the case needs more
/// than run.max_memory_GiB (0: the memory this process may use, process_memory_limit());
/// naming the keys of its largest part when it needs more than kAddressableBytes (no limit
/// admits it). Throws AllocationError where run.max_memory_GiB admits more than this
/// process may use and the system will not give the estimate (a probe allocation).
void refuse_case_beyond_memory(const ResolvedCase& resolved);

}  // namespace grainflow
