#pragma once
// Monaghan's cubic-spline kernel with support 2h (Monaghan 1992, paper section 2.1):
//   W(r, h) = sigma_d / h^d * { 1 - 3/2 q^2 + 3/4 q^3   0 <= q < 1
//                               1/4 (2 - q)^3           1 <= q < 2
//                               0                       q >= 2 },   q = r/h,
// with sigma_1 = 2/3, sigma_2 = 10/(7 pi), sigma_3 = 1/pi.

#include "simd.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace grainflow {

class CubicSplineKernel {
 public:
  explicit CubicSplineKernel(int dimensions = 3) : dimensions_(dimensions) {
    sigma_ = dimensions == 1 ? 2.0 / 3.0 : dimensions == 2 ? 10.0 / (7.0 * std::numbers::pi) : 1.0 / std::numbers::pi;
  }

  int dimensions() const { return dimensions_; }
  static constexpr double support_factor = 2.0;  ///< W vanishes beyond 2h

  double value(double r, double h) const {
    const double q = r / h;
    const double norm = sigma_ / power_h(h);
    if (q < 1.0) return norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return norm * 0.25 * t * t * t;
    }
    return 0.0;
  }

  /// (1/r) dW/dr, so that grad_i W_ij = (x_i - x_j) * gradient_factor(r_ij, h).
  /// Finite at r = 0. Branch-free and with one division, so that neighbour loops vectorise.
  double gradient_factor(double r, double h) const {
    const double inv_h = 1.0 / h;
    const double q = r * inv_h;
    const double norm = sigma_ * inverse_power_h(inv_h) * inv_h * inv_h;
    const double t = 2.0 - q;
    const double inner = norm * (-3.0 + 2.25 * q);
    const double outer = norm * (-0.75 * t * t / q);
    return q < 1.0 ? inner : (q < 2.0 ? outer : 0.0);
  }

  /// gradient_factor() on eight pairs at once; lanes with r >= 2h give 0.
  simd::v8d gradient_factor(simd::v8d r, simd::v8d h) const {
    using simd::v8d;
    const v8d inv_h = 1.0 / h;
    const v8d q = r * inv_h;
    const v8d ih2 = inv_h * inv_h;
    const v8d norm = sigma_ * (dimensions_ == 3 ? ih2 * ih2 * inv_h : dimensions_ == 2 ? ih2 * ih2 : ih2 * inv_h);
    const v8d t = 2.0 - q;
    const v8d inner = norm * (-3.0 + 2.25 * q);
    const v8d outer = norm * (-0.75 * t * t / q);
    return q < 1.0 ? inner : (q < 2.0 ? outer : v8d{});
  }

 private:
  double power_h(double h) const { return dimensions_ == 3 ? h * h * h : dimensions_ == 2 ? h * h : h; }
  double inverse_power_h(double inv_h) const {
    return dimensions_ == 3 ? inv_h * inv_h * inv_h : dimensions_ == 2 ? inv_h * inv_h : inv_h;
  }

  int dimensions_;
  double sigma_;
};

}  // namespace grainflow
