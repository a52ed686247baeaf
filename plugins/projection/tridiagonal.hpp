#pragma once
// The tridiagonal systems of the implicit viscous step (projection_solver.cpp), one per grid
// line:
//
//   lower[i] x[i-1] + diagonal[i] x[i] + upper[i] x[i+1] = rhs[i],   i = 0 .. n-1,
//
// with lower[0] and upper[n-1] coupling to x[n-1] and x[0] on a periodic line (cyclic) and
// ignored otherwise. The systems are strictly diagonally dominant, so the Thomas algorithm
// needs no pivoting; the cyclic system is reduced to two plain ones by the Sherman-Morrison
// formula (Press et al., Numerical Recipes, 3rd ed., section 2.7.2).

#include <cstddef>
#include <span>

namespace grainflow::projection {

/// Scratch space of one line: three arrays of the line's length.
struct TridiagonalWork {
  std::span<double> factor, diagonal, correction;
};

/// Solves the plain system in place: `x` holds rhs on entry, the solution on return.
inline void solve_tridiagonal(std::span<const double> lower, std::span<const double> diagonal,
                              std::span<const double> upper, std::span<double> x, std::span<double> factor) {
  const std::size_t n = x.size();
  double pivot = diagonal[0];
  x[0] /= pivot;
  for (std::size_t i = 1; i < n; ++i) {
    factor[i] = upper[i - 1] / pivot;
    pivot = diagonal[i] - lower[i] * factor[i];
    x[i] = (x[i] - lower[i] * x[i - 1]) / pivot;
  }
  for (std::size_t i = n - 1; i-- > 0;) x[i] -= factor[i + 1] * x[i + 1];
}

/// Solves the cyclic system in place.
inline void solve_cyclic_tridiagonal(std::span<const double> lower, std::span<const double> diagonal,
                                     std::span<const double> upper, std::span<double> x, TridiagonalWork work) {
  const std::size_t n = x.size();
  if (n == 1) {  // the point is its own neighbour on both sides
    x[0] /= diagonal[0] + lower[0] + upper[0];
    return;
  }
  if (n == 2) {  // both neighbours of each point are the other point
    const double a = diagonal[0], b = lower[0] + upper[0], c = lower[1] + upper[1], d = diagonal[1];
    const double det = a * d - b * c, x0 = x[0], x1 = x[1];
    x[0] = (d * x0 - b * x1) / det;
    x[1] = (a * x1 - c * x0) / det;
    return;
  }
  // A = A' + u v^T with u = (gamma, 0 .. 0, upper[n-1]), v = (1, 0 .. 0, lower[0] / gamma).
  const double corner_low = upper[n - 1], corner_high = lower[0], gamma = -diagonal[0];
  for (std::size_t i = 0; i < n; ++i) work.diagonal[i] = diagonal[i];
  work.diagonal[0] -= gamma;
  work.diagonal[n - 1] -= corner_low * corner_high / gamma;
  solve_tridiagonal(lower, work.diagonal, upper, x, work.factor);
  for (std::size_t i = 0; i < n; ++i) work.correction[i] = 0;
  work.correction[0] = gamma;
  work.correction[n - 1] = corner_low;
  solve_tridiagonal(lower, work.diagonal, upper, work.correction, work.factor);
  const double share = (x[0] + corner_high * x[n - 1] / gamma) /
                       (1 + work.correction[0] + corner_high * work.correction[n - 1] / gamma);
  for (std::size_t i = 0; i < n; ++i) x[i] -= share * work.correction[i];
}

}  // namespace grainflow::projection
