#pragma once
// The empirical constitutive relations of Yuu & Umekage (section 2.1, Eq 1-8, 13-14) with
// the loading, unloading and reloading paths reconstructed in docs/model.md, written on
// a strain tensor E that the caller supplies: the Almansi strain for the plugin "almansi",
// the infinitesimal strain for the plugin "infinitesimal".
//
// Sign convention: tension positive; compression gives negative E and negative normal stress.

#include <grainflow/constitutive.hpp>
#include <grainflow/model_context.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <span>
#include <vector>

namespace grainflow::empirical {

/// Parameter schema shared by both strain-measure plugins.
extern const char* const kParameterSchema;

/// Where a material point is on its path (history field "loading_state").
enum class LoadingState : int {
  loading = 0,    ///< on the loading envelope (A, A', B; F after reloading)
  unloading = 1,  ///< on the steep elastic line from the turning point, strain moving away (C-D1)
  reloading = 2,  ///< on the same line, strain moving back toward the turning point
  separated = 3   ///< separated (dilute), no rate-independent stress until compacted back
};

struct Parameters {
  double A1_0_Pa, A2_0_Pa, A3_0_Pa;  ///< normal coefficients of Eq 1-3 at zero strain
  double A4_0, A5_0, A6_0;           ///< shear coefficients of Eq 4-6 at zero strain (dimensionless)
  double normal_strain_scale;        ///< s_n of A1-A3 = A_0 / (1 + |E|/s_n)
  double normal_stiffness_floor;     ///< A1-A3 never fall below this fraction of A_0
  double shear_strain_scale;         ///< s_s of A4-A6 = A_0 / (1 + |E|/s_s)
  double scaling_factor_alpha;       ///< alpha of Eq 1-3
  double eos_coefficient;            ///< f(rho_b) = eos_coefficient rho_b / rho_p
  double cutoff_packing;             ///< below this rho_b/rho_p the normal stresses are cut off ...
  double cutoff_exponent;            ///< ... by the factor (rho_b / (cutoff_packing rho_p))^exponent
  bool tension_cutoff;               ///< normal stresses of Eq 1-3 are not allowed to become tensile
  double dilute_reset_factor;        ///< below this cut-off factor the particle keeps no strain
  double recompaction_packing;       ///< separated particles carry no stress below this packing (0: off)
  double friction_cap;               ///< |dev tau| <= friction_cap p in every frame (0: off)
  double normal_deviator_cap;        ///< max_i |tau_ii + p| <= normal_deviator_cap p (0: off)
  double unloading_stiffness_ratio;  ///< R_u: unloading slope over the initial one
  double reloading_stiffness_ratio;  ///< R_r: reloading slope over the initial one
  bool rate_dependent_stress;        ///< add tau_pd of Eq 13-14
  double B1, B2;                     ///< constants of Eq 13 (shear) and 14 (normal)
  double particle_diameter_m, particle_density_kg_per_m3;
};

Parameters read_parameters(const ModelContext& context, const nlohmann::json& parameters);

/// The relations, as a pure function of the strain and the history.
class Relations {
 public:
  explicit Relations(const Parameters& p);

  static std::vector<FieldSpec> history_fields();
  static constexpr std::size_t history_size = 16;

  /// Stress of the loading envelope, Eq 1-8, for strain E at bulk density rho_b, with the
  /// strain amplified by `stiffening` (1 on virgin loading, R_r after a reference reset).
  Eigen::Matrix3d envelope_stress(const Eigen::Matrix3d& E, double bulk_density, double stiffening) const;

  /// Strain-rate-dependent stress tau_pd (Eq 13-14 as reconstructed) for velocity gradient L,
  /// before the density cut-off that evaluate() applies to it.
  Eigen::Matrix3d rate_dependent_stress(const Eigen::Matrix3d& L) const;

  /// The whole response: envelope or unloading/reloading path, rate-dependent stress,
  /// wave speed, and the next history. `strain_is_degenerate` marks a deformation
  /// gradient too singular to give a strain; it and a dilute point (cut-off factor below
  /// dilute_reset_factor) reset their reference and carry no rate-independent stress.
  void evaluate(const Eigen::Matrix3d& E, bool strain_is_degenerate, const MaterialPoint& point,
                std::span<const double> history, std::span<double> next, MaterialResponse& response) const;

  const Parameters& parameters() const { return p_; }

 private:
  /// The largest wave speed of a point with rate-independent stress sigma at bulk density rho
  /// and density cut-off factor `cutoff` [m/s].
  double wave_speed(const Eigen::Matrix3d& sigma, double rho, double cutoff) const;
  double density_cutoff(double bulk_density) const;
  /// The friction cap and the normal-deviator cap on the rate-independent stress.
  void cap_deviator(Eigen::Matrix3d& sigma) const;
  /// Linear elastic increment with the initial stiffness times `ratio` (unloading, reloading).
  Eigen::Matrix3d linear_increment(const Eigen::Matrix3d& dE, double bulk_density, double mean_stress_Pa,
                                   double ratio) const;
  Parameters p_;
  double eos_per_density_;       ///< f(rho_b)/rho_b
  double inverse_normal_scale_;  ///< 1/s_n
  double inverse_shear_scale_;   ///< 1/s_s
  double path_ratio_;            ///< max(R_u, R_r): the stiffest path a point can take
  double normal_modulus_per_density_;  ///< R (5/3) alpha A1_0 / rho_p, above the cut-off
  double normal_wave_speed_;     ///< its square root
  int integer_exponent_;         ///< cutoff_exponent if it is a whole number, else -1
};

}  // namespace grainflow::empirical

namespace grainflow::empirical {

/// A strain measure: `Strain::of(F, E)` sets E to the strain of deformation gradient F and
/// returns false if F is too singular to give one. A measure may also say which choices of
/// the SPH method it refuses: `static std::optional<Refusal> refuse(const SolverChoices&)`.
template <class Strain>
class Law final : public ConstitutiveLaw {
 public:
  Law(const ModelContext& context, const nlohmann::json& parameters) : relations_(read_parameters(context, parameters)) {}

  std::vector<FieldSpec> history_fields() const override { return Relations::history_fields(); }

  void evaluate(const MaterialPoint& point, std::span<const double> history, std::span<double> next,
                MaterialResponse& response) const override {
    Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
    const bool degenerate = !Strain::of(point.deformation_gradient, E);
    relations_.evaluate(E, degenerate, point, history, next, response);
  }
  std::optional<Refusal> refuse(const SolverChoices& solver) const override {
    if constexpr (requires { Strain::refuse(solver); })
      return Strain::refuse(solver);
    else
      return std::nullopt;
  }
  /// The paper's method: "the same formula as Monaghan" for the artificial viscosity, on
  /// every approaching pair (docs/model.md section 1, "Stabilisation").
  Stabilisation default_stabilisation() const override { return Stabilisation::monaghan; }

 private:
  Relations relations_;
};

}  // namespace grainflow::empirical
