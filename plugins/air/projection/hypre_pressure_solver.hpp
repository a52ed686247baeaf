#pragma once
// The pressure equation (pressure_operator.hpp) over many ranks (issue 35, item 2): each
// rank owns a box of the cells (recursive bisection of the grid along its longest axis,
// one box a rank) and hypre's structured-grid interface (Struct) solves it by conjugate
// gradients preconditioned with one V-cycle of PFMG, hypre's semi-coarsening multigrid
// (Falgout & Jones, "Multigrid on massively parallel architectures", 2000; Ashby & Falgout
// 1996), with weighted Jacobi sweeps so that the V-cycle is symmetric as conjugate
// gradients needs, and Galerkin coarse operators.
//
// The criterion is the multigrid solver's: max |b - A p| <= tolerance max |b|. hypre's
// conjugate gradients stop on the 2-norm of the residual, so they are given
// ||b - A p||_2 <= tolerance max |b|, which implies it (max |r| <= ||r||_2); the true
// residual's largest magnitude is then computed and reported.
//
// A closed region (no open face) with S = 0 leaves p defined up to a constant; hypre's
// multigrid wants a definite operator, so the region's first cell is pinned to p = 0
// (its row and column replaced by the identity, which for a compatible right-hand side
// gives a solution of the singular system) and the region's mean is then removed, as the
// multigrid solver returns it.
//
// The rest of the air is replicated (every rank holds the whole grid, projection_solver.hpp):
// every rank passes the same b, solves its box, and the boxes are gathered so that every
// rank receives the whole p.

#include "pressure_operator.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace grainflow::projection {

/// Whether this build has hypre (GRAINFLOW_MPI with Debian's libhypre-dev).
bool hypre_available();

class HyprePressureSolver final : public PressureEquationSolver {
 public:
  /// `mpi_communicator`: the ranks' communicator as MPI_Comm_c2f gives it
  /// (ModelContext::mpi_communicator). Throws std::invalid_argument where the grid has
  /// fewer cells than ranks along the cuts, std::runtime_error where hypre is missing.
  HyprePressureSolver(const CellGrid& grid, const std::array<std::vector<std::uint8_t>, 3>& conducting,
                      int mpi_communicator);
  ~HyprePressureSolver() override;
  HyprePressureSolver(const HyprePressureSolver&) = delete;
  HyprePressureSolver& operator=(const HyprePressureSolver&) = delete;

  void set_coefficients(const std::array<std::vector<double>, 3>& K, std::span<const double> storage = {}) override;
  Result solve(std::span<const double> b, std::span<double> p, double tolerance, int max_iterations) override;
  std::string describe() const override;

  /// A box of cells, both corners included.
  struct Box {
    std::array<int, 3> lower{}, upper{};
    std::size_t size() const;
  };
  /// The boxes of `ranks` ranks on a grid of `cells` cells, in rank order: the grid cut
  /// along its longest axis into two boxes for half the ranks each, recursively.
  static std::vector<Box> decompose(const std::array<int, 3>& cells, int ranks);

 private:
  struct Hypre;  ///< hypre's objects, so that its headers stay in the .cpp
  PressureOperator operator_;
  std::vector<Box> boxes_;
  int rank_ = 0;
  std::vector<std::size_t> pinned_;  ///< the first cell of each closed region, where S = 0
  std::vector<double> values_, box_b_, box_p_;
  std::unique_ptr<Hypre> hypre_;
};

}  // namespace grainflow::projection
