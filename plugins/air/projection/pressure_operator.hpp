#pragma once
// The pressure equation of the projection (model-notes section 3, "pressure equation from
// the divergence of Eq 18"), as a 7-point operator on a cell-centred grid:
//
//   A p = S p - div(K grad p) = b,
//
// with K > 0 given on the faces and S >= 0 at the cells (0 for incompressible air; the
// compressibility Phi / (P0 dt) of the isothermal gas otherwise). With the drag implicit,
// K = dt Phi^2 / (rho Phi + beta dt) varies between free air and the packed bed (by a
// factor of about 20 at dt = 1e-4 s). A face that does not conduct (K = 0) is a solid wall
// or plate; a boundary face that conducts holds p = 0 on it (an open face, ghost value -p of
// the cell inside). A region closed on all sides (no open face) leaves p defined up to a
// constant where S = 0: its right-hand side must then have zero mean over the region, and
// the solvers return the p of zero mean there.
//
// This header holds the operator and its stencil, which both solvers of the equation build
// from (multigrid_pressure_solver.hpp on one rank's whole grid, hypre_pressure_solver.hpp
// over ranks), and the interface they share.

#include "mac_grid.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace grainflow::projection {

/// The operator's stencil on one grid: (A p)_c = diagonal_c p_c - sum_a (lower_a p_lower +
/// upper_a p_upper).
struct PressureOperator {
  CellGrid grid;
  Lattice cells;
  std::array<Lattice, 3> faces;
  std::array<std::vector<std::uint8_t>, 3> conducting;  ///< 1 where a face lets air through
  std::array<std::vector<double>, 3> face_weight;        ///< K / h_a^2 on the faces
  std::array<std::vector<double>, 3> lower, upper;       ///< 0 where there is no neighbour cell
  std::array<std::vector<std::ptrdiff_t>, 3> lower_offset, upper_offset;  ///< per coordinate along the axis
  std::vector<double> storage;  ///< S at the cells; empty for S = 0
  std::vector<double> diagonal, inverse_diagonal;
  std::vector<int> floating;            ///< per cell: its closed region (no open face), or -1
  std::vector<double> floating_cells;   ///< cells in each closed region

  /// Sizes the arrays for `grid` and its neighbour offsets; `conducting` on grid.face_lattice(a).
  PressureOperator(const CellGrid& grid, const std::array<std::vector<std::uint8_t>, 3>& conducting);
  PressureOperator() = default;

  /// Sizes the arrays and the neighbour offsets for `grid` (conducting set apart).
  void build_structure();
  /// The closed regions: cells joined by conducting faces that reach no open face.
  void label_floating();
  /// K / h^2 on the conducting faces (K on grid.face_lattice(a)) and S (empty: S = 0),
  /// then the stencil. Throws std::invalid_argument where the sizes do not fit the grid.
  void set_coefficients(const std::array<std::vector<double>, 3>& K, std::span<const double> storage);
  /// The stencil from face_weight, conducting and storage.
  void build_stencil();
  /// out = A p.
  void apply(const double* p, double* out) const;
  /// (A p) at the cell x alone.
  double apply_at(const double* p, const std::array<int, 3>& x) const;
  /// Removes the mean over each closed region (none where S > 0).
  void remove_floating_mean(double* v) const;
  /// b made compatible (its mean over each closed region removed), after checking that b
  /// and p hold a value a cell (std::invalid_argument otherwise).
  std::vector<double> compatible_right_hand_side(std::span<const double> b, std::span<const double> p) const;
  /// An axis contributes to the operator unless it is periodic with a single cell (the
  /// cell is its own neighbour there and the difference vanishes).
  bool active_axis(int a) const { return !(grid.periodic[a] && grid.cells[a] == 1); }
};

/// A solver of A p = b (pressure_operator.hpp) whose coefficients change every step.
class PressureEquationSolver {
 public:
  virtual ~PressureEquationSolver() = default;

  /// Sets K on the faces (on grid.face_lattice(a); > 0 on conducting faces, ignored on the
  /// others) and S at the cells (empty: S = 0; else > 0 at every cell).
  virtual void set_coefficients(const std::array<std::vector<double>, 3>& K, std::span<const double> storage = {}) = 0;

  struct Result {
    int iterations = 0;
    double relative_residual = 0;  ///< max |b - A p| / max |b|, b made compatible
    bool converged = false;
  };
  /// Solves A p = b starting from the p given (the whole grid's, on every rank), until
  /// max |b - A p| <= tolerance max |b|: in the projection, until no cell keeps more than
  /// that fraction of the largest divergence the projection removes. On many ranks every
  /// rank passes the same b and receives the same p.
  virtual Result solve(std::span<const double> b, std::span<double> p, double tolerance, int max_iterations) = 0;

  /// The solution of a zero right-hand side: p = 0, converged without iterations.
  static Result zero_solution(std::span<double> p);

  /// One line for the log: the method and its hierarchy.
  virtual std::string describe() const = 0;
};

/// max |v|, in parallel over threads for long vectors.
double largest_magnitude(std::span<const double> v);

}  // namespace grainflow::projection
