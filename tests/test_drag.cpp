// The drag plugins against their published forms: the Cunningham slip factor (Davies 1945,
// model-notes section 3), Schiller-Naumann with the voidage correction of Eq 20-21, Stokes'
// law, and Gidaspow's blend of Ergun (1952) and Wen-Yu (1966).

#include "test_support.hpp"

#include <grainflow/drag.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace grainflow;
using nlohmann::json;

namespace {

constexpr double mu = 1.81e-5, rho_air = 1.205, Dp = 2e-4;

ModelPtr<DragLaw> drag_law(const std::string& name, const json& parameters = json::object(),
                           std::vector<std::string>* warnings = nullptr) {
  ModelContext context;
  context.particle_diameter_m = Dp;
  if (warnings) context.log_warning = [warnings](std::string_view m) { warnings->emplace_back(m); };
  return test::make_model<DragLaw>(PluginKind::drag, name, parameters, context);
}

DragState state(double void_fraction, double slip_m_per_s, double pressure_Pa = 101325) {
  DragState s;
  s.void_fraction = void_fraction;
  s.slip_speed_m_per_s = slip_m_per_s;
  s.gas_pressure_Pa = pressure_Pa;
  s.gas_density_kg_per_m3 = rho_air;
  s.gas_viscosity_Pa_s = mu;
  s.particle_diameter_m = Dp;
  return s;
}

/// Stokes' drag summed over the grains of a unit volume, 18 mu (1 - Phi) / Dp^2.
double stokes_beta(double void_fraction) { return 18 * mu * (1 - void_fraction) / (Dp * Dp); }

}  // namespace

TEST_CASE("Cunningham slip factor: about 1.0008 at 1 atm and 11.7 at 10 Pa for 200 um beads") {
  // Reference: Cc = 1 + Kn (1.257 + 0.4 exp(-1.1/Kn)), Kn = 2 lambda/Dp, lambda = 66 nm at
  // 1 atm scaled by 1/P; model-notes section 3 quotes Cc ~ 1 in air and 11.7 at 10 Pa.
  // The plugin's Cc is read as beta without slip over beta with it. Tolerance: 1e-4 at
  // 1 atm (the value is 1.00083), 0.1 at 10 Pa (the paper's 11.7 is rounded).
  for (const char* name : {"schiller_naumann", "stokes"}) {
    CAPTURE(name);
    const auto with = drag_law(name), without = drag_law(name, {{"slip_correction", false}});
    const auto cc = [&](double pressure) {
      const DragState s = state(0.99, 0.01, pressure);
      return without->exchange_coefficient_kg_per_m3_s(s) / with->exchange_coefficient_kg_per_m3_s(s);
    };
    CHECK(cc(101325) == doctest::Approx(1.00083).epsilon(1e-4).scale(0));
    CHECK(cc(10) == doctest::Approx(11.7).epsilon(0.1 / 11.7).scale(0));
  }
}

TEST_CASE("Schiller-Naumann: Stokes' law at small Re_p, the (1 + 0.15 Re^0.687) rise, xi(Phi) of Eq 21") {
  const auto plain = drag_law("schiller_naumann", {{"voidage_correction", false}, {"slip_correction", false}});
  // Reference: Eq 20 at Re_p -> 0 is Stokes' law; at Re_p = 1.3e-8 the inertial term
  // 0.15 Re^0.687 is 6e-7: tolerance 1e-6.
  CHECK(plain->exchange_coefficient_kg_per_m3_s(state(0.9, 1e-9)) == doctest::Approx(stokes_beta(0.9)).epsilon(1e-6).scale(0));
  // Reference: Schiller and Naumann (1933), Cd Re / 24 = 1 + 0.15 Re^0.687; at Re_p = 10, 1.7294.
  const double slip_re10 = 10 * mu / (rho_air * Dp);
  CHECK(plain->exchange_coefficient_kg_per_m3_s(state(0.9, slip_re10)) / stokes_beta(0.9) ==
        doctest::Approx(1 + 0.15 * std::pow(10.0, 0.687)).epsilon(1e-12).scale(0));
  // Reference: Eq 21, xi = 3.8 - 5.4/Phi + 2.6/Phi^2: 1 in the dilute limit, 6.55 at Phi = 0.4.
  const auto voidage = drag_law("schiller_naumann", {{"slip_correction", false}});
  for (auto [phi, xi] : {std::pair{1.0 - 1e-9, 1.0}, std::pair{0.4, 6.55}})
    CHECK(voidage->exchange_coefficient_kg_per_m3_s(state(phi, 1e-6)) /
              plain->exchange_coefficient_kg_per_m3_s(state(phi, 1e-6)) ==
          doctest::Approx(xi).epsilon(1e-6).scale(0));
}

TEST_CASE("Gidaspow: Ergun's pressure drop in a packed bed, Wen-Yu's single grain when dilute") {
  const auto gidaspow = drag_law("gidaspow");
  // Reference: Ergun (1952), dP/L = 150 mu U (1-e)^2 / (e^3 Dp^2) + 1.75 rho U^2 (1-e) / (e^3 Dp)
  // for superficial velocity U through a bed of void fraction e; in the volume-averaged
  // balance of a bed at rest dP/L = beta u / Phi with u = U / Phi (Eq 18). Tolerance 1e-12.
  const double e = 0.4, superficial = 0.05;
  const double ergun = 150 * mu * superficial * std::pow(1 - e, 2) / (std::pow(e, 3) * Dp * Dp) +
                       1.75 * rho_air * superficial * superficial * (1 - e) / (std::pow(e, 3) * Dp);
  const double beta = gidaspow->exchange_coefficient_kg_per_m3_s(state(e, superficial / e));
  CHECK(beta * (superficial / e) / e == doctest::Approx(ergun).epsilon(1e-12).scale(0));
  // Reference: in the dilute limit Wen-Yu is the Schiller-Naumann drag on lone grains; at
  // Phi = 0.999 the two differ by Phi^-2.65 and Re's factor Phi: tolerance 0.5 %.
  const auto lone = drag_law("schiller_naumann", {{"voidage_correction", false}, {"slip_correction", false}});
  const DragState dilute = state(0.999, 0.5);
  CHECK(gidaspow->exchange_coefficient_kg_per_m3_s(dilute) ==
        doctest::Approx(lone->exchange_coefficient_kg_per_m3_s(dilute)).epsilon(5e-3).scale(0));
}

TEST_CASE("the drag laws warn once when a run leaves their range of validity") {
  std::vector<std::string> warnings;
  const auto sn = drag_law("schiller_naumann", json::object(), &warnings);
  const double slip_re2000 = 2000 * mu / (rho_air * Dp);
  sn->exchange_coefficient_kg_per_m3_s(state(0.5, 1.0));  // Re_p 13: inside
  CHECK(warnings.empty());
  for (int i = 0; i < 3; ++i) sn->exchange_coefficient_kg_per_m3_s(state(0.5, slip_re2000));
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("Re_p") != std::string::npos);

  warnings.clear();
  const auto stokes = drag_law("stokes", json::object(), &warnings);
  stokes->exchange_coefficient_kg_per_m3_s(state(0.9, 0.01));  // Re_p 0.13: inside
  for (int i = 0; i < 3; ++i) stokes->exchange_coefficient_kg_per_m3_s(state(0.9, 1.0));
  CHECK(warnings.size() == 1);
}
