#pragma once
// The case's "geometry" section made into the Geometry every model sees: the domain's six
// faces, the case's patches (rectangles and convex polygons) and the patches that the
// generators (hopper_bottom) produce, each checked for what the schema cannot check.

#include <grainflow/geometry.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace grainflow {

/// Builds the geometry from the validated "geometry" section (defaults filled in). Throws
/// InputError naming `source` and the JSON path of what is wrong.
Geometry build_geometry(const nlohmann::json& section, int dimensions, const std::string& source);

/// The same from a "geometry" section as a user writes it (validated against the case
/// schema's geometry node first), for tests and tools.
Geometry geometry_from_json(const nlohmann::json& section, int dimensions = 3);

/// One line per patch (name, type, shape, where), for the log.
std::string describe_geometry(const Geometry& geometry);

}  // namespace grainflow
