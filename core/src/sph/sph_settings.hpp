#pragma once
// The solver's settings from a validated case: the "sph" section key by key (the case
// schema holds the only defaults; a test checks that every key of the section is read)
// and what follows from the material, the bed and the geometry.

#include "sph_solver.hpp"

#include <grainflow/geometry.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace grainflow {

/// `config` is the whole validated case (defaults filled in); `law_default` is the
/// stabilisation taken where the case names none (the law's default_stabilisation()).
SphSettings sph_settings(const nlohmann::json& config, const Geometry& geometry, Stabilisation law_default);

/// The case's word for a stabilisation ("monaghan" or "balsara").
const char* stabilisation_name(Stabilisation s);

/// The keys of the "sph" section that sph_settings() reads.
std::vector<std::string> sph_settings_keys();

}  // namespace grainflow
