// Plugin "schiller_naumann": the paper's drag (section 2.2, Eq 20, 21):
//   S_p = n xi(Phi) 3 pi mu Dp (1 + 0.15 Re_p^0.687) (u - u_p) / Cc,   Re_p = Dp |u - u_p| rho / mu,
// n = (1 - Phi) / (pi Dp^3 / 6) the number density of grains, so the exchange coefficient is
//   beta = 18 mu (1 - Phi) xi(Phi) (1 + 0.15 Re_p^0.687) / (Dp^2 Cc),
// with Umekage and Yu's voidage correction xi(Phi) = 3.8 - 5.4/Phi + 2.6/Phi^2 (Eq 21) and the
// Cunningham slip factor Cc. Valid for Re_p < 1000 (Schiller and Naumann) and packing below
// 0.74 (Eq 21); a run that leaves that range is warned once.

#include <gas_slip.hpp>

#include <grainflow/drag.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <atomic>
#include <cmath>

namespace {

const char* const kSchema = "{\"type\": \"object\", \"properties\": {"
                            "\"voidage_correction\": {\"type\": \"boolean\", \"default\": true, "
                            "\"description\": \"Multiply by xi(Phi) of Eq 21.\"}, " GRAINFLOW_SLIP_SCHEMA_ENTRIES "}}";

class SchillerNaumann final : public grainflow::DragLaw {
 public:
  SchillerNaumann(const grainflow::ModelContext& context, const nlohmann::json& p)
      : context_(context),
        voidage_correction_(p.at("voidage_correction")),
        slip_correction_(p.at("slip_correction")),
        mean_free_path_1atm_m_(p.at("mean_free_path_1atm_m")) {}

  double exchange_coefficient_kg_per_m3_s(const grainflow::DragState& s) const override {
    const double reynolds = s.particle_diameter_m * s.slip_speed_m_per_s * s.gas_density_kg_per_m3 / s.gas_viscosity_Pa_s;
    if (!warned_.load(std::memory_order_relaxed) && (reynolds > 1000 || s.void_fraction < 0.26)) {
      if (!warned_.exchange(true))
        context_.log_warning(fmt::format("schiller_naumann: Re_p = {:.3g}, packing {:.3f}: outside the range of the "
                                         "correlation (Re_p < 1000, packing < 0.74)",
                                         reynolds, 1 - s.void_fraction));
    }
    const double phi = s.void_fraction;
    const double xi = voidage_correction_ ? 3.8 - 5.4 / phi + 2.6 / (phi * phi) : 1.0;  // Eq 21
    const double cc = slip_correction_ ? grainflow::drag::cunningham_slip_factor(s.gas_pressure_Pa, s.particle_diameter_m,
                                                                                 mean_free_path_1atm_m_)
                                       : 1.0;
    return 18.0 * s.gas_viscosity_Pa_s * (1.0 - phi) * xi * (1.0 + 0.15 * std::pow(reynolds, 0.687)) /
           (s.particle_diameter_m * s.particle_diameter_m * cc);  // Eq 20
  }

 private:
  grainflow::ModelContext context_;
  bool voidage_correction_, slip_correction_;
  double mean_free_path_1atm_m_;
  mutable std::atomic<bool> warned_{false};
};

}  // namespace

GRAINFLOW_PLUGIN(SchillerNaumann, "schiller_naumann", "1.0.0",
                 "Schiller-Naumann drag with the voidage correction of Eq 21 and the Cunningham slip factor (Eq 20)",
                 kSchema)
