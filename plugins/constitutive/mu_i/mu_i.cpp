// Plugin "mu_i": the elasto-viscoplastic mu(I) rheology (Jop, Forterre & Pouliquen, Nature
// 441, 2006; as a continuum with a disconnected state, Dunatunga & Kamrin, J. Fluid Mech.
// 779, 2015), on the finite-strain kinematics of plugins/common/elastoplastic.
//
// Yield: q <= mu(I) p, with q = sqrt(J2) (= |tau| in simple shear),
//   mu(I) = mu_s + (mu_2 - mu_s) / (1 + I_0 / I),   I = gamma_dot d / sqrt(p / rho_p),
// gamma_dot = sqrt(2 D':D') the shear rate of the total deformation (in steady flow the
// plastic rate; docs/model.md says why) and p the trial pressure. A trial state beyond the
// yield surface is returned radially (the plastic flow is deviatoric and co-axial with the
// stress, no dilatancy); a trial state in tension (p <= 0) goes to the stress-free apex.

#include <elastoplastic.hpp>

#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace {

using grainflow::ParameterError;
namespace ep = grainflow::elastoplastic;

constexpr char kSchemaHead[] = R"json({
  "type": "object",
  "properties": {
    "mu_s": {"type": "number", "unit": "1", "default": 0.38, "minimum": 0,
      "description": "Static friction coefficient mu_s, mu(I) as I -> 0 (glass beads: 0.38 = tan 20.9 deg, Jop et al. 2006)."},
    "mu_2": {"type": "number", "unit": "1", "default": 0.64, "minimum": 0,
      "description": "Limiting friction coefficient mu_2, mu(I) as I -> infinity (glass beads: 0.64 = tan 32.8 deg)."},
    "I_0": {"type": "number", "unit": "1", "default": 0.279, "exclusiveMinimum": 0,
      "description": "Inertial number at which mu is halfway from mu_s to mu_2 (glass beads: 0.279)."},
)json";
constexpr char kSchemaTail[] = R"json(
  }
})json";
constexpr auto kSchema = ep::concat(kSchemaHead, ep::kElasticSchemaProperties, kSchemaTail);

class MuI final : public grainflow::ConstitutiveLaw {
 public:
  MuI(const grainflow::ModelContext& context, const nlohmann::json& p)
      : elastic_(ep::read_elastic_parameters(context, p)), mu_s_(p.at("mu_s")), mu_2_(p.at("mu_2")), I_0_(p.at("I_0")) {
    if (mu_2_ < mu_s_)
      throw ParameterError("/mu_2", fmt::format("expected at least mu_s ({}), found {}", mu_s_, mu_2_));
  }

  std::vector<grainflow::FieldSpec> history_fields() const override { return ep::history_fields(); }
  std::optional<grainflow::Refusal> refuse(const grainflow::SolverChoices& solver) const override {
    return ep::refuse_half_sphere(solver);
  }

  /// mu(I) of Jop et al. (2006).
  double friction(double inertial_number) const {
    return mu_s_ + (mu_2_ - mu_s_) * inertial_number / (inertial_number + I_0_);
  }

  void evaluate(const grainflow::MaterialPoint& point, std::span<const double> history, std::span<double> next,
                grainflow::MaterialResponse& response) const override {
    const ep::Trial trial = ep::predict(elastic_, point, history);
    ep::Returned returned{0.0, 0.0};  // tension: the apex
    if (trial.pressure_Pa > 0) {
      const double inertial_number = trial.shear_rate_per_s * elastic_.particle_diameter_m /
                                     std::sqrt(trial.pressure_Pa / elastic_.particle_density_kg_per_m3);
      const double strength = friction(inertial_number) * trial.pressure_Pa;
      returned = {trial.pressure_Pa, std::min(trial.shear_stress_Pa, strength)};
    }
    ep::finish(elastic_, point, trial, returned, next, response);
  }

 private:
  ep::ElasticParameters elastic_;
  double mu_s_, mu_2_, I_0_;
};

}  // namespace

GRAINFLOW_PLUGIN(MuI, "mu_i", "1.0.0",
                 "Elasto-viscoplastic mu(I) rheology (Jop et al. 2006) with Hencky elasticity and a disconnected state "
                 "below a critical packing (Dunatunga & Kamrin 2015)",
                 kSchema.data())
