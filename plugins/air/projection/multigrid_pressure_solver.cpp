#include "multigrid_pressure_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace grainflow::projection {

namespace {

constexpr int kSmoothingSweeps = 2;        ///< red-black sweeps before and after the coarse correction
constexpr std::size_t kDirectCells = 512;  ///< the coarsest level is factorised when it has at most this many cells
constexpr int kCoarsestSweeps = 40;        ///< otherwise: this many symmetric sweeps there

/// a . b summed in fixed blocks of kDotBlock entries, each in index order, and the blocks'
/// sums in block order: the same bits for any number of threads (an OpenMP reduction's
/// order, and so its rounding, follows the thread count, and a run in air would then
/// depend on it).
double dot(const std::vector<double>& a, const std::vector<double>& b) {
  constexpr std::size_t kDotBlock = 4096;
  const std::size_t n = a.size(), blocks = (n + kDotBlock - 1) / kDotBlock;
  std::vector<double> partial(blocks, 0.0);
  const std::ptrdiff_t m = std::ptrdiff_t(blocks);
#pragma omp parallel for schedule(static) if (n >= kParallelPoints)
  for (std::ptrdiff_t k = 0; k < m; ++k) {
    const std::size_t first = std::size_t(k) * kDotBlock, last = std::min(n, first + kDotBlock);
    double s = 0;
    for (std::size_t i = first; i < last; ++i) s += a[i] * b[i];
    partial[std::size_t(k)] = s;
  }
  double s = 0;
  for (double v : partial) s += v;
  return s;
}

}  // namespace

MultigridPressureSolver::MultigridPressureSolver(const CellGrid& grid,
                                                 const std::array<std::vector<std::uint8_t>, 3>& conducting) {
  levels_.emplace_back(grid, conducting);
  while (levels_.back().cells.size() > kDirectCells) {
    const Level& last = levels_.back();
    bool any = false;
    for (int a = 0; a < 3; ++a) any = any || (last.grid.cells[a] % 2 == 0);
    if (!any) break;
    levels_.push_back(coarsen(last));
  }
  coarsest_direct_ = levels_.back().cells.size() <= kDirectCells;
  const std::size_t n = levels_.front().cells.size();
  r_.assign(n, 0);
  z_.assign(n, 0);
  d_.assign(n, 0);
  q_.assign(n, 0);
}

void MultigridPressureSolver::Level::allocate_work() {
  const std::size_t n = cells.size();
  x.assign(n, 0);
  b.assign(n, 0);
  r.assign(n, 0);
  colours_independent = true;
  for (int a = 0; a < 3; ++a)
    if (grid.periodic[a] && grid.cells[a] > 1 && grid.cells[a] % 2 == 1) colours_independent = false;
}

MultigridPressureSolver::Level MultigridPressureSolver::coarsen(const Level& fine) const {
  Level coarse;
  coarse.grid = fine.grid;
  for (int a = 0; a < 3; ++a) {
    coarse.coarsened[a] = fine.grid.cells[a] % 2 == 0;
    if (coarse.coarsened[a]) {
      coarse.grid.cells[a] /= 2;
      coarse.grid.spacing_m[a] *= 2;
    }
  }
  coarse.build_structure();
  coarse.allocate_work();
  // A coarse face conducts where any fine face on it does.
  for (int a = 0; a < 3; ++a) {
    coarse.conducting[a].assign(coarse.faces[a].size(), 0);
    for (std::size_t f = 0; f < fine.faces[a].size(); ++f) {
      auto x = fine.faces[a].point(f);
      if (!fine.conducting[a][f]) continue;
      if (coarse.coarsened[a] && x[a] % 2 == 1) continue;  // a fine face inside a coarse cell
      for (int b = 0; b < 3; ++b)
        if (coarse.coarsened[b]) x[b] /= 2;
      coarse.conducting[a][coarse.faces[a].index(x)] = 1;
    }
  }
  coarse.label_floating();
  return coarse;
}

void MultigridPressureSolver::restrict_weights(const Level& fine, Level& coarse) const {
  for (int a = 0; a < 3; ++a) {
    // Mean of K over the fine faces on the coarse face, divided by the coarse H_a^2.
    double share = coarse.coarsened[a] ? 0.25 : 1.0;
    for (int b = 0; b < 3; ++b)
      if (b != a && coarse.coarsened[b]) share *= 0.5;
    const Lattice& cf = coarse.faces[a];
    const Lattice& ff = fine.faces[a];
    const int s0 = coarse.coarsened[0] ? 1 : 0, s1 = coarse.coarsened[1] ? 1 : 0, s2 = coarse.coarsened[2] ? 1 : 0;
    const int n0 = a == 0 ? 1 : 1 << s0, n1 = a == 1 ? 1 : 1 << s1, n2 = a == 2 ? 1 : 1 << s2;
#pragma omp parallel for collapse(2) schedule(static) if (cf.size() >= kParallelPoints)
    for (int k = 0; k < cf.n[2]; ++k)
      for (int j = 0; j < cf.n[1]; ++j)
        for (int i = 0; i < cf.n[0]; ++i) {
          double sum = 0;
          for (int dk = 0; dk < n2; ++dk)
            for (int dj = 0; dj < n1; ++dj)
              for (int di = 0; di < n0; ++di)
                sum += fine.face_weight[a][ff.index((i << s0) + di, (j << s1) + dj, (k << s2) + dk)];
          coarse.face_weight[a][cf.index(i, j, k)] = share * sum;
        }
  }
  // S restricted as the residual is.
  coarse.storage.assign(fine.storage.empty() ? 0 : coarse.cells.size(), 0.0);
  if (!fine.storage.empty()) restrict_mean(fine, coarse, fine.storage.data(), coarse.storage.data());
  coarse.build_stencil();
}

void MultigridPressureSolver::set_coefficients(const std::array<std::vector<double>, 3>& K,
                                               std::span<const double> storage) {
  levels_.front().set_coefficients(K, storage);
  for (std::size_t l = 1; l < levels_.size(); ++l) restrict_weights(levels_[l - 1], levels_[l]);
  if (coarsest_direct_) factorise_coarsest();
}

void MultigridPressureSolver::factorise_coarsest() {
  const Level& L = levels_.back();
  const Lattice& cells = L.cells;
  const auto n = Eigen::Index(cells.size());
  coarsest_matrix_.setZero(n, n);
  double mean_diagonal = 0;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const auto x = cells.point(c);
    const auto i = Eigen::Index(c);
    coarsest_matrix_(i, i) += L.diagonal[c];
    mean_diagonal += L.diagonal[c];
    for (int a = 0; a < 3; ++a) {
      const std::size_t xa = std::size_t(x[a]);
      coarsest_matrix_(i, i + L.lower_offset[a][xa]) -= L.lower[a][c];
      coarsest_matrix_(i, i + L.upper_offset[a][xa]) -= L.upper[a][c];
    }
  }
  mean_diagonal = n > 0 ? mean_diagonal / double(n) : 1.0;
  // A closed region: A + s 1 1^T over it is definite and gives the zero-mean solution for a
  // compatible right-hand side (with S > 0, A is definite already).
  if (L.storage.empty()) {
    for (std::size_t c = 0; c < cells.size(); ++c)
      for (std::size_t e = 0; e < cells.size(); ++e)
        if (L.floating[c] >= 0 && L.floating[c] == L.floating[e])
          coarsest_matrix_(Eigen::Index(c), Eigen::Index(e)) +=
              (mean_diagonal > 0 ? mean_diagonal : 1.0) / L.floating_cells[std::size_t(L.floating[c])];
  }
  coarsest_factor_.compute(coarsest_matrix_);
  if (coarsest_factor_.info() != Eigen::Success)
    throw std::runtime_error("pressure solver: the coarsest-level matrix is not positive definite");
}

void MultigridPressureSolver::apply(std::span<const double> p, std::span<double> out) const {
  levels_.front().apply(p.data(), out.data());
}

void MultigridPressureSolver::residual(const Level& L, const double* x, const double* b, double* r) {
  L.apply(x, r);
  const std::ptrdiff_t n = std::ptrdiff_t(L.cells.size());
#pragma omp parallel for schedule(static) if (L.cells.size() >= kParallelPoints)
  for (std::ptrdiff_t c = 0; c < n; ++c) r[c] = b[c] - r[c];
}

void MultigridPressureSolver::smooth(Level& L, bool forward) {
  const int nx = L.grid.cells[0], ny = L.grid.cells[1], nz = L.grid.cells[2];
  double* x = L.x.data();
  const double* b = L.b.data();
  const auto update = [&](int i, int j, int k) {
    const std::size_t c = L.cells.index(i, j, k);
    const std::ptrdiff_t s = std::ptrdiff_t(c);
    const double sum = L.lower[0][c] * x[s + L.lower_offset[0][std::size_t(i)]] +
                       L.upper[0][c] * x[s + L.upper_offset[0][std::size_t(i)]] +
                       L.lower[1][c] * x[s + L.lower_offset[1][std::size_t(j)]] +
                       L.upper[1][c] * x[s + L.upper_offset[1][std::size_t(j)]] +
                       L.lower[2][c] * x[s + L.lower_offset[2][std::size_t(k)]] +
                       L.upper[2][c] * x[s + L.upper_offset[2][std::size_t(k)]];
    x[c] = (b[c] + sum) * L.inverse_diagonal[c];
  };
  for (int pass = 0; pass < 2; ++pass) {
    const int colour = forward ? pass : 1 - pass;
    if (L.colours_independent) {
#pragma omp parallel for collapse(2) schedule(static) if (L.cells.size() >= kParallelPoints)
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = (colour + j + k) & 1; i < nx; i += 2) update(i, j, k);
    } else if (forward) {  // an odd periodic axis couples cells of one colour: in order
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = (colour + j + k) & 1; i < nx; i += 2) update(i, j, k);
    } else {
      for (int k = nz - 1; k >= 0; --k)
        for (int j = ny - 1; j >= 0; --j)
          for (int i = nx - 1 - ((nx - 1 + colour + j + k) & 1); i >= 0; i -= 2) update(i, j, k);
    }
  }
}

void MultigridPressureSolver::restrict_mean(const Level& fine, const Level& coarse, const double* in, double* out) {
  const int sx = coarse.coarsened[0] ? 1 : 0, sy = coarse.coarsened[1] ? 1 : 0, sz = coarse.coarsened[2] ? 1 : 0;
  const double share = 1.0 / double(1 << (sx + sy + sz));
  std::fill(out, out + coarse.cells.size(), 0.0);
  for (int k = 0; k < fine.grid.cells[2]; ++k)
    for (int j = 0; j < fine.grid.cells[1]; ++j)
      for (int i = 0; i < fine.grid.cells[0]; ++i)
        out[coarse.cells.index(i >> sx, j >> sy, k >> sz)] += share * in[fine.cells.index(i, j, k)];
}

void MultigridPressureSolver::vcycle(std::size_t l) {
  Level& L = levels_[l];
  std::fill(L.x.begin(), L.x.end(), 0.0);
  if (l + 1 == levels_.size()) {
    if (coarsest_direct_) {
      const Eigen::Map<const Eigen::VectorXd> b(L.b.data(), Eigen::Index(L.b.size()));
      Eigen::Map<Eigen::VectorXd>(L.x.data(), Eigen::Index(L.x.size())) = coarsest_factor_.solve(b);
    } else {
      for (int s = 0; s < kCoarsestSweeps; ++s) smooth(L, true);
      for (int s = 0; s < kCoarsestSweeps; ++s) smooth(L, false);
    }
    return;
  }
  for (int s = 0; s < kSmoothingSweeps; ++s) smooth(L, true);
  residual(L, L.x.data(), L.b.data(), L.r.data());
  Level& C = levels_[l + 1];
  // Restriction: mean of the children; prolongation: the parent's value.
  restrict_mean(L, C, L.r.data(), C.b.data());
  const int nx = L.grid.cells[0], ny = L.grid.cells[1], nz = L.grid.cells[2];
  const int sx = C.coarsened[0] ? 1 : 0, sy = C.coarsened[1] ? 1 : 0, sz = C.coarsened[2] ? 1 : 0;
  vcycle(l + 1);
#pragma omp parallel for collapse(2) schedule(static) if (L.cells.size() >= kParallelPoints)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) L.x[L.cells.index(i, j, k)] += C.x[C.cells.index(i >> sx, j >> sy, k >> sz)];
  for (int s = 0; s < kSmoothingSweeps; ++s) smooth(L, false);
}

void MultigridPressureSolver::precondition(const double* r, double* z) {
  Level& fine = levels_.front();
  std::copy(r, r + fine.cells.size(), fine.b.begin());
  vcycle(0);
  // In a closed region z may carry a constant; A ignores it and r . z does not see it (r
  // has zero mean there), so only the final p is made zero-mean.
  std::copy(fine.x.begin(), fine.x.end(), z);
}

PressureEquationSolver::Result MultigridPressureSolver::solve(std::span<const double> rhs, std::span<double> p, double tolerance,
                                             int max_iterations) {
  const Level& fine = levels_.front();
  const std::size_t n = fine.cells.size();
  const std::vector<double> b = fine.compatible_right_hand_side(rhs, p);
  const double b_norm = largest_magnitude(b);
  if (b_norm == 0) return zero_solution(p);
  Result result;
  residual(fine, p.data(), b.data(), r_.data());
  fine.remove_floating_mean(r_.data());
  precondition(r_.data(), z_.data());
  d_ = z_;
  double rz = dot(r_, z_);
  double r_norm = largest_magnitude(r_);
  const std::ptrdiff_t m = std::ptrdiff_t(n);
  while (r_norm > tolerance * b_norm && result.iterations < max_iterations) {
    fine.apply(d_.data(), q_.data());
    const double alpha = rz / dot(d_, q_);
#pragma omp parallel for schedule(static) if (n >= kParallelPoints)
    for (std::ptrdiff_t c = 0; c < m; ++c) {
      p[std::size_t(c)] += alpha * d_[std::size_t(c)];
      r_[std::size_t(c)] -= alpha * q_[std::size_t(c)];
    }
    precondition(r_.data(), z_.data());
    const double rz_next = dot(r_, z_);
    const double beta = rz_next / rz;
    rz = rz_next;
#pragma omp parallel for schedule(static) if (n >= kParallelPoints)
    for (std::ptrdiff_t c = 0; c < m; ++c) d_[std::size_t(c)] = z_[std::size_t(c)] + beta * d_[std::size_t(c)];
    r_norm = largest_magnitude(r_);
    ++result.iterations;
  }
  fine.remove_floating_mean(p.data());
  // The reported residual is recomputed, not the recurrence's.
  residual(fine, p.data(), b.data(), r_.data());
  result.relative_residual = largest_magnitude(r_) / b_norm;
  result.converged = r_norm <= tolerance * b_norm;
  return result;
}

std::string MultigridPressureSolver::describe() const {
  std::string text;
  for (const auto& L : levels_)
    text += fmt::format("{}{}x{}x{}", text.empty() ? "" : ", ", L.grid.cells[0], L.grid.cells[1], L.grid.cells[2]);
  return fmt::format("conjugate gradients preconditioned by a multigrid V-cycle on {} levels ({}), coarsest {}",
                     levels_.size(), text, coarsest_direct_ ? "factorised" : "smoothed");
}

}  // namespace grainflow::projection
