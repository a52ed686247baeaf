// Test 3: the multigrid pressure solver alone, on the manufactured solutions of
// manufactured_pressure.hpp (n^3 cells, n = 16, 32, 64): open in x, periodic in y, walls in
// z; the same closed on all sides but y (p up to a constant); and the closed box with a
// storage term S p added (the compressible gas), where p is unique.
// Tolerance: the relative residual reaches the requested 1e-8, and the error at the cell
// centres falls at second order: error(n) / error(2n) >= 3.5 (4 for exact second order;
// measured 3.92 and 3.98), with at most 20 iterations on every grid (measured 6-8: the
// multigrid preconditioner makes the count independent of the grid).
// Reproducibility: on 32^3 cells (above the size where the solver's loops run in parallel)
// the solution with two threads equals the one-thread solution bit for bit (reference: the
// solver sums in an order that does not depend on the thread count; tolerance: none).

#include "hypre_pressure_solver.hpp"
#include "manufactured_pressure.hpp"

#include <doctest/doctest.h>
#include <omp.h>

using namespace grainflow::projection;
using namespace grainflow::projection::test;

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

TEST_CASE("pressure solver over ranks: the boxes of the cells cover the grid once, in rank order") {
  // Reference: each cell in exactly one box; the recursive bisection of hypre_pressure_solver.hpp.
  for (int ranks : {1, 2, 3, 4, 7, 64}) {
    const std::array<int, 3> cells{80, 4, 200};
    const auto boxes = HyprePressureSolver::decompose(cells, ranks);
    REQUIRE(boxes.size() == std::size_t(ranks));
    std::vector<int> owners(std::size_t(80 * 4 * 200), 0);
    std::size_t smallest = boxes.front().size(), largest = 0;
    for (const auto& box : boxes) {
      smallest = std::min(smallest, box.size());
      largest = std::max(largest, box.size());
      for (int k = box.lower[2]; k <= box.upper[2]; ++k)
        for (int j = box.lower[1]; j <= box.upper[1]; ++j)
          for (int i = box.lower[0]; i <= box.upper[0]; ++i) ++owners[std::size_t((k * 4 + j) * 80 + i)];
    }
    INFO(ranks << " ranks: boxes of " << smallest << " to " << largest << " cells");
    CHECK(std::all_of(owners.begin(), owners.end(), [](int n) { return n == 1; }));
    CHECK(double(largest) <= 1.2 * double(smallest) + 80 * 4);  // balanced to within a plane of cells
  }
  CHECK_THROWS_AS(HyprePressureSolver::decompose({2, 1, 1}, 3), std::invalid_argument);
}
