#include "sph_settings.hpp"

#include "json_vector.hpp"

namespace grainflow {

using nlohmann::json;

namespace {

struct NumberKey {
  const char* key;
  double SphSettings::*member;
};
constexpr NumberKey kNumbers[] = {
    {"courant_number", &SphSettings::courant_number},
    {"force_time_step_factor", &SphSettings::force_time_step_factor},
    {"min_time_step_s", &SphSettings::min_time_step_s},
    {"artificial_viscosity_alpha", &SphSettings::artificial_viscosity_alpha},
    {"artificial_viscosity_beta", &SphSettings::artificial_viscosity_beta},
    {"half_sphere_radius_factor", &SphSettings::half_sphere_radius_factor},
    {"smoothing_length_factor", &SphSettings::smoothing_length_factor},
    {"smoothing_length_min_factor", &SphSettings::smoothing_length_min_factor},
    {"smoothing_length_max_factor", &SphSettings::smoothing_length_max_factor},
    {"neighbour_skin_factor", &SphSettings::neighbour_skin_factor},
};


}  // namespace

SphSettings sph_settings(const json& c, const Geometry& geometry, Stabilisation law_default) {
  const json& sph = c.at("sph");
  SphSettings s;
  for (const NumberKey& k : kNumbers) s.*(k.member) = sph.at(k.key).get<double>();
  s.stabilisation = law_default;
  for (Stabilisation named : {Stabilisation::monaghan, Stabilisation::balsara})
    if (sph.contains("stabilisation") && sph["stabilisation"] == stabilisation_name(named)) s.stabilisation = named;
  s.deformation_gradient = sph.at("deformation_gradient") == "half_sphere" ? DeformationGradientMethod::half_sphere
                                                                           : DeformationGradientMethod::rate_integration;
  s.integrator = sph.at("integrator") == "leapfrog" ? Integrator::leapfrog : Integrator::midpoint_rk2;
  s.velocity_gradient_correction = sph.at("velocity_gradient_correction");

  const double rho_p = c.at("material").at("particle_density_kg_per_m3");
  const double spacing = c.at("bed").at("spacing_m"), packing = c.at("bed").at("packing_fraction");
  s.particle_density_kg_per_m3 = rho_p;
  s.dimensions = c.at("dimensions");
  s.slab_depth_m = geometry.domain_max_m[1] - geometry.domain_min_m[1];
  s.particle_mass_kg = packing * rho_p * spacing * spacing * (s.dimensions == 2 ? s.slab_depth_m : spacing);
  s.lattice_spacing_m = spacing;
  s.gravity_m_per_s2 = json_vector3(c.at("gravity_m_per_s2"));
  s.domain_min_m = geometry.domain_min_m;
  s.domain_max_m = geometry.domain_max_m;
  return s;
}

const char* stabilisation_name(Stabilisation s) {
  switch (s) {
    case Stabilisation::monaghan: return "monaghan";
    case Stabilisation::balsara: return "balsara";
  }
  return "?";
}

std::vector<std::string> sph_settings_keys() {
  std::vector<std::string> keys;
  for (const NumberKey& k : kNumbers) keys.emplace_back(k.key);
  for (const char* k : {"deformation_gradient", "integrator", "velocity_gradient_correction", "stabilisation"}) keys.emplace_back(k);
  return keys;
}

}  // namespace grainflow
