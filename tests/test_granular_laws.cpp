// The conventional granular laws "mu_i" and "drucker_prager" at one material point, driven
// by prescribed motions (the kinematics of plugins/elastoplastic, docs/model.md).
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

/// mu(I) of Jop et al. (2006) with the plugin's defaults.
double jop_friction(double I) { return 0.38 + (0.64 - 0.38) / (1 + 0.279 / I); }

}  // namespace

TEST_CASE("mu_i: simple shear at a constant inertial number gives tau/p = mu(I)") {
  // Reference: mu(I) = mu_s + (mu_2 - mu_s)/(1 + I_0/I) with Jop et al.'s glass beads, in
  // steady simple shear at p = 1 kPa. Tolerance 1 % (the issue's).
  for (const double I : {0.01, 0.1, 1.0}) {
    CAPTURE(I);
    MaterialPointDriver point("mu_i");
    const double eps = 1 - std::exp(-1000.0 / (3 * kBulk));  // p = -K tr(e) = 1 kPa
    Eigen::Matrix3d F = compressed(eps);
    point.at(F);
    const double rate = I * std::sqrt(1000.0 / test::rho_p) / test::Dp;  // gamma_dot [1/s]
    const double dt = 1e-6 / rate;                                      // strain 1e-6 a step
    Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
    L(0, 2) = rate;
    Eigen::Matrix3d sigma;
    for (int step = 0; step < 3000; ++step) {  // 3e-3 of shear strain, 30 times the yield strain
      F = (Eigen::Matrix3d::Identity() + dt * L) * F;
      sigma = point.at(F, L, test::rho_b);
    }
    const double p = pressure(sigma);
    CHECK(p == doctest::Approx(1000.0).epsilon(0.01));  // isochoric shear keeps the pressure
    CHECK(std::abs(sigma(0, 2)) / p == doctest::Approx(jop_friction(I)).epsilon(0.01));
  }
}

TEST_CASE("mu_i and drucker_prager: isotropic compression is elastic with the bulk modulus") {
  // Reference: Hencky's law, p = -K ln(J) / J (Cauchy) under F = (1 - eps) I, no shear; back
  // to F = I, no stress (elastic, reversible). Tolerance 1e-9 relative.
  for (const char* law : {"mu_i", "drucker_prager"}) {
    CAPTURE(law);
    MaterialPointDriver point(law);
    const double eps = 1e-4, J = std::pow(1 - eps, 3);
    const Eigen::Matrix3d s = point.at(compressed(eps), Eigen::Matrix3d::Zero(), test::rho_b / J);
    CHECK(pressure(s) == doctest::Approx(-kBulk * std::log(J) / J).epsilon(1e-9));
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
    const Eigen::Matrix3d before = point.at(F);
    REQUIRE(shear_stress(before) > 0);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
    const Eigen::Matrix3d after = point.at(R * F);
    CHECK(pressure(after) == doctest::Approx(pressure(before)).epsilon(1e-9));
    CHECK(shear_stress(after) == doctest::Approx(shear_stress(before)).epsilon(1e-9));
    CHECK((after - R * before * R.transpose()).norm() < 1e-9 * before.norm());
  }
}

TEST_CASE("below the critical packing the stress is zero, and it returns on recompaction, without a jump") {
  // Reference: the separation rule (Dunatunga & Kamrin 2015) with the smooth ramp of
  // docs/model.md: zero stress and b_e = I below phi_c - w, the full stress at phi_c and
  // above, and in between at most the smooth step's largest slope, 1.5/w, times the stress
  // per unit of packing (tolerance 10 %); the hard switch (w = 0) jumps by the whole stress.
  for (const char* law : {"mu_i", "drucker_prager"}) {
    CAPTURE(law);
    MaterialPointDriver point(law);
    const double eps = 1e-4;
    const double p_full = pressure(point.at(compressed(eps)));
    REQUIRE(p_full > 0);
    // Dilated below the critical packing: no stress, and the elastic strain is forgotten.
    const Eigen::Matrix3d dilute = point.at(compressed(eps), Eigen::Matrix3d::Zero(), 0.55 * test::rho_p);
    CHECK(dilute.norm() == 0.0);
    for (const double b : point.history()) CHECK(b == 0.0);
    // Compacted back: the stress builds up again from the deformation since.
    const Eigen::Matrix3d again = point.at(compressed(2 * eps), Eigen::Matrix3d::Zero(), test::rho_b);
    CHECK(pressure(again) == doctest::Approx(p_full).epsilon(0.01));
    // The transition: the same state at packings across [phi_c - w, phi_c], nothing committed.
    double largest_jump = 0;
    const double step = 1e-4;
    for (double phi = 0.57; phi < 0.61; phi += step)
      largest_jump = std::max(largest_jump, std::abs(pressure(point.peek(compressed(2 * eps), Eigen::Matrix3d::Zero(),
                                                                         (phi + step) * test::rho_p)) -
                                                     pressure(point.peek(compressed(2 * eps), Eigen::Matrix3d::Zero(),
                                                                         phi * test::rho_p))));
    CHECK(largest_jump < 1.1 * 1.5 / 0.02 * step * p_full);
    MaterialPointDriver hard(law, {{"separation_width", 0.0}});
    hard.at(compressed(eps));
    const double below = pressure(hard.peek(compressed(eps), Eigen::Matrix3d::Zero(), (0.6 - 1e-6) * test::rho_p));
    const double at = pressure(hard.peek(compressed(eps), Eigen::Matrix3d::Zero(), 0.6 * test::rho_p));
    CHECK(below == 0.0);
    CHECK(at == doctest::Approx(p_full).epsilon(1e-9));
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
    point.at(compressed(1e-4));
    Eigen::Matrix3d F = compressed(1e-4);
    F(0, 2) = 2e-3;  // one large shear step: far beyond the cone
    // The trial state, from the shared predictor on the committed history.
    ModelContext context;
    context.particle_density_kg_per_m3 = test::rho_p;
    context.particle_diameter_m = test::Dp;
    const elastoplastic::ElasticParameters elastic = elastoplastic::read_elastic_parameters(
        context, {{"bulk_modulus_Pa", kBulk}, {"shear_modulus_Pa", kShear}, {"critical_packing_fraction", 0.6},
                  {"separation_width", 0.02}});
    MaterialPoint m;
    m.deformation_gradient = F * compressed(1e-4).inverse();
    m.bulk_density_kg_per_m3 = test::rho_b;
    const elastoplastic::Trial trial = elastoplastic::predict(elastic, m, point.history());
    const Eigen::Matrix3d s = point.at(F);
    const auto alpha = [](double angle) {
      const double t = std::tan(angle);
      return t / std::sqrt(9 + 12 * t * t);
    };
    const double A = 3 * alpha(30 * degree), B = 3 * 100.0 / std::sqrt(9 + 12 * std::pow(std::tan(30 * degree), 2));
    const double A_psi = 3 * alpha(psi * degree);
    // The return acts on the Kirchhoff stress tau = J_e sigma, J_e = exp(tr e) = exp(-p_tau / K).
    double J_e = 1;
    for (int k = 0; k < 4; ++k) J_e = std::exp(-J_e * pressure(s) / kBulk);
    const double p = J_e * pressure(s), q = J_e * shear_stress(s);
    CHECK(trial.shear_stress_Pa > A * trial.pressure_Pa + B);
    CHECK(q == doctest::Approx(A * p + B).epsilon(1e-9));
    const double ratio = (p - trial.pressure_Pa) / (trial.shear_stress_Pa - q);
    CHECK(ratio == doctest::Approx(kBulk * A_psi / kShear).epsilon(1e-9).scale(1.0));
  }
}
