#pragma once
// The manufactured solution of the pressure equation that the pressure solvers' tests share
// (test_pressure_solver.cpp: the multigrid; test_mpi_pressure.cpp: hypre over ranks):
// -div(K grad p) + S p = f in the unit cube, with
//   K = (1 + 10 x^2) (1.5 + sin 2 pi y) (1 + z)          (a contrast of about 100),
//   open faces x = 0, 1 (p = 0), periodic in y, walls z = 0, 1 (no flux):
//   p = sin(pi x) cos(2 pi y) cos(pi z);
// or closed on all sides but y (walls x = 0, 1 as well): p = cos(pi x) cos(2 pi y) cos(pi z),
// defined up to a constant where S = 0 (the solvers return the zero-mean one, as is the
// exact solution's mean over the cell centres). f follows from p, K and S analytically.

#include "multigrid_pressure_solver.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace grainflow::projection::test {

inline constexpr double pi = std::numbers::pi;

/// S p - div(K grad p) = f with p, K and S below and f from them.
struct Manufactured {
  bool open_x = true;
  double storage = 0;  ///< S = storage (1 + x) in S p - div(K grad p) = f
  double S(double x) const { return storage * (1 + x); }
  double X(double x) const { return open_x ? std::sin(pi * x) : std::cos(pi * x); }
  double dX(double x) const { return open_x ? pi * std::cos(pi * x) : -pi * std::sin(pi * x); }
  double d2X(double x) const { return -pi * pi * X(x); }
  static double Y(double y) { return std::cos(2 * pi * y); }
  static double dY(double y) { return -2 * pi * std::sin(2 * pi * y); }
  static double d2Y(double y) { return -4 * pi * pi * Y(y); }
  static double Z(double z) { return std::cos(pi * z); }
  static double dZ(double z) { return -pi * std::sin(pi * z); }
  static double d2Z(double z) { return -pi * pi * Z(z); }
  static double A(double x) { return 1 + 10 * x * x; }
  static double dA(double x) { return 20 * x; }
  static double B(double y) { return 1.5 + std::sin(2 * pi * y); }
  static double dB(double y) { return 2 * pi * std::cos(2 * pi * y); }
  static double C(double z) { return 1 + z; }
  static double dC(double) { return 1; }

  double K(double x, double y, double z) const { return A(x) * B(y) * C(z); }
  double p(double x, double y, double z) const { return X(x) * Y(y) * Z(z); }
  /// f = S p - div(K grad p) for K = A B C and p = X Y Z.
  double f(double x, double y, double z) const {
    const double dx = (dA(x) * dX(x) + A(x) * d2X(x)) * B(y) * C(z) * Y(y) * Z(z);
    const double dy = (dB(y) * dY(y) + B(y) * d2Y(y)) * A(x) * C(z) * X(x) * Z(z);
    const double dz = (dC(z) * dZ(z) + C(z) * d2Z(z)) * A(x) * B(y) * X(x) * Y(y);
    return S(x) * p(x, y, z) - (dx + dy + dz);
  }
};

struct Solved {
  double max_error = 0;
  double relative_residual = 0;
  int iterations = 0;
  std::vector<double> p;  ///< the solution at the cell centres
};

/// Builds a solver of the pressure equation for a grid and its conducting faces.
using MakeSolver = std::function<std::unique_ptr<PressureEquationSolver>(
    const CellGrid&, const std::array<std::vector<std::uint8_t>, 3>&)>;

inline std::unique_ptr<PressureEquationSolver> make_multigrid(const CellGrid& grid,
                                                              const std::array<std::vector<std::uint8_t>, 3>& conducting) {
  return std::make_unique<MultigridPressureSolver>(grid, conducting);
}

/// The manufactured problem on n^3 cells, solved to a relative residual of 1e-8.
inline Solved solve(const Manufactured& m, int n, const MakeSolver& make = make_multigrid) {
  CellGrid grid;
  grid.cells = {n, n, n};
  grid.spacing_m = {1.0 / n, 1.0 / n, 1.0 / n};
  grid.periodic = {false, true, false};
  std::array<std::vector<std::uint8_t>, 3> conducting;
  std::array<std::vector<double>, 3> K;
  for (int a = 0; a < 3; ++a) {
    const Lattice faces = grid.face_lattice(a);
    conducting[a].assign(faces.size(), 1);
    K[a].assign(faces.size(), 0.0);
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const auto x = faces.point(f);
      std::array<double, 3> at{(x[0] + 0.5) / n, (x[1] + 0.5) / n, (x[2] + 0.5) / n};
      at[std::size_t(a)] = double(x[a]) / n;
      K[a][f] = m.K(at[0], at[1], at[2]);
      const bool boundary = a != 1 && (x[a] == 0 || x[a] == n);
      if (boundary && (a == 2 || !m.open_x)) conducting[a][f] = 0;  // walls
    }
  }
  const auto solver_owner = make(grid, conducting);
  PressureEquationSolver& solver = *solver_owner;
  const Lattice cells = grid.cell_lattice();
  std::vector<double> storage;
  if (m.storage > 0)
    for (std::size_t c = 0; c < cells.size(); ++c) storage.push_back(m.S((cells.point(c)[0] + 0.5) / n));
  solver.set_coefficients(K, storage);
  std::vector<double> b(cells.size()), p(cells.size(), 0.0);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const auto x = cells.point(c);
    b[c] = m.f((x[0] + 0.5) / n, (x[1] + 0.5) / n, (x[2] + 0.5) / n);
  }
  const auto result = solver.solve(b, p, 1e-8, 100);
  Solved s;
  s.relative_residual = result.relative_residual;
  s.iterations = result.iterations;
  s.p = p;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const auto x = cells.point(c);
    s.max_error = std::max(s.max_error, std::abs(p[c] - m.p((x[0] + 0.5) / n, (x[1] + 0.5) / n, (x[2] + 0.5) / n)));
  }
  return s;
}

/// On 16^3, 32^3 and 64^3 cells: the residual reached, at most `max_iterations`, and the
/// error falling at second order.
inline void check_convergence(const Manufactured& m, const char* name, const MakeSolver& make = make_multigrid,
                              int max_iterations = 20) {
  double previous = 0;
  for (int n : {16, 32, 64}) {
    const Solved s = solve(m, n, make);
    MESSAGE(std::string(name) << ", " << n << "^3 cells: " << s.iterations << " iterations, relative residual "
            << s.relative_residual << ", max error " << s.max_error
            << (previous > 0 ? ", ratio " + std::to_string(previous / s.max_error) : std::string()));
    CHECK(s.relative_residual <= 1e-8);
    CHECK(s.iterations <= max_iterations);
    if (previous > 0) CHECK(previous / s.max_error >= 3.5);
    previous = s.max_error;
  }
}

}  // namespace grainflow::projection::test
