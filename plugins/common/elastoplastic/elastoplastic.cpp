#include "elastoplastic.hpp"

#include <grainflow/plugin.hpp>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace grainflow::elastoplastic {

std::optional<Refusal> refuse_half_sphere(const SolverChoices& solver) {
  if (solver.deformation_gradient != "half_sphere") return std::nullopt;
  return Refusal{"deformation_gradient", "\"rate_integration\"",
                 "the law makes the current configuration its reference every step, and the half-sphere "
                 "estimator's F over one step is the difference of two noisy estimates: a bed never settles "
                 "(7-9 mm/s of jitter on the coarse 3-D hopper, docs/model.md section 10)"};
}

ElasticParameters read_elastic_parameters(const ModelContext& context, const nlohmann::json& p) {
  ElasticParameters e{};
  e.bulk_modulus_Pa = p.at("bulk_modulus_Pa");
  e.shear_modulus_Pa = p.at("shear_modulus_Pa");
  e.critical_packing_fraction = p.at("critical_packing_fraction");
  e.particle_density_kg_per_m3 = context.particle_density_kg_per_m3;
  e.particle_diameter_m = context.particle_diameter_m;
  return e;
}

std::vector<FieldSpec> history_fields() {
  return {FieldSpec{"elastic_left_cauchy_green_minus_identity", 6, "1", 0.0,
                    "b_e - I, b_e = F_e F_e^T the elastic left Cauchy-Green tensor (xx yy zz xy yz zx)"}};
}

namespace {

Eigen::Matrix3d symmetric_from(std::span<const double> v) {
  Eigen::Matrix3d m;
  m << v[0], v[3], v[5], v[3], v[1], v[4], v[5], v[4], v[2];
  return m;
}

}  // namespace

Trial predict(const ElasticParameters& p, const MaterialPoint& point, std::span<const double> history) {
  Trial t;
  t.packing_fraction = point.bulk_density_kg_per_m3 / p.particle_density_kg_per_m3;
  const Eigen::Matrix3d& L = point.velocity_gradient_per_s;
  const Eigen::Matrix3d D = 0.5 * (L + L.transpose());
  const Eigen::Matrix3d D_dev = D - D.trace() / 3 * Eigen::Matrix3d::Identity();
  t.shear_rate_per_s = std::sqrt(2 * D_dev.squaredNorm());
  const Eigen::Matrix3d& f = point.deformation_gradient;
  const Eigen::Matrix3d b = f * (symmetric_from(history) + Eigen::Matrix3d::Identity()) * f.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(0.5 * (b + b.transpose()));
  t.directions = eigen.eigenvectors();
  Eigen::Vector3d e;
  for (int k = 0; k < 3; ++k) e[k] = 0.5 * std::log(std::max(eigen.eigenvalues()[k], 1e-12));
  t.deviatoric_log_strain = e - Eigen::Vector3d::Constant(e.sum() / 3);
  t.volumetric_log_strain = std::log(p.critical_packing_fraction / t.packing_fraction);
  t.pressure_Pa = -p.bulk_modulus_Pa * t.volumetric_log_strain;
  t.shear_stress_Pa = std::sqrt(2.0) * p.shear_modulus_Pa * t.deviatoric_log_strain.norm();
  return t;
}

void finish(const ElasticParameters& p, const MaterialPoint& point, const Trial& trial, const Returned& returned,
            std::span<double> next, MaterialResponse& response) {
  // The P-wave speed sqrt((K + 4G/3) / rho_b) of the connected grains; a particle below the
  // critical packing carries no stress, and its speed is the one it has when it reconnects
  // (at phi_c): from rho_b it would grow without bound as the particle dilutes (1.8e5 m/s
  // at a packing of 2e-7, its time step then 1e-9 s, and its artificial viscosity with it).
  const double connected_density_kg_per_m3 =
      std::max(point.bulk_density_kg_per_m3, p.critical_packing_fraction * p.particle_density_kg_per_m3);
  response.wave_speed_m_per_s =
      std::sqrt((p.bulk_modulus_Pa + 4.0 / 3.0 * p.shear_modulus_Pa) / connected_density_kg_per_m3);
  response.reset_reference = true;  // the next f is the deformation over the next step
  const double volumetric = trial.volumetric_log_strain;
  const double scale = trial.shear_stress_Pa > 0 ? returned.shear_stress_Pa / trial.shear_stress_Pa : 0.0;
  const Eigen::Vector3d deviatoric = trial.deviatoric_log_strain * scale;
  const Eigen::Vector3d kirchhoff =
      Eigen::Vector3d::Constant(-returned.pressure_Pa) + 2 * p.shear_modulus_Pa * deviatoric;
  const Eigen::Matrix3d& n = trial.directions;
  response.stress_Pa = std::exp(-volumetric) * (n * kirchhoff.asDiagonal() * n.transpose());  // sigma = tau / J_e
  const Eigen::Matrix3d b = n * (2 * deviatoric).array().exp().matrix().asDiagonal() * n.transpose();
  next[0] = b(0, 0) - 1;
  next[1] = b(1, 1) - 1;
  next[2] = b(2, 2) - 1;
  next[3] = b(0, 1);
  next[4] = b(1, 2);
  next[5] = b(2, 0);
}

}  // namespace grainflow::elastoplastic
