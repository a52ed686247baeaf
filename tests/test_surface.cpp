// The angle-of-repose fit (plugins/common/observer_common/surface.cpp) on synthetic piles of known slope.
// Reference: the angle the pile was built with; tolerance 1 degree. The synthetic particles
// sit on a 0.5 mm lattice, finer than the 2.5 mm columns: on the 1.67 mm lattice of the bed
// the column tops form a staircase of the line, which alone can shift a 35 degree slope to
// 33.7 degrees (tan = 1.67 mm / 2.5 mm).
#include "surface.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

using namespace grainflow;

namespace {

/// Particles on a lattice of spacing h filling, over x in [0, 0.1] m, everything below
/// z = base + height(x).
void fill(double h, double base, double (*height)(double, double), double slope, std::vector<double>& x,
          std::vector<double>& z) {
  for (double px = 0.5 * h; px < 0.1; px += h)
    for (double pz = base + 0.5 * h; pz < base + height(px, slope); pz += h) {
      x.push_back(px);
      z.push_back(pz);
    }
}

double heap(double x, double slope) { return std::max(0.002, 0.06 - slope * std::abs(x - 0.05)); }  // central pile
double crater(double x, double slope) { return std::max(0.002, 0.005 + slope * std::abs(x - 0.05)); }  // hopper remains
/// A heap whose stream dug a crater into its top: outer flanks at `slope`, crests at x = 0.04
/// and 0.06 m (0.061 and 0.06 m high), and between them walls as steep, down to 0.045 m.
double volcano(double x, double slope) {
  const double outer = std::max(0.002, 0.06 + (x < 0.05 ? 0.001 : 0.0) - slope * std::max(0.0, std::abs(x - 0.05) - 0.01));
  const double crater_wall = 0.045 + slope * std::abs(x - 0.05);
  return std::min(outer, crater_wall);
}

}  // namespace

TEST_CASE("the flank fit recovers the slope of synthetic piles and craters") {
  for (double degrees : {20.0, 25.0, 30.0, 35.0}) {
    const double slope = std::tan(degrees * std::numbers::pi / 180);
    for (auto* shape : {heap, crater}) {
      std::vector<double> x, z;
      fill(0.5e-3, 0.0, shape, slope, x, z);
      const auto profile = surface_profile(x, z, 0.0, 0.1, 0.0, 1.0, 2.5e-3);
      const auto angles = flank_angles(profile, 0.05);
      CAPTURE(degrees);
      CHECK(angles.left_deg == doctest::Approx(degrees).epsilon(1.0 / degrees).scale(0));
      CHECK(angles.right_deg == doctest::Approx(degrees).epsilon(1.0 / degrees).scale(0));
    }
  }
}

TEST_CASE("a flat surface has zero angle, and an empty region none") {
  std::vector<double> x, z;
  fill(1.6667e-3, 0.1, [](double, double) { return 0.08; }, 0.0, x, z);
  const auto angles = flank_angles(surface_profile(x, z, 0.0, 0.1, 0.1, 0.25, 2.5e-3), 0.05);
  CHECK(angles.mean_deg() == doctest::Approx(0.0).epsilon(1e-9).scale(1.0));
  const auto none = flank_angles(surface_profile(x, z, 0.0, 0.1, 0.0, 0.1, 2.5e-3), 0.05);
  CHECK(std::isnan(none.mean_deg()));
}

TEST_CASE("the outer flanks of a heap with a crater between two crests") {
  // The poured heap of mu_i at 1.25 mm came to rest with a crater under the stream (issue 32):
  // split at its crest, the band fit of a side that holds the crater's wall as well measured
  // 5.6 degrees for an outer slope of about 16. Reference: the outer slope the profile was
  // built with; tolerance 1 degree, as above. A heap with one crest keeps every column.
  for (double degrees : {16.0, 30.0}) {
    const double slope = std::tan(degrees * std::numbers::pi / 180);
    std::vector<double> x, z;
    fill(0.5e-3, 0.0, volcano, slope, x, z);
    const auto profile = surface_profile(x, z, 0.0, 0.1, 0.0, 1.0, 2.5e-3);
    const auto crest = std::max_element(profile.top_m.begin(), profile.top_m.end());
    const double split = profile.x_m[std::size_t(crest - profile.top_m.begin())];
    CAPTURE(degrees);
    REQUIRE(split < 0.05);  // the higher crest is the left one: the crater is on the right side
    const auto outer = flank_angles(outer_flanks(profile, split), split);
    CHECK(outer.left_deg == doctest::Approx(degrees).epsilon(1.0 / degrees).scale(0));
    CHECK(outer.right_deg == doctest::Approx(degrees).epsilon(1.0 / degrees).scale(0));
    CHECK(flank_angles(profile, split).right_deg < degrees - 3);  // the crater's wall in the fit
    std::vector<double> hx, hz;
    fill(0.5e-3, 0.0, heap, slope, hx, hz);
    const auto single = surface_profile(hx, hz, 0.0, 0.1, 0.0, 1.0, 2.5e-3);
    CHECK(outer_flanks(single, 0.05).x_m == single.x_m);
    // A column a grain or two low (a coarse heap's noise; here 8 mm, more than a tenth of the
    // heap's 58 mm) is no crater: the median of three columns passes over it.
    SurfaceProfile noisy = single;
    for (std::size_t k = 3; k < noisy.top_m.size(); k += 7) noisy.top_m[k] -= 0.008;
    CHECK(outer_flanks(noisy, 0.05).x_m == noisy.x_m);
  }
}
