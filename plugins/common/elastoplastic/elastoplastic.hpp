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
// Elasticity. Hencky's law on the principal logarithmic elastic strains e_i: Kirchhoff
// stress tau = K tr(e) I + 2 G dev(e), co-axial with b_e; Cauchy stress sigma = tau / J_e,
// J_e = exp(tr e). The deviatoric strain is b_e's, dev(e)_i = dev(ln(lambda_i)/2); the
// volumetric one is the packing's, tr(e) = ln(phi_c / phi) with phi = rho_b / rho_p (the
// density the core integrates, Eq 16): p = K ln(phi / phi_c). The pressure so follows the
// packing and cannot drift from it (with tr(e) from b_e, the continuity density and the
// velocity gradient's trace part ways in SPH and a deposit's packing rose to 0.8 at 0.1 kPa).
// In (p, q) with p = -tr(tau)/3 (compression positive) and q = sqrt(J2):
//   p = -K tr(e),   q = sqrt(2) G |dev(e)|.
//
// Plasticity. A law maps the trial (p, q) to the returned (p, q) (the radial return: the
// deviator keeps its direction); the elastic deviatoric strain follows,
// dev(e) = dev(e_trial) q / q_trial.
//
// Separation (Dunatunga & Kamrin 2015). Below the critical packing phi_c the material is
// disconnected: p_trial < 0, the law returns to the stress-free apex and b_e = I. The
// pressure goes to zero continuously as phi falls to phi_c, and so does q <= mu p: a grain
// hovering at phi_c sees its stress fade, not switch (no ramp is needed).

#include <grainflow/constitutive.hpp>
#include <grainflow/model_context.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace grainflow::elastoplastic {

/// The parameters every conventional law has, with their schema (properties of the law's
/// parameter schema, to be spliced into it).
struct ElasticParameters {
  double bulk_modulus_Pa;
  double shear_modulus_Pa;
  double critical_packing_fraction;  ///< phi_c: the packing at zero pressure, disconnected below it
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
      "description": "phi_c: the packing at zero pressure, p = K ln(phi/phi_c) above it; below it the grains are disconnected, stress-free (Dunatunga & Kamrin 2015). Default: the bed's packing."}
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

/// The conventional laws refuse the half-sphere estimator: they reset their reference every
/// step, and its F over one step is the difference of two noisy estimates.
std::optional<Refusal> refuse_half_sphere(const SolverChoices& solver);

/// The trial state of a material point: the predictor and its invariants.
struct Trial {
  Eigen::Matrix3d directions;       ///< eigenvectors of b_e,trial (columns)
  Eigen::Vector3d deviatoric_log_strain;  ///< dev(e_trial), principal, from b_e,trial
  double volumetric_log_strain = 0;       ///< tr(e) = ln(phi_c / phi), from the packing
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

/// Finishes an evaluation: the stress of the returned state, the new history (b_e with unit
/// determinant), the wave speed and the reference reset. A law returns (0, 0) for a point
/// in tension that it cannot carry (the apex): zero stress and b_e = I.
void finish(const ElasticParameters& parameters, const MaterialPoint& point, const Trial& trial,
            const Returned& returned, std::span<double> next_history, MaterialResponse& response);

/// The history field every conventional law keeps.
std::vector<FieldSpec> history_fields();

}  // namespace grainflow::elastoplastic
