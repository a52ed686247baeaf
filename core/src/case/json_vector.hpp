#pragma once
// A case's [x, y, z] array as a vector (the array validated to three numbers).

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace grainflow {

inline Eigen::Vector3d json_vector3(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

}  // namespace grainflow
