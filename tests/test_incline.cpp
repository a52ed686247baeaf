// The incline of cases/validation/incline_2d.json made short: a mu_i layer 5 mm thick (32 x 8
// particles at 0.625 mm, the lattice perturbed by seed 1) on the case's no-slip base at 23
// degrees, its wave speed 10 m/s, to 2 s, the layer_flow observer averaging from 1.2 s.
//
// Reference: mu(I)'s steady Bagnold profile (GDR MiDi, Eur. Phys. J. E 14, 2004; Jop,
// Forterre & Pouliquen, J. Fluid Mech. 541, 2005), with the layer's measured thickness H and
// packing phi: I_theta = I_0 (tan theta - mu_s) / (mu_2 - tan theta) = 0.0576 and the depth
// average u = 0.4 (I_theta / d) sqrt(phi g cos theta) H^1.5, 0.095 m/s for H = 5 mm.
// What the method gives (docs/validation.md, "Incline"): this thinner, shorter layer flows at
// 0.79 of it with Balsara's switch, mu_i's default, and at 0.58 with Monaghan's term on every
// pair (2026-12-23). The test holds bands around those: balsara within 0.7-0.95 (below 1:
// without any term the 10 mm layer settles at 0.80, the rest is the method's, not the term's),
// monaghan at least 0.1 below balsara, so that a change that brings back the term's shear
// viscosity, or lets the noise run away, fails; and the profile rises from the base to the
// surface in every bin.
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

using namespace grainflow;
using nlohmann::json;

namespace {

/// The short incline with `stabilisation` and any further settings; returns its summary.json.
json short_incline(const std::string& stabilisation, std::vector<std::string> settings = {}) {
  for (std::string s : {"bed.counts=[32,1,8]", "run.seed=1", "run.end_time_s=2.0", "output.snapshot_interval_s=0",
                        "observers.0.parameters.average_from_s=1.2"})
    settings.push_back(s);
  settings.push_back("sph.stabilisation=" + stabilisation);
  const ResolvedCase resolved =
      resolve_case(read_case(test::source_dir() / "cases" / "validation" / "incline_2d.json", settings),
                   test::registry());
  Simulation simulation(resolved);
  test::TempDir out("grainflow-incline");
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);
  json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  return summary;
}

/// mu(I)'s depth-averaged speed for the case's slope and mu_i's defaults [m/s].
double analytic_speed(double thickness_m, double packing) {
  const double theta = std::atan2(3.833072, 9.030153), tan_theta = std::tan(theta);
  const double mu_s = 0.38, mu_2 = 0.64, I_0 = 0.279, d = 2e-4;
  const double inertial = I_0 * (tan_theta - mu_s) / (mu_2 - tan_theta);
  return 0.4 * (inertial / d) * std::sqrt(packing * 9.81 * std::cos(theta)) * std::pow(thickness_m, 1.5);
}

double speed_over_analytic(const json& layer) {
  return layer["mean_velocity_m_per_s"].get<double>() /
         analytic_speed(layer["thickness_m"].get<double>(), layer["packing_fraction"].get<double>());
}

}  // namespace

TEST_CASE("incline: mu_i with Balsara's switch flows at most of its law's speed, with Monaghan's term below it") {
  const json balsara = short_incline("balsara")["layer"];
  const json monaghan = short_incline("monaghan")["layer"];
  CHECK(balsara["thickness_m"].get<double>() == doctest::Approx(0.005).epsilon(0.05).scale(0));
  const double balsara_ratio = speed_over_analytic(balsara), monaghan_ratio = speed_over_analytic(monaghan);
  MESSAGE("speed over mu(I)'s: balsara ", balsara_ratio, ", monaghan ", monaghan_ratio);
  CHECK(balsara_ratio > 0.7);
  CHECK(balsara_ratio < 0.95);
  CHECK(monaghan_ratio < balsara_ratio - 0.1);
  const json& profile = balsara["profile"];
  for (std::size_t k = 1; k < profile.size(); ++k)
    CHECK(profile[k]["velocity_m_per_s"].get<double>() > profile[k - 1]["velocity_m_per_s"].get<double>());
}

TEST_CASE("incline: with a wider kernel the base holds its first row only where its traction is extrapolated") {
  // Reference: mu(I)'s speed, as above, and a no-slip base at rest: the profile rises from
  // the base in every bin. With h = 1.3 h0 (sph.smoothing_length_factor; 20 neighbours in
  // 2-D) and the base's ghosts copying the stress, the stress field is even about the base,
  // its divergence there zero where the weight asks rho_b g, and the first rows slip: the
  // first bin of z / H ran faster than the second (0.094 against 0.067 m/s) and the layer at
  // 1.28 of mu(I)'s speed (2026-12-24). With the traction continued across the base by the
  // weight (ghost_stress "extrapolated"; Adami, Hu & Adams 2012) it flowed at 0.98 of it,
  // the profile rising in every bin. Tolerance: 0.90-1.10 (seed 1; the 10 mm layer's
  // replicates agree within 1 %, and this 5 mm layer's base and surface zones, 2.6 rows
  // each, are a third of its 8 rows).
  const json copied = short_incline("balsara", {"sph.smoothing_length_factor=1.3"})["layer"];
  const json extrapolated = short_incline("balsara", {"sph.smoothing_length_factor=1.3",
                                                      "boundary.parameters.ghost_stress=extrapolated"})["layer"];
  const double ratio = speed_over_analytic(extrapolated);
  MESSAGE("speed over mu(I)'s with h = 1.3 h0: copied ", speed_over_analytic(copied), ", extrapolated ", ratio);
  CHECK(copied["profile"][0]["velocity_m_per_s"].get<double>() > copied["profile"][1]["velocity_m_per_s"].get<double>());
  CHECK(ratio > 0.9);
  CHECK(ratio < 1.1);
  const json& profile = extrapolated["profile"];
  for (std::size_t k = 1; k < profile.size(); ++k)
    CHECK(profile[k]["velocity_m_per_s"].get<double>() > profile[k - 1]["velocity_m_per_s"].get<double>());
}
