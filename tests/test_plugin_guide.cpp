// The rate-form example of docs/plugin-guide.md (docs/examples/hypoelastic, "A law in rate
// form"; issue 37, item 5), built in the tree from the same source the guide builds out of it,
// against Hooke's law.
#include "material_point_driver.hpp"
#include "run.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace grainflow;

namespace {

constexpr double kYoungsModulusPa = 1.0e7, kPoissonRatio = 0.3;  // the example's defaults
constexpr double kLambdaPa = kYoungsModulusPa * kPoissonRatio / ((1 + kPoissonRatio) * (1 - 2 * kPoissonRatio));
constexpr double kShearPa = kYoungsModulusPa / (2 * (1 + kPoissonRatio));

/// The examples built in the tree (tests/CMakeLists.txt), loaded once.
PluginRegistry& examples() {
  static PluginRegistry* r = [] {
    auto* registry = new PluginRegistry;
    registry->load_folder(GRAINFLOW_TEST_EXAMPLE_DIR, "the examples' test build");
    return registry;
  }();
  return *r;
}

/// F of a compression along z to `stretch`, the sides held (uniaxial strain).
Eigen::Matrix3d uniaxial(double stretch) { return Eigen::Vector3d(1, 1, stretch).asDiagonal(); }

}  // namespace

// Reference: Hooke's law in uniaxial strain, with the logarithmic strain the law sums (exact
// over coaxial steps): sigma_zz = (lambda + 2G) ln s, sigma_xx = sigma_yy = lambda ln s, so
// sigma_xx / sigma_zz = nu / (1 - nu). Driven as the midpoint rule drives a particle: a
// committed evaluation per step and one at the half step whose history is discarded, which must
// not accumulate. Tolerance 1e-9 of the stress: round-off over 100 steps.
TEST_CASE("the rate-form example in uniaxial strain gives Hooke's stress, its midpoint stages not accumulated") {
  test::MaterialPointDriver point("hypoelastic", nlohmann::json::object(), examples());
  const int steps = 100;
  const double final_stretch = 0.99;
  Eigen::Matrix3d stress;
  for (int k = 1; k <= steps; ++k) {
    const double before = 1 + (final_stretch - 1) * (k - 1) / steps, after = 1 + (final_stretch - 1) * k / steps;
    point.peek(uniaxial(0.5 * (before + after)));  // the second stage: read, never committed
    stress = point.at(uniaxial(after));
  }
  const double strain = std::log(final_stretch);
  CHECK(point.resets() == steps);
  CHECK(stress(2, 2) == doctest::Approx((kLambdaPa + 2 * kShearPa) * strain).epsilon(1e-9));
  CHECK(stress(0, 0) == doctest::Approx(kLambdaPa * strain).epsilon(1e-9));
  CHECK(stress(1, 1) == doctest::Approx(kLambdaPa * strain).epsilon(1e-9));
  CHECK(stress(0, 0) / stress(2, 2) == doctest::Approx(kPoissonRatio / (1 - kPoissonRatio)).epsilon(1e-9));
  CHECK(point.wave_speed() ==
        doctest::Approx(std::sqrt((kLambdaPa + 2 * kShearPa) / test::rho_b)).epsilon(1e-12));
}

// Reference: objectivity. A rigid rotation of a stressed point turns its stress with it,
// sigma -> R sigma R^T, whatever the number of steps it is taken in (the update's rotation is
// the step's polar rotation, exact). Tolerance 1e-9 of the stress's norm: round-off.
TEST_CASE("the rate-form example turns its stress with a rigid rotation, exactly") {
  test::MaterialPointDriver point("hypoelastic", nlohmann::json::object(), examples());
  const Eigen::Matrix3d compressed = uniaxial(0.99);
  const Eigen::Matrix3d before = point.at(compressed);
  Eigen::Matrix3d after;
  const int steps = 90;
  for (int k = 1; k <= steps; ++k) {
    const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.5 * M_PI * k / steps, Eigen::Vector3d::UnitY()).matrix();
    after = point.at(rotation * compressed);
  }
  const Eigen::Matrix3d quarter_turn = Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitY()).matrix();
  CHECK((after - quarter_turn * before * quarter_turn.transpose()).norm() <= 1e-9 * before.norm());
}

// Reference: Hooke's law in uniaxial strain, sigma_xx / sigma_zz = nu / (1 - nu) = 0.4286 at
// nu = 0.3, for the example's own case: a column periodic along x on a floor, settled under
// its weight (2-D, 8 x 16 particles). Every particle of a periodic lattice row sees the same
// neighbours, so the column deforms along z only and each particle is in uniaxial strain;
// the two rows nearest the free surface, where the stress is tens of Pa, are left out.
// Tolerance 1e-6 of the ratio, round-off (measured 9e-9). And equilibrium: sigma_zz at the
// lowest row is minus the weight above it per unit area, rho_b g (H - z), within 5 % (SPH next
// to the floor's ghosts and the free surface; measured 2.3 %). Settles in 0.012 s, 0.5 s of
// wall time in all.
TEST_CASE("the rate-form example's settled column has Hooke's lateral stress ratio nu / (1 - nu)") {
  const std::string plugin_path = std::string("plugin_path=[\"") + GRAINFLOW_TEST_EXAMPLE_DIR + "\"]";
  Simulation simulation(resolve_case(
      read_case(test::source_dir() / "docs" / "examples" / "hypoelastic" / "case.json", {plugin_path}),
      test::registry()));
  test::TempDir out("grainflow-hypoelastic");
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);
  const ParticleStore& store = simulation.solver().store();
  const auto& fields = simulation.solver().fields();
  const double* z = store.component(fields.position, 2);
  const double* sigma_xx = store.component(fields.stress, 0);
  const double* sigma_zz = store.component(fields.stress, 2);
  double top_m = 0, bottom_m = 1;
  for (std::size_t i = 0; i < store.size(); ++i) top_m = std::max(top_m, z[i]), bottom_m = std::min(bottom_m, z[i]);
  const double spacing_m = 0.0025, expected = kPoissonRatio / (1 - kPoissonRatio);
  double worst = 0, lowest_row_Pa = 0;
  int lowest_row = 0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    if (z[i] < top_m - 1.5 * spacing_m) worst = std::max(worst, std::abs(sigma_xx[i] / sigma_zz[i] - expected));
    if (z[i] < bottom_m + 0.5 * spacing_m) lowest_row_Pa += sigma_zz[i], ++lowest_row;
  }
  lowest_row_Pa /= lowest_row;
  const double weight_Pa = 0.6 * 2500 * 9.8 * (top_m + 0.5 * spacing_m - bottom_m);
  MESSAGE("largest |sigma_xx/sigma_zz - nu/(1-nu)|: ", worst, "; lowest row sigma_zz ", lowest_row_Pa,
          " Pa, weight above it ", weight_Pa, " Pa");
  CHECK(worst < 1e-6);
  CHECK(-lowest_row_Pa == doctest::Approx(weight_Pa).epsilon(0.05));
}
