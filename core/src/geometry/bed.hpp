#pragma once
// The initial bed: a regular lattice of particles at rest (case section "bed"), optionally
// only the part of it that a seed point reaches without crossing a wall (fill_from_m).

#include <grainflow/geometry.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace grainflow {

/// The particles' positions, x fastest. In 2-D every particle lies on the domain's
/// mid-plane in y. Throws InputError (naming `source`) for a lattice outside the domain or
/// one that does not fit the dimensions.
std::vector<Eigen::Vector3d> bed_lattice(const nlohmann::json& bed, const Geometry& geometry,
                                         const std::string& source);

}  // namespace grainflow
