// The bed's sample for `check` (Simulation's bed_particles_at_most): the first particles of
// the whole bed, the whole bed counted, and a first step that the sample gives as the whole
// bed does (issue 18, class 4: `check` computes sizes instead of allocating them); a rank's
// share of the lattice (issue 35), the slice of the whole one.
#include "bed.hpp"
#include "geometry_builder.hpp"
#include "replicate.hpp"
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

using namespace grainflow;

namespace {

/// cases/hopper_wedge.json at its own resolution (7206 particles, filled from a seed point).
ResolvedCase wedge_hopper() {
  return resolve_case(read_case(test::source_dir() / "cases" / "hopper_wedge.json", {}), test::registry());
}

}  // namespace

TEST_CASE("bed: a sample holds the whole bed's first particles and counts all of them, and gives the first step the whole bed gives") {
  // Reference: the lattice at rest is the same state in the sample and in the bed, so the
  // sample's particles equal the bed's first ones bit for bit, and the first step (each
  // particle's wave speed and its acceleration, gravity at rest) differs only where the
  // sample's cut edge changes a particle's neighbours: within 1 % (measured: equal, 1.956e-6 s).
  const ResolvedCase resolved = wedge_hopper();
  Simulation whole(resolved);
  Simulation sample(resolved, 500);
  REQUIRE(whole.solver().store().size() == 7206);
  CHECK(whole.bed_particle_count() == 7206);
  CHECK(sample.bed_particle_count() == 7206);
  REQUIRE(sample.solver().store().size() == 500);
  const ParticleView w = whole.solver().particle_view(), s = sample.solver().particle_view();
  std::size_t differing = 0;
  for (std::size_t i = 0; i < s.count; ++i) differing += s.position(i) != w.position(i);
  CHECK(differing == 0);
  const double dt_whole = whole.solver().startable_time_step().first;
  const double dt_sample = sample.solver().startable_time_step().first;
  MESSAGE("first step: whole bed ", dt_whole, " s, sample of 500 ", dt_sample, " s");
  CHECK(dt_sample == doctest::Approx(dt_whole).epsilon(0.01).scale(0));

  Simulation larger_than_bed(resolved, 100000);
  CHECK(larger_than_bed.solver().store().size() == 7206);
}

TEST_CASE("bed: a share of the lattice is the slice of the whole one, filled from a seed or not, jittered alike") {
  // Reference: the whole lattice, listed and jittered at once (what every rank did before it
  // listed only its share); the share's positions equal its slice bit for bit.
  const auto check_shares = [](const ResolvedCase& resolved) {
    const nlohmann::json& c = resolved.config;
    const Geometry geometry = build_geometry(c["geometry"], c["dimensions"].get<int>(), resolved.source);
    BedLattice whole = bed_lattice(c["bed"], geometry, resolved.source);
    jitter_lattice(whole.positions, 3, 1e-4, geometry.dimensions);
    const std::size_t n = whole.particle_count;
    REQUIRE(whole.positions.size() == n);
    const auto share_of = [&](std::size_t first, std::size_t count) {
      return bed_lattice(c["bed"], geometry, resolved.source, [&](std::size_t particles) {
        CHECK(particles == n);  // chosen once the bed is counted
        return BedShare{first, count};
      });
    };
    CHECK(share_of(0, 0).positions.empty());
    for (const auto& [first, count] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 7}, {n / 3, n / 3}, {n - 5, 100}}) {
      BedLattice share = share_of(first, count);
      jitter_lattice(share.positions, 3, 1e-4, geometry.dimensions, share.first_particle);
      CHECK(share.particle_count == n);
      CHECK(share.first_particle == first);
      REQUIRE(share.positions.size() == std::min(count, n - first));
      for (std::size_t k = 0; k < share.positions.size(); ++k) CHECK(share.positions[k] == whole.positions[first + k]);
    }
  };
  check_shares(wedge_hopper());  // filled from a seed point
  check_shares(resolve_case(read_case(test::source_dir() / "cases" / "column.json", {}), test::registry()));
}
