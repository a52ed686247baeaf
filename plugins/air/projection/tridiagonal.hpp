#pragma once
// The tridiagonal systems of the implicit viscous step (projection_solver.cpp), one per grid
// line, solved for a batch of up to kLines lines at once:
//
//   lower[i] x[i-1] + diagonal[i] x[i] + upper[i] x[i+1] = rhs[i],   i = 0 .. n-1,
//
// with lower[0] and upper[n-1] coupling to x[n-1] and x[0] on a periodic line (cyclic) and
// ignored otherwise. The systems are strictly diagonally dominant, so the Thomas algorithm
// needs no pivoting; the cyclic system is reduced to two plain ones by the Sherman-Morrison
// formula (Press et al., Numerical Recipes, 3rd ed., section 2.7.2). The lines of a batch
// are independent, so the loops over them vectorise and hide the latency of the divisions
// along a line. Layout: entry i of line b at [i * kLines + b].

#include <cstddef>
#include <span>

namespace grainflow::projection {

/// Lines solved together (eight doubles: one AVX-512 register where GRAINFLOW_NATIVE_ARCH
/// builds for such a processor).
constexpr std::size_t kLines = 8;

/// Scratch space of a batch: three arrays of n * kLines values.
struct TridiagonalWork {
  std::span<double> factor, diagonal, correction;
};

/// Solves the plain systems of a batch in place: `x` holds rhs on entry, the solution on
/// return. A batch with fewer lines fills the others with rows of the identity.
inline void solve_tridiagonal(std::size_t n, const double* lower, const double* diagonal,
                              const double* upper, double* x, double* factor) {
  double pivot[kLines];
  for (std::size_t b = 0; b < kLines; ++b) {
    pivot[b] = diagonal[b];
    x[b] /= pivot[b];
  }
  for (std::size_t i = 1; i < n; ++i) {
    const std::size_t at = i * kLines, before = at - kLines;
    for (std::size_t b = 0; b < kLines; ++b) {
      factor[at + b] = upper[before + b] / pivot[b];
      pivot[b] = diagonal[at + b] - lower[at + b] * factor[at + b];
      x[at + b] = (x[at + b] - lower[at + b] * x[before + b]) / pivot[b];
    }
  }
  for (std::size_t i = n - 1; i-- > 0;) {
    const std::size_t at = i * kLines, after = at + kLines;
    for (std::size_t b = 0; b < kLines; ++b) x[at + b] -= factor[after + b] * x[after + b];
  }
}

/// Solves the cyclic systems of a batch in place.
inline void solve_cyclic_tridiagonal(std::size_t n, const double* lower, const double* diagonal,
                                     const double* upper, double* x, TridiagonalWork work) {
  if (n == 1) {  // the point is its own neighbour on both sides
    for (std::size_t b = 0; b < kLines; ++b) x[b] /= diagonal[b] + lower[b] + upper[b];
    return;
  }
  const std::size_t last = (n - 1) * kLines;
  if (n == 2) {  // both neighbours of each point are the other point
    for (std::size_t b = 0; b < kLines; ++b) {
      const double a = diagonal[b], c01 = lower[b] + upper[b], c10 = lower[last + b] + upper[last + b];
      const double d = diagonal[last + b], det = a * d - c01 * c10, x0 = x[b], x1 = x[last + b];
      x[b] = (d * x0 - c01 * x1) / det;
      x[last + b] = (a * x1 - c10 * x0) / det;
    }
    return;
  }
  // A = A' + u v^T with u = (gamma, 0 .. 0, upper[n-1]), v = (1, 0 .. 0, lower[0] / gamma).
  double* modified = work.diagonal.data();
  double* correction = work.correction.data();
  for (std::size_t k = 0; k < n * kLines; ++k) {
    modified[k] = diagonal[k];
    correction[k] = 0;
  }
  for (std::size_t b = 0; b < kLines; ++b) {
    const double gamma = -diagonal[b];
    modified[b] -= gamma;
    modified[last + b] -= upper[last + b] * lower[b] / gamma;
    correction[b] = gamma;
    correction[last + b] = upper[last + b];
  }
  solve_tridiagonal(n, lower, modified, upper, x, work.factor.data());
  solve_tridiagonal(n, lower, modified, upper, correction, work.factor.data());
  for (std::size_t b = 0; b < kLines; ++b) {
    const double gamma = -diagonal[b], corner_high = lower[b];
    const double share = (x[b] + corner_high * x[last + b] / gamma) /
                         (1 + correction[b] + corner_high * correction[last + b] / gamma);
    for (std::size_t i = 0; i < n; ++i) x[i * kLines + b] -= share * correction[i * kLines + b];
  }
}

}  // namespace grainflow::projection
