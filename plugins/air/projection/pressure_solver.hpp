#pragma once
// The pressure equation of the projection (model-notes section 3, "pressure equation from
// the divergence of Eq 18"): on a cell-centred grid
//
//   A p = S p - div(K grad p) = b,
//
// with K > 0 given on the faces and S >= 0 at the cells (0 for incompressible air; the
// compressibility Phi / (P0 dt) of the isothermal gas otherwise). With the drag implicit,
// K = dt Phi^2 / (rho Phi + beta dt) varies between free air and the packed bed (by a
// factor of about 20 at dt = 1e-4 s). A face that does not conduct (K = 0) is a solid wall
// or plate; a boundary face that conducts holds p = 0 on it (an open face, ghost value -p of
// the cell inside).
//
// Solved by conjugate gradients preconditioned with one geometric multigrid V-cycle:
// cell-centred coarsening by 2 along every axis whose cell count is even; coarse face
// coefficients are the mean of the fine ones on the coarse face (re-discretisation, which
// keeps the coarse operator's scale right for piecewise-constant transfers, where the
// Galerkin product would be twice too stiff); piecewise-constant prolongation and its
// scaled transpose (the mean of the children) as restriction; red-black Gauss-Seidel,
// pre-smoothing red then black and post-smoothing black then red so that the V-cycle is
// symmetric, as conjugate gradients needs (two sweeps each way; in order, not in parallel,
// where an odd periodic axis couples cells of one colour). Coarsening stops at 512 cells or
// fewer, factorised by dense Cholesky (the 80 x 4 x 200 grid: 4 levels down to 10 x 1 x 25),
// or where no axis has an even count, smoothed then by 40 symmetric sweeps. A region closed
// on all sides (no open face) leaves p defined up to a constant: the right-hand side is made
// compatible (its mean over the region removed) and the mean of p over the region is zero;
// with S > 0 every region is definite. The coarse S is the mean of the fine S below it.

#include "mac_grid.hpp"

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace grainflow::projection {

class PressureSolver {
 public:
  /// `conducting[a]`, on grid.face_lattice(a): 1 where a face lets air through.
  PressureSolver(const CellGrid& grid, const std::array<std::vector<std::uint8_t>, 3>& conducting);

  /// Sets K on the faces (on grid.face_lattice(a); > 0 on conducting faces, ignored on the
  /// others) and S at the cells (empty: S = 0; else > 0 at every cell), and rebuilds the
  /// coarse levels and the coarsest factorisation.
  void set_coefficients(const std::array<std::vector<double>, 3>& K, std::span<const double> storage = {});

  /// out = A p for the current coefficients.
  void apply(std::span<const double> p, std::span<double> out) const;

  struct Result {
    int iterations = 0;
    double relative_residual = 0;  ///< max |b - A p| / max |b|, b made compatible
    bool converged = false;
  };
  /// Solves A p = b starting from the p given, until max |b - A p| <= tolerance max |b|:
  /// in the projection, until no cell keeps more than that fraction of the largest
  /// divergence the projection removes.
  Result solve(std::span<const double> b, std::span<double> p, double tolerance, int max_iterations);

  /// One line for the log: the levels of the hierarchy.
  std::string describe() const;

 private:
  struct Level {
    CellGrid grid;
    Lattice cells;
    std::array<Lattice, 3> faces;
    std::array<bool, 3> coarsened{};  ///< halved along this axis from the finer level
    std::array<std::vector<std::uint8_t>, 3> conducting;
    std::array<std::vector<double>, 3> face_weight;  ///< K / h_a^2 on the faces
    // The operator in stencil form: (A p)_c = diagonal_c p_c - sum_a (lower_a p_lower + upper_a p_upper).
    std::array<std::vector<double>, 3> lower, upper;  ///< 0 where there is no neighbour cell
    std::array<std::vector<std::ptrdiff_t>, 3> lower_offset, upper_offset;  ///< per coordinate along the axis
    std::vector<double> storage;  ///< S at the cells; empty for S = 0
    std::vector<double> diagonal, inverse_diagonal;
    std::vector<int> floating;  ///< per cell: its closed region (no open face), or -1
    std::vector<double> floating_cells;  ///< cells in each closed region
    bool colours_independent = true;  ///< red-black colouring valid (no odd periodic axis)
    std::vector<double> x, b, r;      ///< V-cycle work arrays
  };

  static void build_structure(Level& level);
  static void build_stencil(Level& level);
  static void label_floating(Level& level);
  Level coarsen(const Level& fine) const;
  void restrict_weights(const Level& fine, Level& coarse) const;
  void factorise_coarsest();

  static void apply(const Level& level, const double* p, double* out);
  static void residual(const Level& level, const double* x, const double* b, double* r);
  static void smooth(Level& level, bool forward);
  /// Removes the mean over each closed region (none where S > 0).
  static void remove_floating_mean(const Level& level, double* v);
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
