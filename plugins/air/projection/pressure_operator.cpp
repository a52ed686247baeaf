#include "pressure_operator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace grainflow::projection {

double largest_magnitude(std::span<const double> v) {
  double m = 0;
  const std::ptrdiff_t n = std::ptrdiff_t(v.size());
#pragma omp parallel for reduction(max : m) schedule(static) if (v.size() >= kParallelPoints)
  for (std::ptrdiff_t i = 0; i < n; ++i) m = std::max(m, std::abs(v[std::size_t(i)]));
  return m;
}

PressureOperator::PressureOperator(const CellGrid& g, const std::array<std::vector<std::uint8_t>, 3>& conducting_faces)
    : grid(g), conducting(conducting_faces) {
  build_structure();
  for (int a = 0; a < 3; ++a)
    if (conducting[a].size() != faces[a].size())
      throw std::invalid_argument(fmt::format("pressure solver: {} faces given along axis {}, the grid has {}",
                                              conducting[a].size(), a, faces[a].size()));
  label_floating();
}

void PressureOperator::build_structure() {
  cells = grid.cell_lattice();
  for (int a = 0; a < 3; ++a) faces[a] = grid.face_lattice(a);
  const std::size_t n = cells.size();
  diagonal.assign(n, 0);
  inverse_diagonal.assign(n, 0);
  for (int a = 0; a < 3; ++a) {
    lower[a].assign(n, 0);
    upper[a].assign(n, 0);
    face_weight[a].assign(faces[a].size(), 0);
    const int m = grid.cells[a];
    const std::ptrdiff_t s = cells.stride(a);
    lower_offset[a].assign(std::size_t(m), 0);
    upper_offset[a].assign(std::size_t(m), 0);
    for (int x = 0; x < m; ++x) {
      const int lo = shifted(x, -1, m, grid.periodic[a]), hi = shifted(x, 1, m, grid.periodic[a]);
      // Without a neighbour the weight is 0; the offset then points at the cell itself.
      lower_offset[a][std::size_t(x)] = lo < 0 ? 0 : (lo - x) * s;
      upper_offset[a][std::size_t(x)] = hi < 0 ? 0 : (hi - x) * s;
    }
  }
}

void PressureOperator::label_floating() {
  // Regions of cells joined by conducting faces (flood fill); a region that reaches no
  // conducting boundary face (no open face) is closed.
  std::vector<int> region(cells.size(), -1);
  std::vector<std::uint8_t> open_region;
  std::vector<std::size_t> stack;
  int regions = 0;
  for (std::size_t seed = 0; seed < cells.size(); ++seed) {
    if (region[seed] >= 0) continue;
    bool open = false;
    region[seed] = regions;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      const auto x = cells.point(c);
      for (int a = 0; a < 3; ++a) {
        if (!active_axis(a)) continue;
        for (int side = 0; side < 2; ++side) {
          std::array<int, 3> f = x;
          if (side == 1) f[a] = shifted(x[a], 1, faces[a].n[a], grid.periodic[a]);
          if (!conducting[a][faces[a].index(f)]) continue;
          const int y = shifted(x[a], side == 0 ? -1 : 1, grid.cells[a], grid.periodic[a]);
          if (y < 0) {
            open = true;
            continue;
          }
          std::array<int, 3> nb = x;
          nb[a] = y;
          const std::size_t ci = cells.index(nb);
          if (region[ci] < 0) {
            region[ci] = regions;
            stack.push_back(ci);
          }
        }
      }
    }
    open_region.push_back(open ? 1 : 0);
    ++regions;
  }
  std::vector<int> floating_index(std::size_t(regions), -1);
  int closed = 0;
  for (int r = 0; r < regions; ++r)
    if (!open_region[std::size_t(r)]) floating_index[std::size_t(r)] = closed++;
  floating.assign(cells.size(), -1);
  floating_cells.assign(std::size_t(closed), 0);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const int f = floating_index[std::size_t(region[c])];
    floating[c] = f;
    if (f >= 0) floating_cells[std::size_t(f)] += 1;
  }
}

void PressureOperator::set_coefficients(const std::array<std::vector<double>, 3>& K, std::span<const double> S) {
  if (!S.empty() && S.size() != cells.size())
    throw std::invalid_argument(
        fmt::format("pressure solver: {} storage coefficients given, the grid has {} cells", S.size(), cells.size()));
  storage.assign(S.begin(), S.end());
  for (int a = 0; a < 3; ++a) {
    if (K[a].size() != faces[a].size())
      throw std::invalid_argument(fmt::format("pressure solver: {} coefficients given along axis {}, the grid has "
                                              "{} faces", K[a].size(), a, faces[a].size()));
    const double h = grid.spacing_m[a];
    for (std::size_t f = 0; f < K[a].size(); ++f) face_weight[a][f] = conducting[a][f] ? K[a][f] / (h * h) : 0.0;
  }
  build_stencil();
}

void PressureOperator::build_stencil() {
  const int nx = grid.cells[0], ny = grid.cells[1], nz = grid.cells[2];
#pragma omp parallel for collapse(2) schedule(static) if (cells.size() >= kParallelPoints)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::array<int, 3> x{i, j, k};
        const std::size_t c = cells.index(x);
        double sum = 0;
        for (int a = 0; a < 3; ++a) {
          lower[a][c] = upper[a][c] = 0;
          if (!active_axis(a)) continue;
          auto hi = x;
          hi[a] = shifted(x[a], 1, faces[a].n[a], grid.periodic[a]);
          const std::size_t lo_face = faces[a].index(x), hi_face = faces[a].index(hi);
          const double wl = conducting[a][lo_face] ? face_weight[a][lo_face] : 0.0;
          const double wu = conducting[a][hi_face] ? face_weight[a][hi_face] : 0.0;
          const bool has_lo = shifted(x[a], -1, grid.cells[a], grid.periodic[a]) >= 0;
          const bool has_hi = shifted(x[a], 1, grid.cells[a], grid.periodic[a]) >= 0;
          // A conducting boundary face holds p = 0 there: ghost -p, twice the weight on the diagonal.
          sum += (has_lo ? wl : 2 * wl) + (has_hi ? wu : 2 * wu);
          if (has_lo) lower[a][c] = wl;
          if (has_hi) upper[a][c] = wu;
        }
        if (!storage.empty()) sum += storage[c];
        diagonal[c] = sum;
        inverse_diagonal[c] = sum > 0 ? 1.0 / sum : 0.0;
      }
}

void PressureOperator::apply(const double* p, double* out) const {
  const int nx = grid.cells[0], ny = grid.cells[1], nz = grid.cells[2];
#pragma omp parallel for collapse(2) schedule(static) if (cells.size() >= kParallelPoints)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const std::ptrdiff_t ly = lower_offset[1][std::size_t(j)], uy = upper_offset[1][std::size_t(j)];
      const std::ptrdiff_t lz = lower_offset[2][std::size_t(k)], uz = upper_offset[2][std::size_t(k)];
      const std::size_t row = cells.index(0, j, k);
      for (int i = 0; i < nx; ++i) {
        const std::size_t c = row + std::size_t(i);
        const std::ptrdiff_t s = std::ptrdiff_t(c);
        out[c] = diagonal[c] * p[c] -
                 (lower[0][c] * p[s + lower_offset[0][std::size_t(i)]] + upper[0][c] * p[s + upper_offset[0][std::size_t(i)]] +
                  lower[1][c] * p[s + ly] + upper[1][c] * p[s + uy] + lower[2][c] * p[s + lz] + upper[2][c] * p[s + uz]);
      }
    }
}

double PressureOperator::apply_at(const double* p, const std::array<int, 3>& x) const {
  const std::size_t c = cells.index(x);
  const std::ptrdiff_t s = std::ptrdiff_t(c);
  double neighbours = 0;
  for (int a = 0; a < 3; ++a)
    neighbours += lower[a][c] * p[s + lower_offset[a][std::size_t(x[a])]] +
                  upper[a][c] * p[s + upper_offset[a][std::size_t(x[a])]];
  return diagonal[c] * p[c] - neighbours;
}

void PressureOperator::remove_floating_mean(double* v) const {
  if (floating_cells.empty() || !storage.empty()) return;
  std::vector<double> sum(floating_cells.size(), 0.0);
  const std::size_t n = cells.size();
  for (std::size_t c = 0; c < n; ++c)
    if (floating[c] >= 0) sum[std::size_t(floating[c])] += v[c];
  for (std::size_t r = 0; r < sum.size(); ++r) sum[r] /= floating_cells[r];
  for (std::size_t c = 0; c < n; ++c)
    if (floating[c] >= 0) v[c] -= sum[std::size_t(floating[c])];
}

std::vector<double> PressureOperator::compatible_right_hand_side(std::span<const double> rhs,
                                                                std::span<const double> p) const {
  const std::size_t n = cells.size();
  if (rhs.size() != n || p.size() != n)
    throw std::invalid_argument(
        fmt::format("pressure solver: vectors of {} and {} values for {} cells", rhs.size(), p.size(), n));
  std::vector<double> b(rhs.begin(), rhs.end());
  remove_floating_mean(b.data());
  return b;
}

PressureEquationSolver::Result PressureEquationSolver::zero_solution(std::span<double> p) {
  std::fill(p.begin(), p.end(), 0.0);
  Result result;
  result.converged = true;
  return result;
}

}  // namespace grainflow::projection
