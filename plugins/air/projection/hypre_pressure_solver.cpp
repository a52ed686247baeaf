#include "hypre_pressure_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#if GRAINFLOW_HAVE_HYPRE
#include <HYPRE_struct_ls.h>
#include <mpi.h>
#endif

namespace grainflow::projection {

std::size_t HyprePressureSolver::Box::size() const {
  std::size_t n = 1;
  for (int a = 0; a < 3; ++a) n *= std::size_t(std::max(0, upper[a] - lower[a] + 1));
  return n;
}

std::vector<HyprePressureSolver::Box> HyprePressureSolver::decompose(const std::array<int, 3>& cells, int ranks) {
  std::vector<Box> boxes;
  const auto split = [&](auto&& self, Box box, int parts) -> void {
    if (parts == 1) {
      boxes.push_back(box);
      return;
    }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (box.upper[a] - box.lower[a] > box.upper[axis] - box.lower[axis]) axis = a;
    const int length = box.upper[axis] - box.lower[axis] + 1, first = parts / 2;
    if (length < parts)
      throw std::invalid_argument(fmt::format("pressure solver: the air's grid ({} x {} x {} cells) is too small for {} "
                                              "ranks (each rank needs a box of cells)",
                                              cells[0], cells[1], cells[2], ranks));
    const int cut = box.lower[axis] + int(std::lround(double(length) * first / parts));
    Box low = box, high = box;
    low.upper[axis] = cut - 1;
    high.lower[axis] = cut;
    self(self, low, first);
    self(self, high, parts - first);
  };
  split(split, Box{{0, 0, 0}, {cells[0] - 1, cells[1] - 1, cells[2] - 1}}, ranks);
  return boxes;
}

#if GRAINFLOW_HAVE_HYPRE

bool hypre_available() { return true; }

namespace {

/// The stencil's entries: the cell, then its neighbours below and above along x, y, z.
constexpr int kEntries = 7;
constexpr int kOffsets[kEntries][3] = {{0, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
/// PFMG's weighted-Jacobi sweeps before and after the coarse correction (hypre's default; on
/// the paper's grid one sweep costs least per step: 57 ms a step of the benchmark's source
/// flow against 62 with two and 66 with three).
constexpr int kPreconditionerSweeps = 1;

void check(HYPRE_Int code, const char* call) {
  if (code != 0) {
    char text[256] = {0};
    HYPRE_DescribeError(code, text);
    HYPRE_ClearAllErrors();
    throw std::runtime_error(fmt::format("pressure solver: hypre's {} failed: {}", call, text));
  }
}

}  // namespace

struct HyprePressureSolver::Hypre {
  MPI_Comm comm = MPI_COMM_NULL;
  HYPRE_StructGrid grid = nullptr;
  HYPRE_StructStencil stencil = nullptr;
  HYPRE_StructMatrix matrix = nullptr;
  HYPRE_StructVector b = nullptr, x = nullptr;
  HYPRE_StructSolver cg = nullptr, multigrid = nullptr;
  void destroy_solvers() {
    if (cg) HYPRE_StructPCGDestroy(cg);
    if (multigrid) HYPRE_StructPFMGDestroy(multigrid);
    cg = multigrid = nullptr;
  }
  ~Hypre() {
    destroy_solvers();
    if (b) HYPRE_StructVectorDestroy(b);
    if (x) HYPRE_StructVectorDestroy(x);
    if (matrix) HYPRE_StructMatrixDestroy(matrix);
    if (stencil) HYPRE_StructStencilDestroy(stencil);
    if (grid) HYPRE_StructGridDestroy(grid);
  }
};

HyprePressureSolver::HyprePressureSolver(const CellGrid& grid, const std::array<std::vector<std::uint8_t>, 3>& conducting,
                                         int mpi_communicator)
    : operator_(grid, conducting), hypre_(std::make_unique<Hypre>()) {
  static const bool initialised = [] { return HYPRE_Init() == 0; }();
  if (!initialised) throw std::runtime_error("pressure solver: hypre's HYPRE_Init failed");
  Hypre& h = *hypre_;
  h.comm = MPI_Comm_f2c(MPI_Fint(mpi_communicator));
  int ranks = 1;
  MPI_Comm_size(h.comm, &ranks);
  MPI_Comm_rank(h.comm, &rank_);
  boxes_ = decompose(grid.cells, ranks);
  Box& mine = boxes_[std::size_t(rank_)];
  check(HYPRE_StructGridCreate(h.comm, 3, &h.grid), "HYPRE_StructGridCreate");
  check(HYPRE_StructGridSetExtents(h.grid, mine.lower.data(), mine.upper.data()), "HYPRE_StructGridSetExtents");
  std::array<HYPRE_Int, 3> period{};
  for (int a = 0; a < 3; ++a) period[a] = grid.periodic[a] && grid.cells[a] > 1 ? grid.cells[a] : 0;
  check(HYPRE_StructGridSetPeriodic(h.grid, period.data()), "HYPRE_StructGridSetPeriodic");
  check(HYPRE_StructGridAssemble(h.grid), "HYPRE_StructGridAssemble");
  check(HYPRE_StructStencilCreate(3, kEntries, &h.stencil), "HYPRE_StructStencilCreate");
  for (int e = 0; e < kEntries; ++e) {
    HYPRE_Int offset[3] = {kOffsets[e][0], kOffsets[e][1], kOffsets[e][2]};
    check(HYPRE_StructStencilSetElement(h.stencil, e, offset), "HYPRE_StructStencilSetElement");
  }
  check(HYPRE_StructMatrixCreate(h.comm, h.grid, h.stencil, &h.matrix), "HYPRE_StructMatrixCreate");
  check(HYPRE_StructMatrixInitialize(h.matrix), "HYPRE_StructMatrixInitialize");
  for (HYPRE_StructVector* v : {&h.b, &h.x}) {
    check(HYPRE_StructVectorCreate(h.comm, h.grid, v), "HYPRE_StructVectorCreate");
    check(HYPRE_StructVectorInitialize(*v), "HYPRE_StructVectorInitialize");
  }
  values_.resize(mine.size() * kEntries);
  box_b_.resize(mine.size());
  box_p_.resize(mine.size());
}

HyprePressureSolver::~HyprePressureSolver() = default;

void HyprePressureSolver::set_coefficients(const std::array<std::vector<double>, 3>& K, std::span<const double> storage) {
  PressureOperator& A = operator_;
  A.set_coefficients(K, storage);
  pinned_.clear();
  if (A.storage.empty() && !A.floating_cells.empty()) {
    pinned_.assign(A.floating_cells.size(), A.cells.size());
    for (std::size_t c = 0; c < A.cells.size(); ++c)
      if (A.floating[c] >= 0 && pinned_[std::size_t(A.floating[c])] == A.cells.size())
        pinned_[std::size_t(A.floating[c])] = c;
  }
  const auto is_pinned = [&](std::size_t c) { return std::find(pinned_.begin(), pinned_.end(), c) != pinned_.end(); };
  Box& mine = boxes_[std::size_t(rank_)];
  std::size_t m = 0;
  for (int k = mine.lower[2]; k <= mine.upper[2]; ++k)
    for (int j = mine.lower[1]; j <= mine.upper[1]; ++j)
      for (int i = mine.lower[0]; i <= mine.upper[0]; ++i) {
        const std::array<int, 3> x{i, j, k};
        const std::size_t c = A.cells.index(x);
        double* row = &values_[m++ * kEntries];
        row[0] = A.diagonal[c];
        for (int a = 0; a < 3; ++a) {
          row[1 + 2 * a] = -A.lower[a][c];
          row[2 + 2 * a] = -A.upper[a][c];
        }
        if (pinned_.empty()) continue;
        if (is_pinned(c)) {
          std::fill(row, row + kEntries, 0.0);
          row[0] = 1;
          continue;
        }
        for (int a = 0; a < 3; ++a)  // a pinned neighbour's p is 0: its column goes
          for (int side = 0; side < 2; ++side) {
            const std::ptrdiff_t offset = side == 0 ? A.lower_offset[a][std::size_t(x[a])] : A.upper_offset[a][std::size_t(x[a])];
            if (offset != 0 && is_pinned(std::size_t(std::ptrdiff_t(c) + offset))) row[1 + 2 * a + side] = 0;
          }
      }
  HYPRE_Int entries[kEntries];
  for (int e = 0; e < kEntries; ++e) entries[e] = e;
  Hypre& h = *hypre_;
  check(HYPRE_StructMatrixSetBoxValues(h.matrix, mine.lower.data(), mine.upper.data(), kEntries, entries, values_.data()),
        "HYPRE_StructMatrixSetBoxValues");
  check(HYPRE_StructMatrixAssemble(h.matrix), "HYPRE_StructMatrixAssemble");
  // The preconditioner's hierarchy follows the coefficients: built again for each set.
  h.destroy_solvers();
  check(HYPRE_StructPFMGCreate(h.comm, &h.multigrid), "HYPRE_StructPFMGCreate");
  HYPRE_StructPFMGSetMaxIter(h.multigrid, 1);
  HYPRE_StructPFMGSetTol(h.multigrid, 0.0);
  HYPRE_StructPFMGSetZeroGuess(h.multigrid);
  // Weighted Jacobi, symmetric. PFMG's symmetric red-black Gauss-Seidel (relax type 2) took
  // three times the iterations, and on the coarse hopper in air (40 x 2 x 100 cells) its
  // V-cycle returned zero for a nonzero residual every other step, which stops the conjugate
  // gradients after one iteration.
  HYPRE_StructPFMGSetRelaxType(h.multigrid, 1);
  HYPRE_StructPFMGSetRAPType(h.multigrid, 0);    // Galerkin
  HYPRE_StructPFMGSetNumPreRelax(h.multigrid, kPreconditionerSweeps);
  HYPRE_StructPFMGSetNumPostRelax(h.multigrid, kPreconditionerSweeps);
  check(HYPRE_StructPCGCreate(h.comm, &h.cg), "HYPRE_StructPCGCreate");
  HYPRE_StructPCGSetTwoNorm(h.cg, 1);
  HYPRE_StructPCGSetPrecond(h.cg, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, h.multigrid);
  check(HYPRE_StructPCGSetup(h.cg, h.matrix, h.b, h.x), "HYPRE_StructPCGSetup");
}

PressureEquationSolver::Result HyprePressureSolver::solve(std::span<const double> rhs, std::span<double> p,
                                                          double tolerance, int max_iterations) {
  const PressureOperator& A = operator_;
  const std::size_t n = A.cells.size();
  const std::vector<double> b = A.compatible_right_hand_side(rhs, p);
  const double b_norm = largest_magnitude(b);
  if (b_norm == 0) return zero_solution(p);
  Result result;
  Box& mine = boxes_[std::size_t(rank_)];
  std::size_t m = 0;
  for (int k = mine.lower[2]; k <= mine.upper[2]; ++k)
    for (int j = mine.lower[1]; j <= mine.upper[1]; ++j)
      for (int i = mine.lower[0]; i <= mine.upper[0]; ++i, ++m) {
        const std::size_t c = A.cells.index(i, j, k);
        const bool pinned = std::find(pinned_.begin(), pinned_.end(), c) != pinned_.end();
        box_b_[m] = pinned ? 0.0 : b[c];
        box_p_[m] = pinned ? 0.0 : p[c];
      }
  Hypre& h = *hypre_;
  check(HYPRE_StructVectorSetBoxValues(h.b, mine.lower.data(), mine.upper.data(), box_b_.data()),
        "HYPRE_StructVectorSetBoxValues");
  check(HYPRE_StructVectorSetBoxValues(h.x, mine.lower.data(), mine.upper.data(), box_p_.data()),
        "HYPRE_StructVectorSetBoxValues");
  check(HYPRE_StructVectorAssemble(h.b), "HYPRE_StructVectorAssemble");
  check(HYPRE_StructVectorAssemble(h.x), "HYPRE_StructVectorAssemble");
  HYPRE_StructPCGSetTol(h.cg, 0.0);
  HYPRE_StructPCGSetAbsoluteTol(h.cg, tolerance * b_norm);
  HYPRE_StructPCGSetMaxIter(h.cg, max_iterations);
  const HYPRE_Int code = HYPRE_StructPCGSolve(h.cg, h.matrix, h.b, h.x);
  if (code != 0 && !HYPRE_CheckError(code, HYPRE_ERROR_CONV)) check(code, "HYPRE_StructPCGSolve");
  HYPRE_ClearAllErrors();
  HYPRE_Int iterations = 0;
  HYPRE_StructPCGGetNumIterations(h.cg, &iterations);
  result.iterations = int(iterations);
  check(HYPRE_StructVectorGetBoxValues(h.x, mine.lower.data(), mine.upper.data(), box_p_.data()),
        "HYPRE_StructVectorGetBoxValues");
  // Every rank's box, in rank order, onto the whole grid.
  std::vector<int> counts(boxes_.size()), displacements(boxes_.size());
  for (std::size_t r = 0, at = 0; r < boxes_.size(); at += boxes_[r].size(), ++r) {
    counts[r] = int(boxes_[r].size());
    displacements[r] = int(at);
  }
  std::vector<double> gathered(n);
  MPI_Allgatherv(box_p_.data(), counts[std::size_t(rank_)], MPI_DOUBLE, gathered.data(), counts.data(),
                 displacements.data(), MPI_DOUBLE, h.comm);
  std::size_t at = 0;
  for (const Box& box : boxes_)
    for (int k = box.lower[2]; k <= box.upper[2]; ++k)
      for (int j = box.lower[1]; j <= box.upper[1]; ++j)
        for (int i = box.lower[0]; i <= box.upper[0]; ++i) p[A.cells.index(i, j, k)] = gathered[at++];
  A.remove_floating_mean(p.data());
  // The true residual's largest magnitude, each rank over its box.
  double residual = 0;
  for (int k = mine.lower[2]; k <= mine.upper[2]; ++k)
    for (int j = mine.lower[1]; j <= mine.upper[1]; ++j)
      for (int i = mine.lower[0]; i <= mine.upper[0]; ++i)
        residual = std::max(residual, std::abs(b[A.cells.index(i, j, k)] - A.apply_at(p.data(), {i, j, k})));
  MPI_Allreduce(MPI_IN_PLACE, &residual, 1, MPI_DOUBLE, MPI_MAX, h.comm);
  result.relative_residual = residual / b_norm;
  result.converged = result.relative_residual <= tolerance;
  return result;
}

std::string HyprePressureSolver::describe() const {
  const Box& mine = boxes_[std::size_t(rank_)];
  return fmt::format("hypre {}'s conjugate gradients preconditioned by a PFMG V-cycle over {} rank(s), {} x {} x {} "
                     "cells on this one",
                     HYPRE_RELEASE_VERSION, boxes_.size(), mine.upper[0] - mine.lower[0] + 1,
                     mine.upper[1] - mine.lower[1] + 1, mine.upper[2] - mine.lower[2] + 1);
}

#else  // a build without MPI or without hypre

bool hypre_available() { return false; }

struct HyprePressureSolver::Hypre {};

HyprePressureSolver::HyprePressureSolver(const CellGrid&, const std::array<std::vector<std::uint8_t>, 3>&, int) {
  throw std::runtime_error("pressure solver: this build has no hypre (it needs GRAINFLOW_MPI and libhypre-dev)");
}
HyprePressureSolver::~HyprePressureSolver() = default;
void HyprePressureSolver::set_coefficients(const std::array<std::vector<double>, 3>&, std::span<const double>) {}
PressureEquationSolver::Result HyprePressureSolver::solve(std::span<const double>, std::span<double>, double, int) {
  return {};
}
std::string HyprePressureSolver::describe() const { return {}; }

#endif

}  // namespace grainflow::projection
