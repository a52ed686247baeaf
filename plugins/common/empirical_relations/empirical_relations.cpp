#include "empirical_relations.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace grainflow::empirical {

const char* const kParameterSchema = R"json({
  "type": "object",
  "properties": {
    "A1_0_Pa": {"type": "number", "unit": "Pa", "default": 2.5e6, "exclusiveMinimum": 0,
      "description": "A1 at zero strain (Eq 1-3, Appendix B reconstructed); sets the wave speed with the largest path stiffness ratio."},
    "A2_0_Pa": {"type": "number", "unit": "Pa", "default": 1.6667e6, "minimum": 0,
      "description": "A2 at zero strain; A2/A1 = 2/3 gives horizontal = 2/3 vertical stress under confined compression."},
    "A3_0_Pa": {"type": "number", "unit": "Pa", "default": 0, "minimum": 0,
      "description": "A3 at zero strain (small in the paper)."},
    "A4_0": {"type": "number", "unit": "1", "default": 1600, "minimum": 0,
      "description": "A4 at zero strain (Eq 4-6): initial shear stress over mean stress per unit shear strain."},
    "A5_0": {"type": "number", "unit": "1", "default": 0, "minimum": 0,
      "description": "A5 at zero strain (omitted by the paper as much smaller than A4)."},
    "A6_0": {"type": "number", "unit": "1", "default": 0, "minimum": 0,
      "description": "A6 at zero strain (omitted by the paper as much smaller than A4)."},
    "normal_strain_scale": {"type": "number", "unit": "1", "default": 1.0e-3, "exclusiveMinimum": 0,
      "description": "s_n in A1..A3 = A_0 / (1 + |E|/s_n)."},
    "normal_stiffness_floor": {"type": "number", "unit": "1", "default": 0.1, "minimum": 0, "maximum": 1,
      "description": "A1..A3 never fall below this fraction of their zero-strain value, so that pressure survives flow."},
    "shear_strain_scale": {"type": "number", "unit": "1", "default": 1.0e-3, "exclusiveMinimum": 0,
      "description": "s_s in A4..A6 = A_0 / (1 + |E|/s_s); A4_0 s_s / sqrt(2) is the saturated shear over mean stress."},
    "scaling_factor_alpha": {"type": "number", "unit": "1", "default": 9.80, "exclusiveMinimum": 0,
      "description": "alpha = rho_b g h_m / tau_aa of Eq 1-3 (section 2.1: 9.80)."},
    "eos_coefficient": {"type": "number", "unit": "1", "default": 1.6666666666666667, "exclusiveMinimum": 0,
      "description": "f(rho_b) = eos_coefficient rho_b/rho_p (section 2.1: 5/3)."},
    "cutoff_packing": {"type": "number", "unit": "1", "default": 0.5, "exclusiveMinimum": 0, "maximum": 0.74,
      "description": "Below this packing fraction the normal stresses are multiplied by (rho_b/(cutoff_packing rho_p))^cutoff_exponent."},
    "cutoff_exponent": {"type": "number", "unit": "1", "default": 96, "minimum": 0,
      "description": "Exponent of the density cut-off (section 2.1: 96)."},
    "dilute_reset_factor": {"type": "number", "unit": "1", "default": 1.0e-3, "minimum": 0, "maximum": 1,
      "description": "Where the density cut-off factor falls below this (packing 0.465 with the defaults), the grains have separated: the particle keeps no strain, its reference follows it."},
    "recompaction_packing": {"type": "number", "unit": "1", "default": 0, "minimum": 0, "maximum": 0.74,
      "description": "A particle that separated (dilute_reset_factor) carries no rate-independent stress until compacted back to this packing fraction, where its reference is reset; 0: it loads again as soon as it is denser than the separation."},
    "friction_cap": {"type": "number", "unit": "1", "default": 1.6, "minimum": 0,
      "description": "The rate-independent stress keeps |dev tau| <= friction_cap p (p the mean pressure) in every frame; 0: off. The default equals A4_0 shear_strain_scale, the strength Eq 4-6 give to a pure shear."},
    "normal_deviator_cap": {"type": "number", "unit": "1", "default": 0, "minimum": 0,
      "description": "The normal components of the rate-independent deviator keep max_i |tau_ii + p| <= normal_deviator_cap p (scaled together, shear untouched), which bounds the ratio of horizontal to vertical normal stress from below; 0: off."},
    "tension_cutoff": {"type": "boolean", "default": true,
      "description": "Normal stresses of Eq 1-3 are clipped at zero: a cohesionless material carries no tension."},
    "unloading_stiffness_ratio": {"type": "number", "unit": "1", "default": 4, "minimum": 1,
      "description": "R_u: slope of unloading (and of reloading before the stress reached zero) over the initial slope (C-D1 of Fig. 2)."},
    "reloading_stiffness_ratio": {"type": "number", "unit": "1", "default": 2, "minimum": 1,
      "description": "R_r: after a reference reset the envelope is followed with the strain times R_r, so reloading is R_r times stiffer (D2 of Fig. 2)."},
    "rate_dependent_stress": {"type": "boolean", "default": true,
      "description": "Add the strain-rate-dependent stress tau_pd (Eq 13-14)."},
    "B1": {"type": "number", "unit": "1", "default": 1.67, "minimum": 0,
      "description": "Constant of the shear rate-dependent stress (Eq 13)."},
    "B2": {"type": "number", "unit": "1", "default": 0.0175, "minimum": 0,
      "description": "Constant of the normal rate-dependent stress (Eq 14)."}
  }
})json";

Parameters read_parameters(const ModelContext& context, const nlohmann::json& j) {
  Parameters p{};
  p.A1_0_Pa = j.at("A1_0_Pa");
  p.A2_0_Pa = j.at("A2_0_Pa");
  p.A3_0_Pa = j.at("A3_0_Pa");
  p.A4_0 = j.at("A4_0");
  p.A5_0 = j.at("A5_0");
  p.A6_0 = j.at("A6_0");
  p.normal_strain_scale = j.at("normal_strain_scale");
  p.normal_stiffness_floor = j.at("normal_stiffness_floor");
  p.shear_strain_scale = j.at("shear_strain_scale");
  p.scaling_factor_alpha = j.at("scaling_factor_alpha");
  p.eos_coefficient = j.at("eos_coefficient");
  p.cutoff_packing = j.at("cutoff_packing");
  p.cutoff_exponent = j.at("cutoff_exponent");
  p.tension_cutoff = j.at("tension_cutoff");
  p.dilute_reset_factor = j.at("dilute_reset_factor");
  p.recompaction_packing = j.at("recompaction_packing");
  p.friction_cap = j.at("friction_cap");
  p.normal_deviator_cap = j.at("normal_deviator_cap");
  p.unloading_stiffness_ratio = j.at("unloading_stiffness_ratio");
  p.reloading_stiffness_ratio = j.at("reloading_stiffness_ratio");
  p.rate_dependent_stress = j.at("rate_dependent_stress");
  p.B1 = j.at("B1");
  p.B2 = j.at("B2");
  p.particle_diameter_m = context.particle_diameter_m;
  p.particle_density_kg_per_m3 = context.particle_density_kg_per_m3;
  if (p.A2_0_Pa >= p.A1_0_Pa)
    throw ParameterError("/A2_0_Pa", "expected A2_0_Pa < A1_0_Pa (a positive-definite normal stiffness), found " +
                                         std::to_string(p.A2_0_Pa) + " >= " + std::to_string(p.A1_0_Pa));
  return p;
}

namespace {

// History layout (see history_fields()).
constexpr std::size_t kState = 0, kStiffening = 1, kMainStrainPrevious = 2, kStrainNorm = 3, kPathStress = 4,
                      kPathStrain = 10;

void pack(const Eigen::Matrix3d& m, std::span<double> out, std::size_t at) {
  out[at + 0] = m(0, 0);
  out[at + 1] = m(1, 1);
  out[at + 2] = m(2, 2);
  out[at + 3] = m(0, 1);
  out[at + 4] = m(1, 2);
  out[at + 5] = m(2, 0);
}

Eigen::Matrix3d unpack(std::span<const double> in, std::size_t at) {
  Eigen::Matrix3d m;
  m << in[at + 0], in[at + 3], in[at + 5], in[at + 3], in[at + 1], in[at + 4], in[at + 5], in[at + 4], in[at + 2];
  return m;
}

/// Normal stresses of Eq 1-3 for coefficients (a1, a2, a3), strain E and prefactor k.
void normal_stresses(const Eigen::Matrix3d& E, double a1, double a2, double a3, double k, Eigen::Matrix3d& s) {
  s(0, 0) = k * (a1 * E(0, 0) + a2 * (E(1, 1) + E(2, 2)) + a3 * (E(0, 1) + E(0, 2)));  // Eq 1
  s(1, 1) = k * (a1 * E(1, 1) + a2 * (E(2, 2) + E(0, 0)) + a3 * (E(1, 0) + E(1, 2)));  // Eq 2
  s(2, 2) = k * (a1 * E(2, 2) + a2 * (E(0, 0) + E(1, 1)) + a3 * (E(2, 0) + E(2, 1)));  // Eq 3
}

/// Shear stresses of Eq 4-7 for coefficients (a4, a5, a6) and mean normal stress tau.
void shear_stresses(const Eigen::Matrix3d& E, double a4, double a5, double a6, double tau, Eigen::Matrix3d& s) {
  s(0, 1) = s(1, 0) = (a4 * E(0, 1) + a5 * E(0, 2) + a6 * E(2, 1)) * tau;  // Eq 4
  s(1, 2) = s(2, 1) = (a4 * E(1, 2) + a5 * E(1, 0) + a6 * E(0, 2)) * tau;  // Eq 5
  s(2, 0) = s(0, 2) = (a4 * E(2, 0) + a5 * E(2, 1) + a6 * E(1, 0)) * tau;  // Eq 6
}

double mean_normal_stress(const Eigen::Matrix3d& s) { return std::abs(s.trace()) / 3.0; }  // Eq 8

}  // namespace

Relations::Relations(const Parameters& p)
    : p_(p),
      eos_per_density_(p.eos_coefficient / p.particle_density_kg_per_m3),
      inverse_normal_scale_(1.0 / p.normal_strain_scale),
      inverse_shear_scale_(1.0 / p.shear_strain_scale),
      path_ratio_(std::max(p.unloading_stiffness_ratio, p.reloading_stiffness_ratio)),
      normal_modulus_per_density_(path_ratio_ * eos_per_density_ * p.scaling_factor_alpha * p.A1_0_Pa),
      normal_wave_speed_(std::sqrt(normal_modulus_per_density_)),
      integer_exponent_(p.cutoff_exponent == std::floor(p.cutoff_exponent) && p.cutoff_exponent <= 4096
                            ? int(p.cutoff_exponent)
                            : -1) {}

std::vector<FieldSpec> Relations::history_fields() {
  return {
      {"loading_state", 1, "1", 0, "0 on the loading envelope, 1 unloading, 2 reloading toward the turning point (Fig. 2), 3 separated until compacted back to recompaction_packing"},
      {"envelope_stiffening", 1, "1", 1, "strain amplification of the loading envelope: 1, or R_r after a reference reset"},
      {"main_strain_previous", 1, "1", 0, "strain along gravity at the last step, to detect the end of loading"},
      {"strain_norm", 1, "1", 0, "|E| = (E_ij E_ij)^(1/2) of the law's strain measure"},
      {"path_start_stress_Pa", 6, "Pa", 0, "stress at the turning point of the present unloading path"},
      {"path_start_strain", 6, "1", 0, "strain at the turning point of the present unloading path"},
  };
}

double Relations::density_cutoff(double bulk_density) const {
  const double packing = bulk_density / p_.particle_density_kg_per_m3;
  if (packing >= p_.cutoff_packing) return 1.0;
  const double ratio = packing / p_.cutoff_packing;
  if (integer_exponent_ < 0) return std::pow(ratio, p_.cutoff_exponent);
  double result = 1.0, power = ratio;  // ratio^96 by squaring: 8 multiplications instead of pow
  for (int e = integer_exponent_; e > 0; e >>= 1, power *= power)
    if (e & 1) result *= power;
  return result;
}

Eigen::Matrix3d Relations::envelope_stress(const Eigen::Matrix3d& E_in, double bulk_density, double stiffening) const {
  const Eigen::Matrix3d E = stiffening * E_in;
  const double s = E.norm();  // |E| = (E_ij E_ij)^(1/2)
  const double f = eos_per_density_ * bulk_density;  // f(rho_b) = (5/3) rho_b/rho_p
  // 1/(1 + s/s_n) and 1/(1 + s/s_s) with one division.
  const double a = 1.0 + s * inverse_normal_scale_, b = 1.0 + s * inverse_shear_scale_;
  const double both = 1.0 / (a * b);
  const double g_normal = std::max(p_.normal_stiffness_floor, b * both);
  const double g_shear = a * both;
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  normal_stresses(E, p_.A1_0_Pa * g_normal, p_.A2_0_Pa * g_normal, p_.A3_0_Pa * g_normal,
                  f * p_.scaling_factor_alpha * density_cutoff(bulk_density), sigma);
  if (p_.tension_cutoff)
    for (int a = 0; a < 3; ++a) sigma(a, a) = std::min(sigma(a, a), 0.0);
  shear_stresses(E, p_.A4_0 * g_shear, p_.A5_0 * g_shear, p_.A6_0 * g_shear, mean_normal_stress(sigma), sigma);
  cap_deviator(sigma);
  return sigma;
}

void Relations::cap_deviator(Eigen::Matrix3d& sigma) const {
  // Eq 4-6 bound the shear components in the x, y, z frame only; a difference of normal
  // stresses (the same shear seen in a frame turned by 45 degrees) has no such bound. The
  // friction cap gives the stress the same frictional strength in every frame; the
  // normal-deviator cap (an ablation, off by default) bounds the normal differences alone.
  const double pressure = -sigma.trace() / 3.0;
  if (pressure <= 0) return;
  if (p_.normal_deviator_cap > 0) {
    // The normal part of the deviator, scaled as a whole so that its trace stays zero.
    double largest = 0;
    for (int a = 0; a < 3; ++a) largest = std::max(largest, std::abs(sigma(a, a) + pressure));
    const double limit = p_.normal_deviator_cap * pressure;
    if (largest > limit)
      for (int a = 0; a < 3; ++a) sigma(a, a) = -pressure + (limit / largest) * (sigma(a, a) + pressure);
  }
  if (p_.friction_cap <= 0) return;
  Eigen::Matrix3d deviator = sigma + pressure * Eigen::Matrix3d::Identity();
  const double norm2 = deviator.squaredNorm(), limit = p_.friction_cap * pressure;
  if (norm2 > limit * limit)  // the square root only for a stress outside the cone
    sigma = -pressure * Eigen::Matrix3d::Identity() + (limit / std::sqrt(norm2)) * deviator;
}

Eigen::Matrix3d Relations::linear_increment(const Eigen::Matrix3d& dE, double bulk_density, double mean_stress_Pa,
                                            double ratio) const {
  const double f = eos_per_density_ * bulk_density;
  Eigen::Matrix3d ds = Eigen::Matrix3d::Zero();
  normal_stresses(dE, p_.A1_0_Pa, p_.A2_0_Pa, p_.A3_0_Pa,
                  ratio * f * p_.scaling_factor_alpha * density_cutoff(bulk_density), ds);
  shear_stresses(dE, ratio * p_.A4_0, ratio * p_.A5_0, ratio * p_.A6_0, mean_stress_Pa, ds);
  return ds;
}

Eigen::Matrix3d Relations::rate_dependent_stress(const Eigen::Matrix3d& L) const {
  // Eq 13-14 as reconstructed (docs/model.md): a Bagnold-type collisional stress,
  // tau_pd_ij = B rho_p Dp^2 |D_ij| D_ij with D = (L + L^T)/2, B = B1 for i != j (Eq 13)
  // and B = B2 for i = j (Eq 14). It always dissipates: tau_pd : D >= 0.
  const Eigen::Matrix3d D = 0.5 * (L + L.transpose());
  const double k = p_.particle_density_kg_per_m3 * p_.particle_diameter_m * p_.particle_diameter_m;
  Eigen::Matrix3d s;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) s(a, b) = (a == b ? p_.B2 : p_.B1) * k * std::abs(D(a, b)) * D(a, b);
  return s;
}

void Relations::evaluate(const Eigen::Matrix3d& E, bool strain_is_degenerate, const MaterialPoint& point,
                         std::span<const double> h, std::span<double> next, MaterialResponse& response) const {
  std::copy(h.begin(), h.end(), next.begin());
  const double rho = point.bulk_density_kg_per_m3;
  const Eigen::Vector3d& n = point.main_direction;
  const double R_r = p_.reloading_stiffness_ratio, R_u = p_.unloading_stiffness_ratio;
  const auto end_of_path_at_zero_stress = [&] {
    // End of unloading: the reference configuration is reset (X = x), the strain restarts
    // from zero and later loading follows the stiffened envelope.
    response.stress_Pa.setZero();
    response.reset_reference = true;
    next[kState] = double(LoadingState::loading);
    next[kStiffening] = R_r;
    next[kMainStrainPrevious] = 0;
    next[kStrainNorm] = 0;
  };

  Eigen::Matrix3d sigma;
  const double cutoff = density_cutoff(rho);
  // Separated grains stay so, free of rate-independent stress, until compacted back to
  // recompaction_packing (docs/model.md section 3, "Separated grains").
  const bool dilute = cutoff < p_.dilute_reset_factor;
  const bool below_recompaction = rho < p_.recompaction_packing * p_.particle_density_kg_per_m3;
  const bool separated = (dilute || LoadingState(int(h[kState])) == LoadingState::separated) && below_recompaction;
  if (strain_is_degenerate || dilute || separated) {
    end_of_path_at_zero_stress();
    if (separated) next[kState] = double(LoadingState::separated);
    sigma.setZero();
  } else {
    const double main_strain = n.dot(E * n);
    const double increment = main_strain - h[kMainStrainPrevious];  // > 0: compression along gravity decreases
    // A point compacted back from separation loads from the reference reset a step ago.
    const auto stored = LoadingState(int(h[kState]));
    const auto state = stored == LoadingState::separated ? LoadingState::loading : stored;
    next[kState] = double(state);
    next[kMainStrainPrevious] = main_strain;
    next[kStrainNorm] = E.norm();

    bool at_zero = false;
    if (state == LoadingState::loading) {
      sigma = envelope_stress(E, rho, h[kStiffening]);
      if (increment > 0 && n.dot(sigma * n) < 0) {  // end of loading: unloading begins here (C)
        next[kState] = double(LoadingState::unloading);
        pack(sigma, next, kPathStress);
        pack(E, next, kPathStrain);
      }
    } else {
      // Unloading (C-D1) and reloading before the stress reached zero run along one steep
      // elastic line, R_u times the initial stiffness, through the turning point.
      const Eigen::Matrix3d turn_stress = unpack(h, kPathStress);
      const Eigen::Matrix3d turn_strain = unpack(h, kPathStrain);
      sigma = turn_stress + linear_increment(E - turn_strain, rho, mean_normal_stress(turn_stress), R_u);
      if (p_.tension_cutoff)
        for (int a = 0; a < 3; ++a) sigma(a, a) = std::min(sigma(a, a), 0.0);
      cap_deviator(sigma);
      if (n.dot(sigma * n) >= 0) {
        at_zero = true;  // end of unloading (D1): the reference is reset
      } else if (main_strain <= n.dot(turn_strain * n)) {
        // Back at the turning point: on the envelope again, yielding (F).
        sigma = envelope_stress(E, rho, h[kStiffening]);
        next[kState] = double(LoadingState::loading);
      } else {
        next[kState] = double(increment < 0 ? LoadingState::reloading : LoadingState::unloading);
      }
    }
    if (at_zero) {
      end_of_path_at_zero_stress();
      sigma.setZero();
    }
  }

  response.stress_Pa = sigma;
  if (p_.rate_dependent_stress) response.stress_Pa += cutoff * rate_dependent_stress(point.velocity_gradient_per_s);
  response.wave_speed_m_per_s = wave_speed(sigma, rho, cutoff);
}

double Relations::wave_speed(const Eigen::Matrix3d& sigma, double rho, double cutoff) const {
  // Largest longitudinal and shear moduli this point can show on any of its paths.
  // f(rho_b)/rho_b = eos_coefficient/rho_p, so the normal wave speed does not depend on rho_b
  // above the cut-off; the square root is taken only when the cut-off or the shear modulus
  // decides.
  const double shear_modulus_per_density = path_ratio_ * p_.A4_0 * mean_normal_stress(sigma) / rho;
  const double normal_modulus_per_density = normal_modulus_per_density_ * cutoff;
  return cutoff == 1.0 && shear_modulus_per_density <= normal_modulus_per_density
             ? normal_wave_speed_
             : std::sqrt(std::max(normal_modulus_per_density, shear_modulus_per_density));
}

}  // namespace grainflow::empirical
