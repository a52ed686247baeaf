// Plugin "stokes": Stokes drag on each grain, summed over the grains in a unit volume,
//   beta = 18 mu (1 - Phi) / (Dp^2 Cc),
// the creeping-flow limit of Schiller-Naumann without the voidage correction. Valid for
// Re_p < 1 and dilute suspensions; a run that leaves Re_p < 1 is warned once.

#include <gas_slip.hpp>

#include <grainflow/drag.hpp>
#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <atomic>

namespace {

const char* const kSchema = "{\"type\": \"object\", \"properties\": {" GRAINFLOW_SLIP_SCHEMA_ENTRIES "}}";

class Stokes final : public grainflow::DragLaw {
 public:
  Stokes(const grainflow::ModelContext& context, const nlohmann::json& p)
      : context_(context), slip_correction_(p.at("slip_correction")), mean_free_path_1atm_m_(p.at("mean_free_path_1atm_m")) {}

  double exchange_coefficient_kg_per_m3_s(const grainflow::DragState& s) const override {
    const double reynolds = s.particle_diameter_m * s.slip_speed_m_per_s * s.gas_density_kg_per_m3 / s.gas_viscosity_Pa_s;
    if (reynolds > 1 && !warned_.exchange(true))
      context_.log_warning(fmt::format("stokes: Re_p = {:.3g}, outside the creeping-flow range (Re_p < 1)", reynolds));
    const double cc = slip_correction_ ? grainflow::drag::cunningham_slip_factor(s.gas_pressure_Pa, s.particle_diameter_m,
                                                                                 mean_free_path_1atm_m_)
                                       : 1.0;
    return 18.0 * s.gas_viscosity_Pa_s * (1.0 - s.void_fraction) / (s.particle_diameter_m * s.particle_diameter_m * cc);
  }

 private:
  grainflow::ModelContext context_;
  bool slip_correction_;
  double mean_free_path_1atm_m_;
  mutable std::atomic<bool> warned_{false};
};

}  // namespace

GRAINFLOW_PLUGIN(Stokes, "stokes", "1.0.0", "Stokes drag summed over the grains, with the Cunningham slip factor",
                 kSchema)
