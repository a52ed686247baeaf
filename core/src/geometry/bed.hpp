#pragma once
// The initial bed: a regular lattice of particles at rest (case section "bed"), optionally
// only the part of it that a seed point reaches without crossing a wall (fill_from_m).

#include <grainflow/geometry.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace grainflow {

struct BedLattice {
  std::size_t particle_count = 0;          ///< the particles of the whole bed
  std::size_t first_particle = 0;          ///< the index in the bed of positions[0]
  std::vector<Eigen::Vector3d> positions;  ///< particles first_particle, first_particle + 1, ...
};

/// Which of a bed's particles to list: the first one and how many.
struct BedShare {
  std::size_t first = 0;
  std::size_t count = std::numeric_limits<std::size_t>::max();
};
/// Chooses the share from the bed's particle count (a rank's block, `check`'s sample).
using ChooseBedShare = std::function<BedShare(std::size_t particle_count)>;

/// The bed's particles, x fastest. In 2-D every particle lies on the domain's mid-plane in
/// y. The positions returned are the share `choose` picks once the particles are counted
/// (all of them without it); counting the rest allocates nothing but a byte per lattice
/// point when the bed is filled from a seed. Throws InputError (naming `source`) for a
/// lattice outside the domain or one that does not fit the dimensions.
BedLattice bed_lattice(const nlohmann::json& bed, const Geometry& geometry, const std::string& source,
                       const ChooseBedShare& choose = {});

}  // namespace grainflow
