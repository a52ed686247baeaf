// The pressure equation over ranks (issue 35, item 2): hypre's PFMG-preconditioned
// conjugate gradients with the cells divided among the ranks (hypre_pressure_solver.hpp),
// run by ctest under mpirun on 1, 2 and 3 ranks, against the multigrid solver on the whole
// grid in the same program.
//
// References and tolerances:
// - the manufactured solutions of manufactured_pressure.hpp (open, closed up to a constant,
//   closed with the storage term): the max-norm relative residual reaches the requested 1e-8
//   and the error at the cell centres falls at second order, error(n) / error(2n) >= 3.5, as
//   the multigrid solver's test asks;
// - against the multigrid solver on the 32^3 problems: both solve to a relative residual of
//   1e-8, so their solutions differ by the algebraic error alone: within 1e-8 of max |p|
//   (measured 0.8-1.2e-10 on 1-3 ranks; the discretisation error there is 2.4e-3);
// - the air solver on the paper's grid (80 x 4 x 200 cells with the hopper bottom, the
//   hopper-like load of the benchmark), 10 steps with either pressure solver: every cell
//   velocity and every pressure within 1e-7 of the largest (each projection leaves at most
//   1e-8 of the divergence it removes; measured 8e-10 and 1.7e-10).
#define DOCTEST_CONFIG_IMPLEMENT
#include "air_test_support.hpp"
#include "communicator.hpp"
#include "hypre_pressure_solver.hpp"
#include "manufactured_pressure.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using namespace grainflow;
using namespace grainflow::projection;
using namespace grainflow::projection::test;
using nlohmann::json;

namespace {

std::unique_ptr<PressureEquationSolver> make_hypre(const CellGrid& grid,
                                                   const std::array<std::vector<std::uint8_t>, 3>& conducting) {
  return std::make_unique<HyprePressureSolver>(grid, conducting, Communicator::world().mpi_handle());
}

/// Iterations hypre may take on the manufactured problems (measured 13-24, the multigrid
/// solver 6-8: the 2-norm stop of hypre_pressure_solver.hpp asks more than the max-norm
/// criterion, and PFMG's V-cycle with one Jacobi sweep does less than the multigrid's).
constexpr int kHypreIterations = 40;

double largest(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace

TEST_CASE("hypre over the ranks: the manufactured solutions at second order") {
  check_convergence(Manufactured{true}, "hypre, open x, periodic y, walls z", make_hypre, kHypreIterations);
  check_convergence(Manufactured{false}, "hypre, walls x and z, periodic y (p up to a constant)", make_hypre,
                    kHypreIterations);
  check_convergence(Manufactured{false, 1e4}, "hypre, closed box, S = 1e4 (1 + x)", make_hypre, kHypreIterations);
}

TEST_CASE("hypre over the ranks against the multigrid on the whole grid") {
  for (const Manufactured& m : {Manufactured{true}, Manufactured{false}, Manufactured{false, 10}}) {
    const Solved hypre = solve(m, 32, make_hypre), multigrid = solve(m, 32);
    const double difference = largest_difference(hypre.p, multigrid.p) / largest(multigrid.p);
    MESSAGE("open " << m.open_x << ", S " << m.storage << ": " << hypre.iterations << " and " << multigrid.iterations
                    << " iterations, solutions " << difference << " of max |p| apart");
    CHECK(difference <= 1e-8);
  }
}

TEST_CASE("the air on the paper's grid with hypre's pressure against the multigrid's") {
  const auto run = [](const char* solver) {
    auto air = air_test::make_solver({{"pressure_solver", solver}}, air_test::hopper(), Communicator::world());
    air_test::Grains grains(air->grid());
    air_test::hopper_like_load(air->grid(), grains);
    for (int s = 0; s < 10; ++s) air->advance(air->max_time_step_s(), grains.coupling());
    std::vector<double> u;
    for (const auto& component : air->velocity_m_per_s()) u.insert(u.end(), component.begin(), component.end());
    return std::pair{u, std::vector<double>(air->pressure_Pa().begin(), air->pressure_Pa().end())};
  };
  const auto [u_hypre, p_hypre] = run("hypre");
  const auto [u_multigrid, p_multigrid] = run("multigrid");
  const double du = largest_difference(u_hypre, u_multigrid) / largest(u_multigrid);
  const double dp = largest_difference(p_hypre, p_multigrid) / largest(p_multigrid);
  MESSAGE("after 10 steps: velocities " << du << ", pressures " << dp << " of their largest apart; largest "
                                        << largest(u_multigrid) << " m/s, " << largest(p_multigrid) << " Pa");
  CHECK(du <= 1e-7);
  CHECK(dp <= 1e-7);
}

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  doctest::Context context(argc, argv);
  return context.run();
}
