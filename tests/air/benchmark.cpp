// Cost of one air step on the paper's grid, 80 x 4 x 200 cells of 1.25 mm with the hopper
// bottom, in two flows:
//   source: air at first at rest, set moving by a prescribed dPhi/dt (grains arriving in
//           the bin, leaving the hopper) with a packed bed in the hopper (Phi 0.4,
//           beta 3e4 kg/(m3 s)), open top;
//   cavity: the top a wall moving at 1 m/s along x (a lid-driven cavity), no grains;
// and the source flow with the implicit viscous step (at 1 atm), and at 10 Pa with the
// compressible gas and the implicit viscous step (as cases/hopper_10pa.json).
// Steps of max_time_step_s(). Usage: grainflow_air_benchmark [steps per flow, default 200]
// [pressure solver: multigrid (default) or hypre]; OMP_NUM_THREADS=1 for one core. Under
// mpirun every rank advances the same air, and "hypre" divides the pressure equation's
// cells among them (issue 35, item 2); rank 0 prints.

#include "air_test_support.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace grainflow;
using nlohmann::json;

namespace {

void run(const char* name, json parameters, bool source, int steps, const std::string& pressure_solver,
         const Communicator& ranks) {
  parameters["air"]["pressure_solver"] = pressure_solver;
  auto air = air_test::make_solver(parameters.at("air"), parameters.at("geometry"), ranks);
  const AirGrid grid = air->grid();
  air_test::Grains grains(grid);
  if (source) air_test::hopper_like_load(grid, grains);
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  long iterations = 0;
  double worst_divergence = 0, t = 0;
  for (int s = 0; s < steps; ++s) {
    const double dt = air->max_time_step_s();
    air->advance(dt, grains.coupling());
    t += dt;
    iterations += air->last_step().pressure_iterations;
    worst_divergence = std::max(worst_divergence, air->last_step().max_divergence_error_per_s);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu_seconds = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  double fastest = 0;
  for (const auto& u : air->velocity_m_per_s())
    for (double v : u) fastest = std::max(fastest, std::abs(v));
  if (ranks.rank() != 0) return;
  std::printf("%-15s %d steps to t = %.4g s: %.2f ms per step (wall), %.2f ms of processor time per step (all "
              "threads), %.2f pressure iterations per step (2 solves), max |div(Phi u) + dPhi/dt| %.3g 1/s, "
              "max |u| %.3g m/s\n",
              name, steps, t, 1e3 * seconds / steps, 1e3 * cpu_seconds / steps, double(iterations) / steps,
              worst_divergence, fastest);
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  const Communicator ranks = Communicator::world();
  const int steps = argc > 1 ? std::atoi(argv[1]) : 200;
  const std::string solver = argc > 2 ? argv[2] : "multigrid";
  if (ranks.rank() == 0) std::printf("pressure solver %s on %d rank(s)\n", solver.c_str(), ranks.size());
  run("source", {{"air", json::object()}, {"geometry", air_test::hopper()}}, true, steps, solver, ranks);
  run("source-implicit", {{"air", {{"viscous_diffusion", "implicit"}}}, {"geometry", air_test::hopper()}}, true, steps,
      solver, ranks);
  run("source-10Pa",
      {{"air", {{"pressure_Pa", 10}, {"compressible", true}, {"viscous_diffusion", "implicit"}}},
       {"geometry", air_test::hopper()}},
      true, steps, solver, ranks);
  run("cavity",
      {{"air", {{"patches", {{"z_max", {{"wall_velocity_m_per_s", {1.0, 0.0, 0.0}}}}}}}},
       {"geometry", air_test::box({0, 0, 0}, {0.1, 0.005, 0.25}, {{"z_max", "wall"}})}},
      false, steps, solver, ranks);
  return 0;
}
