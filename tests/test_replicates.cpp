// Replicates by seed (run.seed, run.perturbation; docs/model.md, "Replicates"): seed 0 is the
// unperturbed state, another seed a bounded perturbation of it that gives the same bits on
// any thread count, and two seeds differ.
#include "bed.hpp"
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>
#include <omp.h>

#include <fstream>
#include <iterator>

using namespace grainflow;

namespace {

constexpr double kSpacing_m = 0.0025;

/// The 2-D hopper at 2.5 mm (1320 particles), not settled, with `overrides`.
ResolvedCase coarse_plane_hopper(std::vector<std::string> overrides) {
  overrides.insert(overrides.begin(), {"bed.spacing_m=0.0025", "bed.counts=[40, 1, 33]", "run.settle.enabled=false",
                                       "output.snapshot_interval_s=0", "output.grid.enabled=false"});
  return resolve_case(read_case(test::source_dir() / "cases" / "hopper_vacuum_2d.json", overrides), test::registry());
}

std::vector<Eigen::Vector3d> positions(Simulation& s) {
  const ParticleView v = s.solver().particle_view();
  std::vector<Eigen::Vector3d> x(v.count);
  for (std::size_t i = 0; i < v.count; ++i) x[i] = v.position(i);
  return x;
}

std::string bytes_of(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

/// final.chk of the case run with `overrides` on `threads` threads into `folder`.
std::string final_state(const std::vector<std::string>& overrides, int threads, const std::filesystem::path& folder) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  Simulation simulation(coarse_plane_hopper(overrides));
  RunOptions options;
  options.output_directory = folder;
  const int code = run(simulation, options);
  omp_set_num_threads(before);
  REQUIRE(code == exit_ok);
  return bytes_of(folder / "final.chk");
}

}  // namespace

TEST_CASE("run.seed: seed 0 builds the lattice itself; another seed moves each point by at most its fraction of the spacing, in the plane") {
  // Reference: bed_lattice (the unperturbed lattice) and the bound of run.perturbation.
  Simulation unperturbed(coarse_plane_hopper({}));
  const ResolvedCase resolved = coarse_plane_hopper({});
  const std::vector<Eigen::Vector3d> lattice =
      bed_lattice(resolved.config["bed"], unperturbed.geometry(), resolved.source).positions;
  CHECK(positions(unperturbed) == lattice);

  Simulation seed3(coarse_plane_hopper({"run.seed=3", "run.perturbation.lattice_jitter_fraction=0.1"}));
  Simulation seed4(coarse_plane_hopper({"run.seed=4", "run.perturbation.lattice_jitter_fraction=0.1"}));
  const auto x3 = positions(seed3), x4 = positions(seed4);
  REQUIRE(x3.size() == lattice.size());
  double largest = 0;
  std::size_t differing = 0;
  for (std::size_t k = 0; k < lattice.size(); ++k) {
    const Eigen::Vector3d offset = x3[k] - lattice[k];
    CHECK(offset[1] == 0);  // in the plane x-z
    largest = std::max(largest, offset.cwiseAbs().maxCoeff());
    differing += x3[k] != x4[k];
  }
  CHECK(largest <= 0.1 * kSpacing_m);
  CHECK(largest > 0.09 * kSpacing_m);  // 2640 uniform draws reach the bound's last tenth
  CHECK(differing == lattice.size());
}

TEST_CASE("run.seed: a seed gives the same bits on one and two threads, another seed other bits, and the velocities at t = 0 stay within the bound") {
  // Reference: the perturbation is keyed by (seed, particle, axis), not by the thread that
  // draws it, and the solver's sums are independent of the thread count (docs/performance.md).
  test::TempDir dir("grainflow-replicates");
  const std::vector<std::string> seed3 = {"run.seed=3", "run.end_time_s=0.002"};
  const std::string one_thread = final_state(seed3, 1, dir.path() / "one");
  CHECK(final_state(seed3, 2, dir.path() / "two") == one_thread);
  CHECK(final_state({"run.seed=4", "run.end_time_s=0.002"}, 1, dir.path() / "other") != one_thread);

  // At t = 0 (end time 0): the velocities are the perturbation alone, within its bound.
  Simulation at_start(coarse_plane_hopper({"run.seed=3", "run.end_time_s=0", "run.perturbation.velocity_m_per_s=0.002"}));
  RunOptions options;
  options.output_directory = dir.path() / "start";
  REQUIRE(run(at_start, options) == exit_ok);
  const ParticleView v = at_start.solver().particle_view();
  double largest = 0;
  for (std::size_t i = 0; i < v.count; ++i) {
    CHECK(v.velocity_m_per_s[1][i] == 0);
    largest = std::max({largest, std::abs(v.velocity_m_per_s[0][i]), std::abs(v.velocity_m_per_s[2][i])});
  }
  CHECK(largest <= 0.002);
  CHECK(largest > 0.0018);
}
