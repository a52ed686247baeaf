// The core's settings come from the case schema, declared once: every key of the "sph"
// section is read into SphSettings (sph_settings_keys() lists exactly the schema's keys), the
// struct has no defaults of its own (all zero), and a case with no "sph" section gives the
// schema's defaults.
#include "sph_settings.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>

using namespace grainflow;
using nlohmann::json;

TEST_CASE("the solver's settings are the schema's \"sph\" section, key for key, with the schema's defaults") {
  std::vector<std::string> schema_keys;
  for (const auto& [key, _] : case_schema()["properties"]["sph"]["properties"].items()) schema_keys.push_back(key);
  std::vector<std::string> read = sph_settings_keys();
  std::sort(schema_keys.begin(), schema_keys.end());
  std::sort(read.begin(), read.end());
  CHECK(read == schema_keys);

  // No default in the struct that could differ from the schema's.
  const SphSettings blank;
  CHECK(blank.courant_number == 0);
  CHECK(blank.artificial_viscosity_alpha == 0);
  CHECK(blank.smoothing_length_max_factor == 0);
  CHECK(!blank.velocity_gradient_correction);

  const ResolvedCase resolved = test::resolve(json::parse(R"({
    "geometry": {"domain": {"min_m": [0, 0, 0], "max_m": [0.02, 0.005, 0.02]}},
    "bed": {"min_m": [0, 0, 0], "counts": [8, 2, 4], "spacing_m": 2.5e-3}})"));
  const Geometry geometry = build_geometry(resolved.config["geometry"], 3, "test");
  const SphSettings s = sph_settings(resolved.config, geometry, Stabilisation::balsara);
  const auto& defaults = case_schema()["properties"]["sph"]["properties"];
  CHECK(s.courant_number == defaults["courant_number"]["default"].get<double>());
  CHECK(s.neighbour_skin_factor == defaults["neighbour_skin_factor"]["default"].get<double>());
  CHECK((s.deformation_gradient == DeformationGradientMethod::rate_integration) ==
        (defaults["deformation_gradient"]["default"] == "rate_integration"));
  CHECK((s.integrator == Integrator::leapfrog) == (defaults["integrator"]["default"] == "leapfrog"));
  // The stabilisation has no schema default: the law's, unless the case names one.
  CHECK(!defaults["stabilisation"].contains("default"));
  CHECK(s.stabilisation == Stabilisation::balsara);
  CHECK(sph_settings(resolved.config, geometry, Stabilisation::monaghan).stabilisation == Stabilisation::monaghan);
  json named = resolved.config;
  named["sph"]["stabilisation"] = "monaghan";
  CHECK(sph_settings(named, geometry, Stabilisation::balsara).stabilisation == Stabilisation::monaghan);
  // What follows from the rest of the case: m0 = packing rho_p h0^3 (bed and material defaults).
  CHECK(s.particle_mass_kg == doctest::Approx(0.6 * 2500 * std::pow(2.5e-3, 3)).epsilon(1e-12).scale(0));
}
