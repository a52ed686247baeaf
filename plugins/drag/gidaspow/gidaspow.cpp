// Plugin "gidaspow": the drag of two-fluid and CFD-DEM codes (Gidaspow 1994): Ergun's
// packed-bed law where the void fraction is below ergun_void_fraction_limit (0.8), Wen and
// Yu's dilute law above it, with Phi the void fraction, eps = 1 - Phi, Re = Phi rho Dp |u - u_p| / mu:
//   Ergun:  beta = 150 eps^2 mu / (Phi Dp^2) + 1.75 eps rho |u - u_p| / Dp
//   Wen-Yu: beta = 3/4 Cd eps Phi rho |u - u_p| Phi^-2.65 / Dp,
//           Cd = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, 0.44 above.
// Defined for every void fraction and Reynolds number (the switch between the two laws is
// discontinuous, as in the original); no gas slip.

#include <grainflow/drag.hpp>
#include <grainflow/plugin.hpp>

#include <algorithm>
#include <cmath>

namespace {

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "ergun_void_fraction_limit": {"type": "number", "unit": "1", "default": 0.8, "exclusiveMinimum": 0, "maximum": 1,
      "description": "Below this void fraction Ergun's law applies, above it Wen and Yu's."}
  }
})json";

class Gidaspow final : public grainflow::DragLaw {
 public:
  Gidaspow(const grainflow::ModelContext&, const nlohmann::json& p) : limit_(p.at("ergun_void_fraction_limit")) {}

  double exchange_coefficient_kg_per_m3_s(const grainflow::DragState& s) const override {
    const double phi = s.void_fraction, eps = 1.0 - phi, d = s.particle_diameter_m;
    const double mu = s.gas_viscosity_Pa_s, rho = s.gas_density_kg_per_m3, slip = s.slip_speed_m_per_s;
    if (phi < limit_) return 150.0 * eps * eps * mu / (phi * d * d) + 1.75 * eps * rho * slip / d;
    const double reynolds = phi * rho * d * slip / mu;
    // At zero slip, Cd Re -> 24: beta keeps its Stokes limit.
    const double cd_times_re = reynolds < 1000 ? 24.0 * (1.0 + 0.15 * std::pow(reynolds, 0.687)) : 0.44 * reynolds;
    return 0.75 * cd_times_re * eps * mu * std::pow(phi, -2.65) / (d * d);
  }

 private:
  double limit_;
};

}  // namespace

GRAINFLOW_PLUGIN(Gidaspow, "gidaspow", "1.0.0", "Gidaspow drag: Ergun in packed beds, Wen and Yu where dilute",
                 kSchema)
