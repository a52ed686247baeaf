#pragma once
// The pressure equation (pressure_operator.hpp) on one rank's whole grid: conjugate
// gradients preconditioned with one geometric multigrid V-cycle:
// cell-centred coarsening by 2 along every axis whose cell count is even; coarse face
// coefficients are the mean of the fine ones on the coarse face (re-discretisation, which
// keeps the coarse operator's scale right for piecewise-constant transfers, where the
// Galerkin product would be twice too stiff); piecewise-constant prolongation and its
// scaled transpose (the mean of the children) as restriction; red-black Gauss-Seidel,
// pre-smoothing red then black and post-smoothing black then red so that the V-cycle is
// symmetric, as conjugate gradients needs (two sweeps each way; in order, not in parallel,
// where an odd periodic axis couples cells of one colour). Coarsening stops at 512 cells or
// fewer, factorised by dense Cholesky (the 80 x 4 x 200 grid: 4 levels down to 10 x 1 x 25),
// or where no axis has an even count, smoothed then by 40 symmetric sweeps. In a closed
// region the right-hand side is made compatible (its mean over the region removed) and the
// mean of p over the region is zero; with S > 0 every region is definite. The coarse S is
// the mean of the fine S below it. Threads share its loops; its sums do not depend on
// their number.

#include "pressure_operator.hpp"

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace grainflow::projection {

class MultigridPressureSolver final : public PressureEquationSolver {
 public:
  /// `conducting[a]`, on grid.face_lattice(a): 1 where a face lets air through.
  MultigridPressureSolver(const CellGrid& grid, const std::array<std::vector<std::uint8_t>, 3>& conducting);

  /// Also rebuilds the coarse levels and the coarsest factorisation.
  void set_coefficients(const std::array<std::vector<double>, 3>& K, std::span<const double> storage = {}) override;

  /// out = A p for the current coefficients.
  void apply(std::span<const double> p, std::span<double> out) const;

  Result solve(std::span<const double> b, std::span<double> p, double tolerance, int max_iterations) override;

  /// The levels of the hierarchy.
  std::string describe() const override;

 private:
  struct Level : PressureOperator {
    /// The finest level: the operator on `grid` and its work arrays.
    Level(const CellGrid& grid, const std::array<std::vector<std::uint8_t>, 3>& conducting)
        : PressureOperator(grid, conducting) {
      allocate_work();
    }
    Level() = default;
    std::array<bool, 3> coarsened{};  ///< halved along this axis from the finer level
    bool colours_independent = true;  ///< red-black colouring valid (no odd periodic axis)
    std::vector<double> x, b, r;      ///< V-cycle work arrays
    /// The work arrays and the colouring, after build_structure().
    void allocate_work();
  };

  Level coarsen(const Level& fine) const;
  void restrict_weights(const Level& fine, Level& coarse) const;
  void factorise_coarsest();

  static void residual(const Level& level, const double* x, const double* b, double* r);
  static void smooth(Level& level, bool forward);
  /// out (on the coarse cells) = the mean of `in` over each coarse cell's fine children.
  static void restrict_mean(const Level& fine, const Level& coarse, const double* in, double* out);
  void vcycle(std::size_t l);
  void precondition(const double* r, double* z);

  std::vector<Level> levels_;
  Eigen::MatrixXd coarsest_matrix_;
  Eigen::LLT<Eigen::MatrixXd> coarsest_factor_;
  bool coarsest_direct_ = true;
  std::vector<double> r_, z_, d_, q_;  ///< conjugate-gradient work arrays
};

}  // namespace grainflow::projection
