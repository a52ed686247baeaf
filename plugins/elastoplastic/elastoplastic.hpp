#pragma once
// Finite-strain elasto-plasticity for the conventional granular laws (docs/model.md, section
// "Conventional laws"), shared by the plugins "mu_i" and "drucker_prager".
//
// Kinematics. The law asks the core to reset the particle's reference at every committed
// step (MaterialResponse::reset_reference), so the deformation gradient it receives, f, is
// the one since the last committed step. It keeps the elastic left Cauchy-Green tensor b_e
// as history (stored as b_e - I, so that the core's initial value 0 is the stress-free
// state) and predicts b_e,trial = f b_e f^T (the multiplicative split F = F_e F_p with the
// plastic flow frozen over the step). A rigid rotation R gives R b_e R^T: the stress turns
// with the material and its invariants do not change (objective).
//
// Elasticity. Hencky's law on the principal logarithmic elastic strains
// e_i = ln(lambda_i)/2 of b_e: Kirchhoff stress tau = K tr(e) I + 2 G dev(e), co-axial with
// b_e; Cauchy stress sigma = tau / J_e, J_e = exp(tr e). In (p, q) with p = -tr(tau)/3
// (compression positive) and q = sqrt(J2) = sqrt(dev(tau):dev(tau)/2):
//   p = -K tr(e),   q = sqrt(2) G |dev(e)|.
//
// Plasticity. A law maps the trial (p, q) to the returned (p, q) (the radial return: the
// deviator keeps its direction); the elastic strain follows: tr(e) = -p/K,
// dev(e) = dev(e_trial) q / q_trial.
//
// Separation (Dunatunga & Kamrin 2015). Below the critical packing phi_c the material is
// disconnected: no stress, and its elastic strain is forgotten (b_e = I). So that a particle
// hovering at phi_c does not switch its stress on and off, the stress ramps in over the
// packing interval [phi_c - w, phi_c] with the smooth step s(x) = x^2 (3 - 2x); below
// phi_c - w, b_e is reset.

#include <grainflow/constitutive.hpp>
#include <grainflow/model_context.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace grainflow::elastoplastic {

/// The parameters every conventional law has, with their schema (properties of the law's
/// parameter schema, to be spliced into it).
struct ElasticParameters {
  double bulk_modulus_Pa;
  double shear_modulus_Pa;
  double critical_packing_fraction;  ///< phi_c: disconnected below it
  double separation_width;           ///< w: the stress ramps in over [phi_c - w, phi_c]
  double particle_density_kg_per_m3;
  double particle_diameter_m;
};
/// The schema's properties of ElasticParameters, JSON text without the enclosing braces, to
/// splice into a law's schema with concat().
inline constexpr char kElasticSchemaProperties[] = R"json(
    "bulk_modulus_Pa": {"type": "number", "unit": "Pa", "default": 1.0e7, "exclusiveMinimum": 0,
      "description": "K of Hencky's law. With the shear modulus it sets the wave speed sqrt((K + 4G/3)/rho_b) and so the time step; softer moduli give longer steps (keep the wave speed ten times the fastest flow)."},
    "shear_modulus_Pa": {"type": "number", "unit": "Pa", "default": 6.0e6, "exclusiveMinimum": 0,
      "description": "G of Hencky's law (default: Poisson's ratio 0.25 with the default K)."},
    "critical_packing_fraction": {"type": "number", "unit": "1", "default": 0.6, "exclusiveMinimum": 0, "exclusiveMaximum": 1,
      "description": "phi_c: below it the grains are disconnected, stress-free (Dunatunga & Kamrin 2015); default the bed's packing."},
    "separation_width": {"type": "number", "unit": "1", "default": 0.02, "minimum": 0,
      "description": "w: the stress ramps in smoothly over the packing interval [phi_c - w, phi_c]; 0 is a hard switch."}
)json";

/// The concatenation of string literals, at compile time (a plugin's schema is constant
/// data: no code runs to build it).
template <std::size_t... N>
constexpr auto concat(const char (&... parts)[N]) {
  std::array<char, (N + ...) - sizeof...(N) + 1> out{};
  std::size_t at = 0;
  ((std::copy_n(parts, N - 1, out.begin() + at), at += N - 1), ...);
  return out;
}
ElasticParameters read_elastic_parameters(const ModelContext& context, const nlohmann::json& parameters);

/// The trial state of a material point: the predictor and its invariants.
struct Trial {
  Eigen::Matrix3d directions;       ///< eigenvectors of b_e,trial (columns)
  Eigen::Vector3d deviatoric_log_strain;  ///< dev(e_trial), principal
  double volumetric_log_strain = 0;       ///< tr(e_trial)
  double pressure_Pa = 0;                 ///< p_trial = -K tr(e)
  double shear_stress_Pa = 0;             ///< q_trial = sqrt(J2) of the trial Kirchhoff stress
  double packing_fraction = 0;            ///< rho_b / rho_p
  double shear_rate_per_s = 0;            ///< sqrt(2 D':D'), D the rate of deformation
};

/// The state a law returns to: (p, q) on or inside its yield surface, p >= 0.
struct Returned {
  double pressure_Pa;
  double shear_stress_Pa;
};

/// The elastic predictor from the kinematics and the history (b_e - I, six components).
Trial predict(const ElasticParameters& parameters, const MaterialPoint& point, std::span<const double> history);

/// Finishes an evaluation: the stress of the returned state (ramped by the separation rule),
/// the new history, the wave speed and the reference reset. A disconnected point (packing
/// at or below phi_c - w) gets zero stress and b_e = I, whatever `returned` says; a law
/// returns (0, 0) for a point in tension that it cannot carry (the apex).
void finish(const ElasticParameters& parameters, const MaterialPoint& point, const Trial& trial,
            const Returned& returned, std::span<double> next_history, MaterialResponse& response);

/// The history field every conventional law keeps.
std::vector<FieldSpec> history_fields();

/// The separation ramp s(phi) in [0, 1].
double separation_factor(const ElasticParameters& parameters, double packing_fraction);

}  // namespace grainflow::elastoplastic
