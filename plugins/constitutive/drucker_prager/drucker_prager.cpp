// Plugin "drucker_prager": elastic-perfectly plastic with the Drucker-Prager cone, as the SPH
// granular flows of Bui, Fukagawa, Sako & Ohno (Int. J. Numer. Anal. Meth. Geomech. 32,
// 2008), on the finite-strain kinematics of plugins/common/elastoplastic.
//
// Yield:  f = q - A p - B <= 0  (q = sqrt(J2), p compression positive), the cone matched to
// the Mohr-Coulomb friction angle phi and cohesion c in plane strain (Bui et al. 2008, Eq 24:
// alpha = tan(phi) / sqrt(9 + 12 tan^2(phi)), k = 3 c / sqrt(9 + 12 tan^2(phi))) or at
// triaxial compression (the outer cone: alpha = 2 sin(phi) / (sqrt(3) (3 - sin(phi))),
// k = 6 c cos(phi) / (sqrt(3) (3 - sin(phi)))), with A = 3 alpha, B = k.
// Flow rule: the plastic potential g = q - A_psi p with the dilatancy angle psi in place of
// phi (psi = 0: no plastic volume change, non-associated). The return from a trial state
// with f > 0: dlambda = f / (G + K A A_psi), q = q_trial - G dlambda,
// p = p_trial + K A_psi dlambda. Tension (Bui et al.'s cracking treatment): where that
// return passes the cone's apex (q < 0), or the trial pressure lies beyond the apex
// (p < -B / A), the stress goes to the apex, p = -B / A, q = 0; with no cohesion, zero stress.

#include <elastoplastic.hpp>

#include <grainflow/plugin.hpp>

#include <fmt/format.h>

#include <cmath>
#include <numbers>

namespace {

using grainflow::ParameterError;
namespace ep = grainflow::elastoplastic;

constexpr char kSchemaHead[] = R"json({
  "type": "object",
  "properties": {
    "friction_angle_deg": {"type": "number", "unit": "deg", "default": 30, "exclusiveMinimum": 0, "exclusiveMaximum": 90,
      "description": "Mohr-Coulomb friction angle phi the cone is matched to (default: the paper's 30 degree angle of repose, model-notes section 2)."},
    "dilatancy_angle_deg": {"type": "number", "unit": "deg", "default": 0, "minimum": 0,
      "description": "psi of the plastic potential, at most phi; 0: no plastic volume change (non-associated)."},
    "cohesion_Pa": {"type": "number", "unit": "Pa", "default": 0, "minimum": 0,
      "description": "Cohesion c (dry glass beads: 0)."},
    "cone_matching": {"type": "string", "enum": ["plane_strain", "triaxial_compression"], "default": "plane_strain",
      "description": "Where the cone meets Mohr-Coulomb: in plane strain (Bui et al. 2008) or at triaxial compression (the outer cone)."},
)json";
constexpr char kSchemaTail[] = R"json(
  }
})json";
constexpr auto kSchema = ep::concat(kSchemaHead, ep::kElasticSchemaProperties, kSchemaTail);

/// alpha and k of the cone for a friction (or dilatancy) angle and a cohesion.
struct Cone {
  double alpha, k;
};
Cone matched_cone(double angle_rad, double cohesion_Pa, bool plane_strain) {
  if (plane_strain) {
    const double t = std::tan(angle_rad), root = std::sqrt(9 + 12 * t * t);
    return {t / root, 3 * cohesion_Pa / root};
  }
  const double s = std::sin(angle_rad), denominator = std::sqrt(3.0) * (3 - s);
  return {2 * s / denominator, 6 * cohesion_Pa * std::cos(angle_rad) / denominator};
}

class DruckerPrager final : public grainflow::ConstitutiveLaw {
 public:
  DruckerPrager(const grainflow::ModelContext& context, const nlohmann::json& p)
      : elastic_(ep::read_elastic_parameters(context, p)) {
    const double degree = std::numbers::pi / 180;
    const double phi = p.at("friction_angle_deg").get<double>() * degree;
    const double psi = p.at("dilatancy_angle_deg").get<double>() * degree;
    if (psi > phi)
      throw ParameterError("/dilatancy_angle_deg",
                           fmt::format("expected at most the friction angle ({} deg), found {} deg",
                                       p.at("friction_angle_deg").get<double>(), p.at("dilatancy_angle_deg").get<double>()));
    const bool plane_strain = p.at("cone_matching") == "plane_strain";
    const Cone yield = matched_cone(phi, p.at("cohesion_Pa"), plane_strain);
    A_ = 3 * yield.alpha;
    B_ = yield.k;
    A_psi_ = 3 * matched_cone(psi, 0, plane_strain).alpha;
  }

  std::vector<grainflow::FieldSpec> history_fields() const override { return ep::history_fields(); }
  std::optional<grainflow::Refusal> refuse(const grainflow::SolverChoices& solver) const override {
    return ep::refuse_half_sphere(solver);
  }

  void evaluate(const grainflow::MaterialPoint& point, std::span<const double> history, std::span<double> next,
                grainflow::MaterialResponse& response) const override {
    const ep::Trial trial = ep::predict(elastic_, point, history);
    ep::finish(elastic_, point, trial, returned(trial.pressure_Pa, trial.shear_stress_Pa), next, response);
  }

  /// The return of a trial (p, q) to the cone, or to its apex.
  ep::Returned returned(double p, double q) const {
    const ep::Returned apex{-B_ / A_, 0.0};
    if (p <= apex.pressure_Pa) return apex;
    const double f = q - A_ * p - B_;
    if (f <= 0) return {p, q};  // elastic
    const double K = elastic_.bulk_modulus_Pa, G = elastic_.shear_modulus_Pa;
    const double dlambda = f / (G + K * A_ * A_psi_);
    if (q - G * dlambda < 0) return apex;
    return {p + K * A_psi_ * dlambda, q - G * dlambda};
  }

 private:
  ep::ElasticParameters elastic_;
  double A_ = 0, B_ = 0, A_psi_ = 0;
};

}  // namespace

GRAINFLOW_PLUGIN(DruckerPrager, "drucker_prager", "1.0.0",
                 "Elastic-perfectly plastic Drucker-Prager (Bui et al. 2008) with Hencky elasticity, dilatancy, cohesion "
                 "and a disconnected state below a critical packing",
                 kSchema.data())
