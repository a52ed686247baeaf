#pragma once
// The initial bed: a regular lattice of particles at rest (case section "bed"), optionally
// only the part of it that a seed point reaches without crossing a wall (fill_from_m).

#include <grainflow/geometry.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace grainflow {

struct BedLattice {
  std::size_t particle_count = 0;          ///< the particles of the whole bed
  std::vector<Eigen::Vector3d> positions;  ///< particles first, first + 1, ... (at most `keep_at_most`)
};

/// The bed's particles, x fastest. In 2-D every particle lies on the domain's mid-plane in
/// y. The positions returned are those of particles `first` to `first + keep_at_most - 1`
/// (`check` builds a sample of the bed; a rank of many its share); counting the rest
/// allocates nothing but a byte per lattice point when the bed is filled from a seed. Throws
/// InputError (naming `source`) for a lattice outside the domain or one that does not fit
/// the dimensions.
BedLattice bed_lattice(const nlohmann::json& bed, const Geometry& geometry, const std::string& source,
                       std::size_t first = 0, std::size_t keep_at_most = std::numeric_limits<std::size_t>::max());

}  // namespace grainflow
