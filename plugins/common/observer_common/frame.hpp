#pragma once
// The observers' frame: up against gravity, a horizontal profile axis along which free
// surfaces are traced, and the depth direction that completes them; positions along them.

#include <grainflow/boundary.hpp>
#include <grainflow/geometry.hpp>
#include <grainflow/plugin.hpp>

#include <Eigen/Core>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace grainflow {

struct VerticalFrame {
  Eigen::Vector3d up, across, depth;  ///< unit vectors: -g/|g|, the profile axis, up x across

  /// From the case's gravity and a parameter holding the profile axis [x, y, z] (its JSON
  /// path `axis_path` for the errors).
  VerticalFrame(const Eigen::Vector3d& gravity_m_per_s2, const nlohmann::json& axis, const std::string& axis_path) {
    if (!(gravity_m_per_s2.norm() > 0))
      throw ParameterError("", "expected gravity (the case's gravity_m_per_s2) to tell up from down, found none");
    up = -gravity_m_per_s2.normalized();
    across = Eigen::Vector3d(axis[0].get<double>(), axis[1].get<double>(), axis[2].get<double>());
    if (!(across.norm() > 0) || std::abs(across.normalized().dot(up)) > 1e-9)
      throw ParameterError(axis_path, fmt::format("expected a direction perpendicular to gravity, found [{}, {}, {}]",
                                                  across[0], across[1], across[2]));
    across.normalize();
    depth = up.cross(across);
  }
};

/// e . x_i, the position of particle i along e.
inline double component(const ParticleView& v, std::size_t i, const Eigen::Vector3d& e) {
  return e[0] * v.position_m[0][i] + e[1] * v.position_m[1][i] + e[2] * v.position_m[2][i];
}

/// The range of e . x over the box [lower, upper].
inline std::array<double, 2> box_range(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper,
                                       const Eigen::Vector3d& e) {
  std::array<double, 2> range = {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner(c & 1 ? upper[0] : lower[0], c & 2 ? upper[1] : lower[1], c & 4 ? upper[2] : lower[2]);
    range[0] = std::min(range[0], corner.dot(e));
    range[1] = std::max(range[1], corner.dot(e));
  }
  return range;
}

/// A box region of the domain an observer measures in: the parameters region_min_m and
/// region_max_m ([x, y, z], default the domain's corners).
struct Region {
  Eigen::Vector3d min_m, max_m;

  Region(const Geometry& geometry, const nlohmann::json& parameters) {
    const auto corner = [&](const char* key, const Eigen::Vector3d& fallback) {
      if (!parameters.contains(key)) return fallback;
      const nlohmann::json& c = parameters[key];
      return Eigen::Vector3d(c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
    };
    min_m = corner("region_min_m", geometry.domain_min_m);
    max_m = corner("region_max_m", geometry.domain_max_m);
    for (int a = 0; a < 3; ++a)
      if (!(min_m[a] < max_m[a]))
        throw ParameterError("/region_max_m", fmt::format("expected a box with max above min along every axis, found "
                                                          "[{}, {}] along {}",
                                                          min_m[a], max_m[a], "xyz"[a]));
  }
  bool contains(const Eigen::Vector3d& x) const {
    return (x.array() >= min_m.array()).all() && (x.array() < max_m.array()).all();
  }
  /// The range of e . x over the box.
  std::array<double, 2> range(const Eigen::Vector3d& e) const { return box_range(min_m, max_m, e); }
};

/// The schema's properties of a Region, to splice into an observer's schema literal.
#define GRAINFLOW_REGION_SCHEMA_PROPERTIES                                                                    \
  "\"region_min_m\": {\"type\": \"array\", \"unit\": \"m\", \"minItems\": 3, \"maxItems\": 3, "               \
  "\"items\": {\"type\": \"number\"}, \"description\": \"Lower corner of the box [x, y, z] measured in.\", "  \
  "\"absent\": \"the domain's\"}, \"region_max_m\": {\"type\": \"array\", \"unit\": \"m\", \"minItems\": 3, " \
  "\"maxItems\": 3, \"items\": {\"type\": \"number\"}, \"description\": \"Upper corner of that box.\", "      \
  "\"absent\": \"the domain's\"},"

/// The range of e . x over the domain.
inline std::array<double, 2> domain_range(const Geometry& geometry, const Eigen::Vector3d& e) {
  return box_range(geometry.domain_min_m, geometry.domain_max_m, e);
}

}  // namespace grainflow
