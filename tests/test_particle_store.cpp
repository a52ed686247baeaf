// The particle store's two layouts: one array per component, and fields interleaved in one
// row per particle. Both must give the same values through column(), keep the initial
// values of new particles, and move every value with its particle when sorted.
#include "particle_store.hpp"

#include <doctest/doctest.h>

#include <stdexcept>
#include <vector>

using namespace grainflow;

namespace {

FieldSpec spec(const char* name, int components, double initial) { return FieldSpec{name, components, "1", initial, ""}; }

}  // namespace

TEST_CASE("interleaved and separate fields hold, grow and sort alike") {
  ParticleStore store;
  const auto separate = store.add_field(spec("separate", 2, -1.0));
  const auto rows = store.add_interleaved_fields({spec("matrix", 3, 7.0), spec("scalar", 1, 5.0)});
  REQUIRE(rows.size() == 2);
  store.resize(4);

  // Particle i's row: matrix (3 values), then scalar.
  const ParticleStore::Column row = store.rows(rows[0]);
  CHECK(row.stride == 4);
  CHECK(store.rows(rows[1]).data == row.data + 3);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(store.column(separate, 1)[i] == -1.0);
    CHECK(row.row(i)[2] == 7.0);
    CHECK(store.column(rows[1], 0)[i] == 5.0);
    for (int c = 0; c < 2; ++c) store.component(separate, c)[i] = 10.0 * double(i) + c;
    for (int c = 0; c < 3; ++c) store.column(rows[0], c)[i] = 100.0 * double(i) + c;
    store.column(rows[1], 0)[i] = 1000.0 * double(i);
  }

  const std::vector<std::uint32_t> order = {2, 0, 3, 1};  // new particle k is old order[k]
  store.permute(order);
  for (std::size_t k = 0; k < 4; ++k) {
    const double i = double(order[k]);
    CHECK(store.component(separate, 1)[k] == 10.0 * i + 1);
    CHECK(store.rows(rows[0]).row(k)[1] == 100.0 * i + 1);
    CHECK(store.column(rows[1], 0)[k] == 1000.0 * i);
  }

  store.resize(6);  // new particles take the initial values; the old keep theirs
  CHECK(store.rows(rows[0]).row(5)[0] == 7.0);
  CHECK(store.column(rows[1], 0)[4] == 5.0);
  CHECK(store.column(rows[1], 0)[3] == 1000.0);
}

TEST_CASE("the store refuses a contiguous view of interleaved fields and names used twice") {
  ParticleStore store;
  const auto separate = store.add_field(spec("a", 1, 0));
  const auto rows = store.add_interleaved_fields({spec("b", 1, 0)});
  CHECK_THROWS_AS(store.component(rows[0], 0), std::logic_error);
  CHECK_THROWS_AS(store.rows(separate), std::logic_error);
  CHECK_THROWS_AS(store.add_field(spec("b", 1, 0)), std::invalid_argument);
  CHECK_THROWS_AS(store.add_interleaved_fields({spec("c", 1, 0), spec("c", 2, 0)}), std::invalid_argument);
}
