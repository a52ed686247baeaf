// The conventional granular laws "mu_i" and "drucker_prager" at one material point, driven
// by prescribed motions (the kinematics of plugins/common/elastoplastic, docs/model.md).
#include "elastoplastic.hpp"
#include "material_point_driver.hpp"

#include <doctest/doctest.h>

#include <Eigen/Dense>

#include <cmath>
#include <numbers>

using namespace grainflow;
using nlohmann::json;
using test::MaterialPointDriver;

namespace {

constexpr double kBulk = 1.0e7, kShear = 6.0e6;  // the laws' default moduli [Pa]

double pressure(const Eigen::Matrix3d& s) { return -s.trace() / 3; }
/// q = sqrt(J2) of a stress.
double shear_stress(const Eigen::Matrix3d& s) {
  const Eigen::Matrix3d d = s - s.trace() / 3 * Eigen::Matrix3d::Identity();
  return std::sqrt(0.5 * d.squaredNorm());
}

/// Isotropic compression F = (1 - eps) I.
Eigen::Matrix3d compressed(double eps) { return (1 - eps) * Eigen::Matrix3d::Identity(); }

/// The bulk density at which the pressure is p: p = K ln(phi / phi_c), phi_c = 0.6.
double density_at(double p_Pa) { return test::rho_b * std::exp(p_Pa / kBulk); }

/// mu(I) of Jop et al. (2006) with the plugin's defaults.
double jop_friction(double I) { return 0.38 + (0.64 - 0.38) / (1 + 0.279 / I); }

}  // namespace

TEST_CASE("mu_i: simple shear at a constant inertial number gives tau/p = mu(I)") {
  // Reference: mu(I) = mu_s + (mu_2 - mu_s)/(1 + I_0/I) with Jop et al.'s glass beads, in
  // steady simple shear at p = 1 kPa. Tolerance 1 % (the issue's).
  for (const double I : {0.01, 0.1, 1.0}) {
    CAPTURE(I);
    MaterialPointDriver point("mu_i");
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    const double rho = density_at(1000.0);  // p = 1 kPa throughout (simple shear keeps the volume)
    const double rate = I * std::sqrt(1000.0 / test::rho_p) / test::Dp;  // gamma_dot [1/s]
    const double dt = 1e-6 / rate;                                      // strain 1e-6 a step
    Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
    L(0, 2) = rate;
    Eigen::Matrix3d sigma;
    for (int step = 0; step < 3000; ++step) {  // 3e-3 of shear strain, 30 times the yield strain
      F = (Eigen::Matrix3d::Identity() + dt * L) * F;
      sigma = point.at(F, L, rho);
    }
    const double p = pressure(sigma);
    CHECK(p * test::rho_b / rho == doctest::Approx(1000.0).epsilon(1e-9).scale(0));  // Cauchy = Kirchhoff / J_e
    CHECK(std::abs(sigma(0, 2)) / p == doctest::Approx(jop_friction(I)).epsilon(0.01).scale(0));
  }
}

TEST_CASE("mu_i and drucker_prager: isotropic compression is elastic with the bulk modulus") {
  // Reference: Hencky's law with the volume from the packing, p = -K ln(J) / J (Cauchy) where
  // the packing is phi_c / J, J = (1 - eps)^3, no shear; back at phi_c, no stress (elastic,
  // reversible). Tolerance 1e-9 relative.
  for (const char* law : {"mu_i", "drucker_prager"}) {
    CAPTURE(law);
    MaterialPointDriver point(law);
    const double eps = 1e-4, J = std::pow(1 - eps, 3);
    const Eigen::Matrix3d s = point.at(compressed(eps), Eigen::Matrix3d::Zero(), test::rho_b / J);
    CHECK(pressure(s) == doctest::Approx(-kBulk * std::log(J) / J).epsilon(1e-9).scale(0));
    CHECK(shear_stress(s) < 1e-9 * pressure(s));
    CHECK(point.wave_speed() == doctest::Approx(std::sqrt((kBulk + 4 * kShear / 3) / (test::rho_b / J))));
    const Eigen::Matrix3d back = point.at(Eigen::Matrix3d::Identity());
    CHECK(back.norm() < 1e-9 * kBulk * 3 * eps);
  }
}

TEST_CASE("mu_i and drucker_prager: a rigid rotation turns the stress and leaves its invariants unchanged") {
  // Reference: objectivity, b_e -> R b_e R^T under F -> R F. Tolerance 1e-9 relative.
  for (const char* law : {"mu_i", "drucker_prager"}) {
    CAPTURE(law);
    MaterialPointDriver point(law);
    Eigen::Matrix3d F = compressed(2e-4);
    F(0, 2) = 5e-5;  // some shear, within the elastic range
    const double rho = test::rho_b / F.determinant();
    const Eigen::Matrix3d before = point.at(F, Eigen::Matrix3d::Zero(), rho);
    REQUIRE(shear_stress(before) > 0);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
    const Eigen::Matrix3d after = point.at(R * F, Eigen::Matrix3d::Zero(), rho);
    CHECK(pressure(after) == doctest::Approx(pressure(before)).epsilon(1e-9).scale(0));
    CHECK(shear_stress(after) == doctest::Approx(shear_stress(before)).epsilon(1e-9).scale(0));
    CHECK((after - R * before * R.transpose()).norm() < 1e-9 * before.norm());
  }
}

TEST_CASE("below the critical packing the stress is zero, it returns on recompaction, and it fades without a jump") {
  // Reference: the separation rule (Dunatunga & Kamrin 2015): zero stress and b_e = I below
  // phi_c; above it p = K ln(phi/phi_c), which goes to zero at phi_c: across phi_c the
  // pressure changes by at most K dphi / phi_c per step dphi of packing (tolerance 1 %), so a
  // grain hovering at phi_c sees its stress fade, not switch on and off.
  for (const char* law : {"mu_i", "drucker_prager"}) {
    CAPTURE(law);
    MaterialPointDriver point(law);
    Eigen::Matrix3d F = compressed(1e-5);
    F(0, 2) = 2e-5;  // some elastic shear too
    const Eigen::Matrix3d full = point.at(F, Eigen::Matrix3d::Zero(), density_at(1000.0));
    CHECK(pressure(full) * std::exp(-1000.0 / kBulk) == doctest::Approx(1000.0).epsilon(1e-9).scale(0));
    // Dilated below the critical packing: no stress, and the elastic strain is forgotten.
    const Eigen::Matrix3d dilute = point.at(F, Eigen::Matrix3d::Zero(), 0.55 * test::rho_p);
    CHECK(dilute.norm() == 0.0);
    for (const double b : point.history()) CHECK(std::abs(b) < 1e-15);
    // Its wave speed, however dilute, is the connected grains' at phi_c (the time step and the
    // artificial viscosity use it): sqrt((K + 4G/3) / (phi_c rho_p)), tolerance 1e-12.
    const double connected_speed = std::sqrt((kBulk + 4 * kShear / 3) / (0.6 * test::rho_p));
    CHECK(point.wave_speed() == doctest::Approx(connected_speed).epsilon(1e-12).scale(0));
    point.at(F, Eigen::Matrix3d::Zero(), 1e-7 * test::rho_p);
    CHECK(point.wave_speed() == doctest::Approx(connected_speed).epsilon(1e-12).scale(0));
    // Compacted back: the pressure of the packing, no memory of the shear before.
    const Eigen::Matrix3d again = point.at(F, Eigen::Matrix3d::Zero(), density_at(1000.0));
    CHECK(pressure(again) * std::exp(-1000.0 / kBulk) == doctest::Approx(1000.0).epsilon(1e-9).scale(0));
    CHECK(shear_stress(again) < 1e-6 * pressure(again));
    // Across phi_c, nothing committed: continuous, no step larger than K dphi / phi_c.
    const double step = 1e-6;
    double largest_jump = 0;
    for (double phi = 0.6 - 50 * step; phi < 0.6 + 50 * step; phi += step)
      largest_jump = std::max(largest_jump,
                              std::abs(pressure(point.peek(F, Eigen::Matrix3d::Zero(), (phi + step) * test::rho_p)) -
                                       pressure(point.peek(F, Eigen::Matrix3d::Zero(), phi * test::rho_p))));
    CHECK(largest_jump < 1.01 * kBulk * step / 0.6);
    CHECK(pressure(point.peek(F, Eigen::Matrix3d::Zero(), 0.6 * test::rho_p)) == doctest::Approx(0.0).scale(1e-9));
  }
}

TEST_CASE("drucker_prager: the return puts the stress on the cone and follows the flow rule") {
  // Reference: the cone q = A p + B matched in plane strain (Bui et al. 2008, Eq 24), the
  // return dlambda = f/(G + K A A_psi) with q = q_tr - G dlambda, p = p_tr + K A_psi dlambda:
  // on the cone, and the pressure change over the shear stress change K A_psi / G (0 without
  // dilatancy). Tolerance 1e-9 relative (the return is closed-form).
  const double degree = std::numbers::pi / 180;
  for (const double psi : {0.0, 10.0}) {
    CAPTURE(psi);
    MaterialPointDriver point("drucker_prager", {{"dilatancy_angle_deg", psi}, {"cohesion_Pa", 100.0}});
    const double rho = density_at(3000.0);
    point.at(compressed(1e-4), Eigen::Matrix3d::Zero(), rho);
    Eigen::Matrix3d F = compressed(1e-4);
    F(0, 2) = 2e-3;  // one large shear step: far beyond the cone
    // The trial state, from the shared predictor on the committed history.
    ModelContext context;
    context.particle_density_kg_per_m3 = test::rho_p;
    context.particle_diameter_m = test::Dp;
    const elastoplastic::ElasticParameters elastic = elastoplastic::read_elastic_parameters(
        context, {{"bulk_modulus_Pa", kBulk}, {"shear_modulus_Pa", kShear}, {"critical_packing_fraction", 0.6}});
    MaterialPoint m;
    m.deformation_gradient = F * compressed(1e-4).inverse();
    m.bulk_density_kg_per_m3 = rho;
    const elastoplastic::Trial trial = elastoplastic::predict(elastic, m, point.history());
    const Eigen::Matrix3d s = point.at(F, Eigen::Matrix3d::Zero(), rho);
    const auto alpha = [](double angle) {
      const double t = std::tan(angle);
      return t / std::sqrt(9 + 12 * t * t);
    };
    const double A = 3 * alpha(30 * degree), B = 3 * 100.0 / std::sqrt(9 + 12 * std::pow(std::tan(30 * degree), 2));
    const double A_psi = 3 * alpha(psi * degree);
    // The return acts on the Kirchhoff stress tau = J_e sigma, J_e = phi_c / phi.
    const double J_e = test::rho_b / rho;
    const double p = J_e * pressure(s), q = J_e * shear_stress(s);
    CHECK(trial.shear_stress_Pa > A * trial.pressure_Pa + B);
    CHECK(q == doctest::Approx(A * p + B).epsilon(1e-9).scale(0));
    const double ratio = (p - trial.pressure_Pa) / (trial.shear_stress_Pa - q);
    CHECK(ratio == doctest::Approx(kBulk * A_psi / kShear).epsilon(1e-9).scale(1.0));
  }
}
