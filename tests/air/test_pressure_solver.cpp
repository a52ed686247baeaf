// Test 3: the pressure solver alone, on a manufactured solution of the variable-coefficient
// equation -div(K grad p) = f in the unit cube (n^3 cells, n = 16, 32, 64), with
//   K = (1 + 10 x^2) (1.5 + sin 2 pi y) (1 + z)          (a contrast of about 100),
//   open faces x = 0, 1 (p = 0), periodic in y, walls z = 0, 1 (no flux):
//   p = sin(pi x) cos(2 pi y) cos(pi z);
// and the same closed on all sides but y (walls x = 0, 1 as well): p = cos(pi x) cos(2 pi y)
// cos(pi z), defined up to a constant (the solver returns the zero-mean one, as is the exact
// solution's mean over the cell centres); and the closed box with a storage term S p added
// (the compressible gas), where p is unique. f follows from p, K and S analytically.
// Tolerance: the relative residual reaches the requested 1e-8, and the error at the cell
// centres falls at second order: error(n) / error(2n) >= 3.5 (4 for exact second order;
// measured 3.92 and 3.98), with at most 20 iterations on every grid (measured 6-8: the
// multigrid preconditioner makes the count independent of the grid).
// Reproducibility: on 32^3 cells (above the size where the solver's loops run in parallel)
// the solution with two threads equals the one-thread solution bit for bit (reference: the
// solver sums in an order that does not depend on the thread count; tolerance: none).

#include "mac_grid.hpp"
#include "pressure_solver.hpp"

#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <functional>
#include <numbers>

using namespace grainflow::projection;

namespace {

constexpr double pi = std::numbers::pi;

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

Solved solve(const Manufactured& m, int n) {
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
  PressureSolver solver(grid, conducting);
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

void check_convergence(const Manufactured& m, const char* name) {
  double previous = 0;
  for (int n : {16, 32, 64}) {
    const Solved s = solve(m, n);
    MESSAGE(std::string(name) << ", " << n << "^3 cells: " << s.iterations << " iterations, relative residual "
            << s.relative_residual << ", max error " << s.max_error
            << (previous > 0 ? ", ratio " + std::to_string(previous / s.max_error) : std::string()));
    CHECK(s.relative_residual <= 1e-8);
    CHECK(s.iterations <= 20);
    if (previous > 0) CHECK(previous / s.max_error >= 3.5);
    previous = s.max_error;
  }
}

}  // namespace

TEST_CASE("pressure solver: manufactured variable-coefficient solution, open, periodic and wall faces") {
  check_convergence(Manufactured{true}, "open x, periodic y, walls z");
}

TEST_CASE("pressure solver: manufactured solution in a closed box (p up to a constant)") {
  check_convergence(Manufactured{false}, "walls x and z, periodic y");
}

TEST_CASE("pressure solver: with the storage term S p of the compressible gas, closed box, p unique") {
  // S from 10 to 20 (weak against K / h^2, 4e3 and more on the 64^3 grid) and from 1e4 to
  // 2e4 (the packed bed at 10 Pa, where S dominates); the closed box then has a unique p,
  // not one up to a constant.
  check_convergence(Manufactured{false, 10}, "closed box, S = 10 (1 + x)");
  check_convergence(Manufactured{false, 1e4}, "closed box, S = 1e4 (1 + x)");
}

TEST_CASE("pressure solver: the same solution bit for bit with one and two threads") {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Solved one = solve(Manufactured{true}, 32);
  omp_set_num_threads(2);
  const Solved two = solve(Manufactured{true}, 32);
  omp_set_num_threads(threads);
  MESSAGE(one.iterations << " and " << two.iterations << " iterations, relative residuals " << one.relative_residual
          << " and " << two.relative_residual);
  CHECK(one.iterations == two.iterations);
  CHECK(one.p == two.p);
}
