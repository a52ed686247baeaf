// The constitutive plugins at one material point, driven by prescribed deformation paths.
// References: the paper's Fig. 2 (shape of tau_zx along a loading-unloading-reloading path),
// objectivity of the Almansi strain (section 2.1, Eq 9-12), the ratio A2/A1 under confined
// compression (section 5.1: horizontal about 2/3 of vertical), the statement of section 2.1
// on the rate-dependent stress, and the reconstruction in docs/model.md.
#include "material_point_driver.hpp"
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <Eigen/Dense>

#include <cmath>

using namespace grainflow;
using nlohmann::json;

namespace {

using test::MaterialPointDriver;
using test::rho_p, test::packing, test::rho_b, test::Dp, test::g;

/// Simple shear x = X + gamma Z on top of a vertical compression z = (1 - eps) Z.
Eigen::Matrix3d sheared(double gamma, double eps) {
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 2) = gamma;
  F(2, 2) = 1 - eps;
  return F;
}

}  // namespace

TEST_CASE("almansi: tau_zx follows the shape of Fig. 2 along loading, unloading and reloading") {
  MaterialPointDriver point("almansi"), virgin("almansi");
  const double eps = 2e-4;  // vertical pre-compression, so that the mean stress tau is not zero
  for (int k = 1; k <= 20; ++k) {
    point.at(sheared(0, eps * k / 20));
    virgin.at(sheared(0, eps * k / 20));
  }
  const double s_s = point.parameters()["shear_strain_scale"], A4 = point.parameters()["A4_0"];
  const double R_u = point.parameters()["unloading_stiffness_ratio"], R_r = point.parameters()["reloading_stiffness_ratio"];
  const double dg = 0.01 * s_s;
  Eigen::Matrix3d last;  // the stress of the last step
  const auto shear_step = [&](double& gamma, double d) {
    gamma += d;
    last = point.at(sheared(gamma, eps));
    return last(2, 0);
  };
  // Unloading and reloading paths start from a turning point with the initial shear
  // stiffness times R, scaled by that point's mean stress: R A4_0 tau / (2 (1 - eps)).
  const auto path_slope = [&](double ratio, const Eigen::Matrix3d& start) {
    return ratio * A4 * std::abs(start.trace()) / 3 / (2 * (1 - eps));
  };

  // A: elastic. For gamma << s_s, tau_zx = A4(|Ea|) Ea_zx tau, Ea_zx = gamma / (2 (1 - eps)),
  // with A4 = A4_0 / (1 + |Ea|/s_s) and |Ea| = |Ea_zz| = (1/(1 - eps)^2 - 1)/2 from the
  // pre-compression.
  double gamma = 0;
  const Eigen::Matrix3d s1 = point.at(sheared(gamma += dg, eps));
  const double tau = std::abs(s1.trace()) / 3;
  const double Ea_zz = 0.5 * (1 / ((1 - eps) * (1 - eps)) - 1);
  const double slope_A = s1(2, 0) / dg;
  const double initial_slope = A4 * tau / (2 * (1 - eps));  // of the undecayed A4_0, as unloading uses
  CHECK(slope_A == doctest::Approx(initial_slope / (1 + Ea_zz / s_s)).epsilon(0.02).scale(0));
  CHECK(point.loading_state() == 0);

  // A' and B: the slope falls as the shear strain grows, and the stress saturates (yield).
  double previous = s1(2, 0), slope = slope_A;
  std::vector<double> slopes;
  while (gamma < 40 * s_s) {
    const double now = shear_step(gamma, dg);
    slopes.push_back(slope = (now - previous) / dg);
    previous = now;
  }
  CHECK(slopes[slopes.size() / 20] < 0.9 * slope_A);  // transition A'
  CHECK(slope < 0.05 * slope_A);                       // plastic: B reached
  CHECK(slope >= 0);
  CHECK(point.loading_state() == 0);

  // C-D1: the strain decreases; unloading is steep, R_u times the initial slope.
  shear_step(gamma, -dg);  // the turning point is detected here
  CHECK(point.loading_state() == 1);
  const Eigen::Matrix3d turn = last;
  const double u1 = shear_step(gamma, -dg), u2 = shear_step(gamma, -dg);
  const double unloading_slope = (u1 - u2) / dg;
  CHECK(unloading_slope == doctest::Approx(path_slope(R_u, turn)).epsilon(0.02).scale(0));
  CHECK(unloading_slope > slope_A);
  for (int k = 0; k < 3; ++k) shear_step(gamma, -dg);

  // Reloading before the stress reached zero: elastic, back along the same steep line.
  const double r0 = shear_step(gamma, dg);
  CHECK(point.loading_state() == 2);
  const double r1 = shear_step(gamma, dg);
  CHECK((r1 - r0) / dg == doctest::Approx(unloading_slope).epsilon(0.02).scale(0));

  // F: at the turning point it is on the loading envelope again and yields there: beyond
  // it the stress is that of a point loaded monotonically to the same strain.
  for (int k = 0; k < 100; ++k) previous = shear_step(gamma, dg);
  CHECK(point.loading_state() == 0);
  for (double g = dg; g <= gamma + 1e-15; g += dg) virgin.at(sheared(g, eps));
  const double on_envelope = virgin.at(sheared(gamma, eps))(2, 0);
  CHECK(previous == doctest::Approx(on_envelope).epsilon(1e-6).scale(0));
  CHECK(point.resets() == 0);
}

TEST_CASE("almansi: unloading to zero stress resets the reference, and reloading (D2) is R_r times stiffer than A") {
  // Reference: section 2.1 (reference reset at the end of unloading) and Fig. 2 (the slope
  // of D2 is higher than that of A); docs/model.md: after a reset the envelope is followed
  // with the strain amplified by R_r. Confined compression, tolerance 3 %.
  MaterialPointDriver point("almansi");
  const double R_r = point.parameters()["reloading_stiffness_ratio"];
  const auto compressed = [](double eps) {
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    F(2, 2) = 1 - eps;
    return F;
  };
  const double de = 1e-7;
  double eps = 0, a_before = 0;
  for (int k = 0; k < 5; ++k) a_before = point.at(compressed(eps += de))(2, 2);
  const double slope_A = (point.at(compressed(eps += de))(2, 2) - a_before) / de;
  for (int k = 0; k < 1000; ++k) point.at(compressed(eps += de));
  // Unload: the compression decreases until the vertical stress reaches zero.
  int steps = 0;
  while (point.resets() == 0 && steps++ < 5000) point.at(compressed(eps -= de));
  REQUIRE(point.resets() == 1);
  CHECK(eps > 0);  // the unloading line is steep: zero stress is reached before the strain is back to zero
  const double s1 = point.at(compressed(eps += de))(2, 2);
  const double s2 = point.at(compressed(eps += de))(2, 2);
  CHECK(point.loading_state() == 0);
  CHECK((s2 - s1) / de == doctest::Approx(R_r * slope_A).epsilon(0.03).scale(0));
}

TEST_CASE("almansi: a separated grain carries no rate-independent stress until compacted back to recompaction_packing") {
  // Reference: docs/model.md section 3, "Separated grains": below packing 0.465 (cut-off
  // factor 1e-3) a point has separated; with recompaction_packing it stays free of
  // rate-independent stress, its reference following it, until its packing is back at that
  // value, and then loads from there; with 0 it loads as soon as it is denser than 0.465.
  // A dilute point at 0.45 compacted vertically. Exact: no stress is zero to the last bit.
  constexpr double dilute = 0.45, target = 0.58;
  for (const double recompaction : {0.0, target}) {
    CAPTURE(recompaction);
    MaterialPointDriver point("almansi", json{{"recompaction_packing", recompaction}});
    const Eigen::Matrix3d at_rest = Eigen::Matrix3d::Zero();
    CHECK(point.at(Eigen::Matrix3d::Identity(), at_rest, dilute * rho_p).norm() == 0);
    CHECK(point.loading_state() == (recompaction > 0 ? 3 : 0));
    for (const double compacted : {0.50, 0.55, 0.57, 0.59, 0.60}) {
      CAPTURE(compacted);
      Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
      F(2, 2) = dilute / compacted;  // mass conservation: volume ratio = packing ratio
      const Eigen::Matrix3d s = point.at(F, at_rest, compacted * rho_p);
      if (compacted < recompaction) {
        CHECK(s.norm() == 0);
        CHECK(point.loading_state() == 3);
      } else {
        CHECK(s(2, 2) < -1e3);  // Pa: loading from the last reference
        CHECK(point.loading_state() == 0);
      }
    }
    // Compacted once, a point that dilates again below recompaction_packing, but stays
    // denser than the separation, unloads: it does not separate again.
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    F(2, 2) = dilute / 0.57;
    point.at(F, at_rest, 0.57 * rho_p);
    CHECK(point.loading_state() != 3);
  }
}

TEST_CASE("a pure rigid rotation gives zero Almansi stress and non-zero infinitesimal stress") {
  // Reference: Ea = (I - (F F^T)^-1)/2 = 0 for F = R (objectivity, section 2.1); the
  // infinitesimal strain of F = R is (R + R^T)/2 - I != 0.
  const double angle = 0.5;  // rad, about y
  Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
  MaterialPointDriver almansi("almansi"), infinitesimal("infinitesimal");
  Eigen::Matrix3d sa = Eigen::Matrix3d::Zero(), si = Eigen::Matrix3d::Zero();
  for (int k = 1; k <= 10; ++k) {
    const Eigen::Matrix3d Rk = Eigen::AngleAxisd(angle * k / 10, Eigen::Vector3d::UnitY()).toRotationMatrix();
    sa = almansi.at(Rk);
    si = infinitesimal.at(Rk);
  }
  CHECK(sa.norm() < 1e-6);   // Pa: round-off only
  CHECK(si.norm() > 1e3);    // Pa
  CHECK((R - Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix()).norm() == 0);
}

TEST_CASE("confined compression gives horizontal over vertical normal stress near 2/3") {
  // Reference: section 5.1 (horizontal roughly 2/3 of vertical); Eq 1-3 with A2/A1 = 2/3.
  // Tolerance 2 % over compressions from elastic to deep in the plastic range.
  for (const char* law : {"almansi", "infinitesimal"}) {
    MaterialPointDriver point(law);
    for (double eps : {1e-5, 1e-4, 1e-3, 1e-2}) {
      Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
      F(2, 2) = 1 - eps;
      const Eigen::Matrix3d s = point.at(F);
      CAPTURE(law);
      CAPTURE(eps);
      CHECK(s(2, 2) < 0);
      CHECK(s(0, 0) / s(2, 2) == doctest::Approx(2.0 / 3.0).epsilon(0.02).scale(0));
      CHECK(s(1, 1) / s(2, 2) == doctest::Approx(2.0 / 3.0).epsilon(0.02).scale(0));
    }
  }
}

TEST_CASE("normal_deviator_cap holds the normal stress differences at the cap, mean stress and shear unchanged") {
  // Reference: the definition in docs/model.md section 3: max_i |tau_ii + p| <= c p, the
  // normal part of the deviator scaled as a whole. A lateral stretch under vertical
  // compression (tau_xx/tau_zz = 0.25 without the cap) with a small shear, inside the
  // friction cone so that the friction cap does not act. Tolerance: round-off.
  const double cap = 0.35;
  MaterialPointDriver free_point("almansi"), capped_point("almansi", json{{"normal_deviator_cap", cap}});
  Eigen::Matrix3d F = sheared(1e-5, 1e-4);
  F(0, 0) = 1 + 0.5e-4;
  const Eigen::Matrix3d free = free_point.at(F), capped = capped_point.at(F);
  const double p = -free.trace() / 3;
  REQUIRE(p > 0);
  const Eigen::Matrix3d free_deviator = free + p * Eigen::Matrix3d::Identity();
  REQUIRE(free_deviator.norm() < 1.6 * p);                        // the friction cap is not active
  REQUIRE(free_deviator.diagonal().cwiseAbs().maxCoeff() > cap * p);  // the normal cap is
  CHECK(-capped.trace() / 3 == doctest::Approx(p).epsilon(1e-12).scale(0));
  CHECK((capped + p * Eigen::Matrix3d::Identity()).diagonal().cwiseAbs().maxCoeff() ==
        doctest::Approx(cap * p).epsilon(1e-12).scale(0));
  CHECK(capped(0, 2) == free(0, 2));
  CHECK(capped(0, 0) / capped(2, 2) > (2 - cap) / (2 + 2 * cap) - 0.1);  // the ratio is lifted toward 0.61
  CHECK(free(0, 0) / free(2, 2) < 0.3);
}

TEST_CASE("the wave speed gives the paper's Courant step of 2e-6 s at h = 1.67 mm") {
  // Reference: section 2.1, dt = 2e-6 s from the Courant condition; with courant_number 0.3,
  // dt = 0.3 h / c. Tolerance 5 %.
  MaterialPointDriver point("almansi");
  point.at(Eigen::Matrix3d::Identity());
  const double dt = 0.3 * 1.6667e-3 / point.wave_speed();
  CHECK(dt == doctest::Approx(2e-6).epsilon(0.05).scale(0));
}

TEST_CASE("the rate-dependent stress is below 5 % of the rate-independent stress at the paper's thresholds") {
  // Reference: section 2.1: tau_pd < about 5 % of tau_ps when (du_i/dx_j)(Dp/g)^0.5 < 0.2
  // (i != j) and < 0.04 (i = j). tau_ps is taken at the shallowest particle of a bed, half
  // a lattice spacing (0.83 mm) below the free surface: vertical stress rho_b g 0.83 mm.
  MaterialPointDriver with("almansi"), without("almansi", json{{"rate_dependent_stress", false}});
  const double rate_scale = std::sqrt(g / Dp);
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(0, 2) = 0.2 * rate_scale;
  L(0, 0) = 0.04 * rate_scale;
  L(1, 1) = -0.04 * rate_scale;
  // Compress until the vertical stress equals that of the first layer below the surface.
  const double target = rho_b * g * 0.83e-3;
  double eps = 1e-9;
  Eigen::Matrix3d s_ps;
  for (int k = 0; k < 60; ++k) {
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    F(2, 2) = 1 - eps;
    s_ps = without.at(F);
    if (-s_ps(2, 2) >= target) break;
    eps *= 1.3;
  }
  REQUIRE(-s_ps(2, 2) >= target);
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(2, 2) = 1 - eps;
  for (int k = 0; k < 3; ++k) with.at(F, Eigen::Matrix3d::Zero());
  const Eigen::Matrix3d s_total = with.at(F, L);
  const Eigen::Matrix3d tau_pd = s_total - s_ps;
  const double tau_ps = std::abs(s_ps.trace()) / 3;
  CHECK(std::abs(tau_pd(0, 2)) / tau_ps < 0.05);
  CHECK(std::abs(tau_pd(0, 0)) / tau_ps < 0.05);
  CHECK(std::abs(tau_pd(0, 2)) > 0);  // it exists
  // Dissipative: tau_pd : D >= 0.
  const Eigen::Matrix3d D = 0.5 * (L + L.transpose());
  CHECK((tau_pd.array() * D.array()).sum() > 0);
}

TEST_CASE("almansi's static strength in simple shear: tau_zx / sigma_zz saturates at 0.86 (40.7 deg), not tan 30") {
  // Issue 32: on a chute almansi's layer holds slopes up to about 40 degrees, though its heaps
  // stand at the paper's 30. The material point says why: under a vertical pre-compression
  // eps, simple shear (x = X + gamma Z) to gamma = 0.1 takes tau_zx / -sigma_zz to a plateau
  // of 0.860 (40.7 degrees) whatever eps (1e-4 to 2e-3: 0.8604 to 0.8599), with
  // sigma_xx / sigma_zz 0.67 (A2/A1). That is the slope a layer of it holds at rest; the
  // paper's angle of repose, 30 degrees, is tan 30 = 0.577. With friction_cap 0.98 instead of
  // the default 1.6 the plateau is tan 30 within 0.2 % (the study almansi_strength_2d runs the
  // hopper with it). Reference: this law's own plateau as measured (2026-12-23/24: 0.860 and
  // 0.577), tolerance 0.005; the comparison with 30 degrees is docs/validation.md's ("Incline").
  struct Case {
    nlohmann::json parameters;
    double plateau;
  };
  for (const Case& c : {Case{nlohmann::json::object(), 0.860}, Case{{{"friction_cap", 0.98}}, std::tan(M_PI / 6)}})
    for (const double eps : {1e-4, 2e-3}) {
      CAPTURE(c.parameters.dump());
      CAPTURE(eps);
      MaterialPointDriver point("almansi", c.parameters);
      for (int k = 1; k <= 40; ++k) point.at(sheared(0, eps * k / 40));
      double ratio = 0;
      for (double gamma = 2.5e-5; gamma <= 0.1; gamma += 2.5e-5) {
        const Eigen::Matrix3d s = point.at(sheared(gamma, eps));
        ratio = std::max(ratio, std::abs(s(2, 0) / s(2, 2)));
      }
      CHECK(ratio == doctest::Approx(c.plateau).epsilon(0.005).scale(0));
    }
}
