// Monaghan's cubic spline (kernel.hpp) against its defining properties, and the lane sums of
// simd.hpp that the pair loops use.
#include "kernel.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

using grainflow::CubicSplineKernel;
namespace simd = grainflow::simd;

TEST_CASE("cubic spline integrates to one in 1, 2 and 3 dimensions") {
  // Reference: normalisation int W dV = 1 (Monaghan 1992). Midpoint quadrature in r with
  // 20000 intervals; tolerance 1e-6.
  for (int d : {1, 2, 3}) {
    const CubicSplineKernel w(d);
    const double h = 1.7e-3;
    const int steps = 20000;
    const double dr = 2 * h / steps;
    double integral = 0;
    for (int k = 0; k < steps; ++k) {
      const double r = (k + 0.5) * dr;
      const double shell = d == 1 ? 2.0 : d == 2 ? 2 * std::numbers::pi * r : 4 * std::numbers::pi * r * r;
      integral += w.value(r, h) * shell * dr;
    }
    CHECK(integral == doctest::Approx(1.0).epsilon(1e-6).scale(0));
  }
}

TEST_CASE("cubic spline gradient matches the derivative of its value, and vanishes beyond 2h") {
  // Reference: central finite difference of W(r) with step 1e-6 h; relative tolerance 1e-6.
  const CubicSplineKernel w(3);
  const double h = 1.0;
  for (double q : {0.05, 0.3, 0.7, 0.99, 1.01, 1.4, 1.9}) {
    const double e = 1e-6;
    const double dwdr = (w.value(q + e, h) - w.value(q - e, h)) / (2 * e);
    CHECK(w.gradient_factor(q, h) * q == doctest::Approx(dwdr).epsilon(1e-6).scale(0));
  }
  CHECK(w.value(2.0, h) == 0.0);
  CHECK(w.gradient_factor(2.0, h) == 0.0);
  CHECK(w.gradient_factor(2.5, h) == 0.0);
  CHECK(std::isfinite(w.gradient_factor(0.0, h)));
}

TEST_CASE("SPH gradient of a linear field is exact on a cubic lattice with spacing h") {
  // Reference: sum_j V_j (x_j - x_i) (x) grad_i W_ij = I for a complete neighbourhood
  // (first-order consistency); on the lattice used by the paper (spacing = h) the cubic
  // spline reproduces it within 1 %.
  const CubicSplineKernel w(3);
  const double h = 1.0, volume = 1.0;
  double M[3][3] = {{0}};
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      for (int k = -3; k <= 3; ++k) {
        if (i == 0 && j == 0 && k == 0) continue;
        const double dx[3] = {-double(i), -double(j), -double(k)};  // x_i - x_j
        const double r = std::sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
        const double f = w.gradient_factor(r, h);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) M[a][b] += volume * (-dx[a]) * dx[b] * f;
      }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) CHECK(M[a][b] == doctest::Approx(a == b ? 1.0 : 0.0).epsilon(0.01).scale(1.0));
}

TEST_CASE("simd::sum8 gives the bits of eight simd::sum, signed zeros included") {
  // The pair passes sum their accumulators across lanes eight at a time; a run must keep its
  // bits (docs/performance.md). Reference: simd::sum, lane by lane; tolerance none (bits).
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> value(-1e3, 1e3);
  simd::v8d v[8];
  for (int a = 0; a < 8; ++a)
    for (int l = 0; l < 8; ++l) v[a][l] = value(random) * std::pow(10.0, double(l % 5) - 2.0);
  for (int l = 0; l < 8; ++l) v[7][l] = -0.0;  // 0 + (-0) + ... is +0, as in simd::sum
  double sums[8];
  simd::sum8(v, sums);
  for (int a = 0; a < 8; ++a) {
    CAPTURE(a);
    const double expected = simd::sum(v[a]);
    CHECK(std::memcmp(&sums[a], &expected, sizeof(double)) == 0);
  }
  CHECK_FALSE(std::signbit(sums[7]));
}
