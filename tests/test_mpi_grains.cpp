// The grains on many ranks (issue 35, item 1), run by ctest under mpirun with 2 and 3 ranks
// (and alone, where the distributed path is today's): a case stepped with its particles
// divided among the ranks against the same case stepped on one rank, in the same program.
//
// Reference: the one-rank run. The pair sums of a particle take its neighbours in another
// order where some of them are halo copies (they follow the rank's own particles), so the
// two runs agree to round-off, not bit for bit: after the steps here the positions agree to
// within 1e-9 m (6e-7 of the 1.667 mm spacing) and the velocities to 1e-6 m/s. A halo that
// lacked a neighbour, a ghost of a halo particle not made, or a stale halo record gives
// differences of the order of the particles' displacement in a step (1e-5 m/s and more),
// at the first step.
#define DOCTEST_CONFIG_IMPLEMENT
#include "communicator.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>

using namespace grainflow;

namespace {

/// id, x, y, z, u, v, w, rho_b of each particle, as one row of eight.
constexpr std::size_t kRowWidth = 8;

/// Every rank's particles as rows, ordered by id, on rank 0 (empty elsewhere).
std::vector<double> gather_rows(const SphSolver& solver, ParticleStore::FieldId id, const Communicator& comm) {
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  std::vector<std::vector<double>> send(std::size_t(comm.size()));
  for (std::size_t i = 0; i < store.size(); ++i) {
    send[0].push_back(store.component(id, 0)[i]);
    for (int a = 0; a < 3; ++a) send[0].push_back(store.component(f.position, a)[i]);
    for (int a = 0; a < 3; ++a) send[0].push_back(store.component(f.velocity, a)[i]);
    send[0].push_back(store.component(f.bulk_density, 0)[i]);
  }
  std::vector<std::array<double, kRowWidth>> rows;
  for (const auto& part : comm.exchange(send))
    for (std::size_t k = 0; k < part.size(); k += kRowWidth) {
      std::array<double, kRowWidth> row{};
      std::copy_n(part.begin() + std::ptrdiff_t(k), kRowWidth, row.begin());
      rows.push_back(row);
    }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a[0] < b[0]; });
  std::vector<double> flat;
  for (const auto& row : rows) flat.insert(flat.end(), row.begin(), row.end());
  return flat;
}

/// Numbers the particles 0, 1, ... in a field of the test's own, which travels with them.
ParticleStore::FieldId number_particles(Simulation& simulation) {
  ParticleStore& store = simulation.solver().store();
  const ParticleStore::FieldId id = store.add_field(FieldSpec{"test_particle_id", 1, "1", 0, "the bed's index"});
  for (std::size_t i = 0; i < store.size(); ++i) store.component(id, 0)[i] = double(i);
  return id;
}

struct Comparison {
  std::size_t particles = 0, reference_particles = 0;
  double position_difference_m = 0, velocity_difference_m_per_s = 0, density_difference = 0;
  /// Particles that left the rank they started the steps on (0 on one rank).
  std::size_t migrated = 0;
};

/// The case stepped `steps` times on one rank and on all ranks, the neighbour lists rebuilt
/// (and the particles migrated) every `rebuild_every` steps besides; `prepare` edits the bed
/// first (the same on both).
Comparison compare(const std::vector<std::string>& overrides, const std::filesystem::path& case_file, int steps,
                   int rebuild_every, const std::function<void(SphSolver&)>& prepare = {}) {
  const Communicator comm = Communicator::world();
  const ResolvedCase resolved = resolve_case(read_case(case_file, overrides), test::registry());
  Simulation one_rank(resolved), all_ranks(resolved);
  const ParticleStore::FieldId id_one = number_particles(one_rank), id_all = number_particles(all_ranks);
  if (prepare) {
    prepare(one_rank.solver());
    prepare(all_ranks.solver());
  }
  all_ranks.solver().distribute(comm);
  const auto step = [&](Simulation& simulation, int s) {
    if (s > 0 && s % rebuild_every == 0) simulation.solver().invalidate_neighbours();
    simulation.solver().step();
  };
  for (int s = 0; s < steps; ++s) step(one_rank, s);
  step(all_ranks, 0);  // the first step divides the particles
  std::vector<double> first_ids;
  {
    const ParticleStore& store = all_ranks.solver().store();
    for (std::size_t i = 0; i < store.size(); ++i) first_ids.push_back(store.component(id_all, 0)[i]);
    std::sort(first_ids.begin(), first_ids.end());
  }
  for (int s = 1; s < steps; ++s) step(all_ranks, s);

  Comparison c;
  const ParticleStore& store = all_ranks.solver().store();
  for (std::size_t i = 0; i < store.size(); ++i)
    if (!std::binary_search(first_ids.begin(), first_ids.end(), store.component(id_all, 0)[i])) ++c.migrated;
  c.migrated = comm.sum(c.migrated);
  const std::vector<double> all = gather_rows(all_ranks.solver(), id_all, comm);
  const std::vector<double> one = gather_rows(one_rank.solver(), id_one, Communicator());
  c.particles = all.size() / kRowWidth;
  c.reference_particles = one.size() / kRowWidth;
  if (comm.rank() != 0 || all.size() != one.size()) return c;
  for (std::size_t k = 0; k < all.size(); k += kRowWidth) {
    REQUIRE(all[k] == one[k]);  // the same particle
    double dx = 0, du = 0;
    for (int a = 0; a < 3; ++a) {
      dx = std::max(dx, std::abs(all[k + 1 + a] - one[k + 1 + a]));
      du = std::max(du, std::abs(all[k + 4 + a] - one[k + 4 + a]));
    }
    c.position_difference_m = std::max(c.position_difference_m, dx);
    c.velocity_difference_m_per_s = std::max(c.velocity_difference_m_per_s, du);
    c.density_difference = std::max(c.density_difference, std::abs(all[k + 7] - one[k + 7]) / one[k + 7]);
  }
  return c;
}

void check(const Comparison& c, std::size_t expected_particles) {
  if (Communicator::world().rank() != 0) return;
  MESSAGE("ranks ", Communicator::world().size(), ": largest differences from one rank: position ",
          c.position_difference_m, " m, velocity ", c.velocity_difference_m_per_s, " m/s, bulk density ",
          c.density_difference, " (relative); ", c.migrated, " particles changed rank");
  CHECK(c.particles == expected_particles);
  CHECK(c.reference_particles == expected_particles);
  CHECK(c.position_difference_m < 1e-9);
  CHECK(c.velocity_difference_m_per_s < 1e-6);
  CHECK(c.density_difference < 1e-9);
}

}  // namespace

// cases/column.json's bed (60 x 3 x 50 at 1.667 mm) from its lattice jittered (run.seed 1),
// set moving at 0.3 m/s towards its x_max wall: walls at x and z (the halo's wall ghosts and
// friction), periodic front and rear (the halo's periodic images), the paper's midpoint
// rule; 400 steps, the lists rebuilt every 100, where the particles that crossed a cut
// change rank and must meet the walls' friction on their new rank. (From the perfect lattice
// a build at -O1 parts the two runs by 1e-3 m/s within 100 steps, before any particle changes
// rank: lattice neighbours exactly level with a particle (dx == 0) fall in neither half of
// the half sphere of Appendix A, and the order of the sums decides which stay level.)
TEST_CASE("the column on many ranks steps as on one rank") {
  const auto set_moving = [](SphSolver& solver) {
    double* u = solver.store().component(solver.fields().velocity, 0);
    for (std::size_t i = 0; i < solver.store().size(); ++i) u[i] = 0.3;
  };
  const Comparison c = compare({"run.seed=1"}, test::source_dir() / "cases" / "column.json", 400, 100, set_moving);
  check(c, 9000);
  if (Communicator::world().distributed() && Communicator::world().rank() == 0) CHECK(c.migrated > 0);
}

// The incline of cases/validation/incline_2d.json with the whole layer set moving at 2 m/s
// along its periodic slope (the same start on both runs): particles cross the periodic face,
// are wrapped and change rank; the leapfrog. 300 steps of about 5.5e-6 s: 3.3 mm of travel.
TEST_CASE("the incline crossing its periodic face on many ranks steps as on one rank") {
  const auto set_moving = [](SphSolver& solver) {
    double* u = solver.store().component(solver.fields().velocity, 0);
    for (std::size_t i = 0; i < solver.store().size(); ++i) u[i] = 2.0;
  };
  const Comparison c = compare({"sph.integrator=leapfrog"}, test::source_dir() / "cases" / "validation" / "incline_2d.json",
                               300, 100, set_moving);
  check(c, 512);
  if (Communicator::world().distributed() && Communicator::world().rank() == 0) CHECK(c.migrated > 0);
}

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  doctest::Context context(argc, argv);
  return context.run();
}
