// The particle store's two layouts: one array per component, and fields interleaved in one
// row per particle. Both must give the same values through column(), keep the initial
// values of new particles, and move every value with its particle when sorted.
#include "particle_store.hpp"

#include <doctest/doctest.h>

#include <numeric>
#include <random>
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

TEST_CASE("permuting in place moves every row of every buffer as a copy would") {
  // Reference: new particle k is old particle order[k]; a random order with several cycles
  // and fixed points, on a contiguous field and on interleaved rows.
  ParticleStore store;
  const auto separate = store.add_field(spec("a", 2, 0));
  const auto rows = store.add_interleaved_fields({spec("b", 3, 0), spec("c", 1, 0)});
  const std::size_t n = 1000;
  store.resize(n);
  const auto value = [](std::size_t particle, int field, int c) { return 10.0 * double(particle) + 3.0 * field + c; };
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 2; ++c) store.component(separate, c)[i] = value(i, 0, c);
    for (int c = 0; c < 3; ++c) store.column(rows[0], c)[i] = value(i, 1, c);
    store.column(rows[1], 0)[i] = value(i, 2, 0);
  }
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937 rng(11);
  for (std::size_t k = 0; k < n; k += 7) std::swap(order[k], order[rng() % n]);  // leaves fixed points
  store.permute(order);
  for (std::size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 2; ++c) REQUIRE(store.component(separate, c)[k] == value(order[k], 0, c));
    for (int c = 0; c < 3; ++c) REQUIRE(store.column(rows[0], c)[k] == value(order[k], 1, c));
    REQUIRE(store.column(rows[1], 0)[k] == value(order[k], 2, 0));
  }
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

// Particles moving between ranks (issue 35): a particle's row holds every field's values,
// and rows appended to a store with the same fields, or a selection, keep them exactly.
TEST_CASE("particles packed as rows, appended elsewhere and selected keep every field's values") {
  const auto make = [] {
    ParticleStore store;
    store.add_field(spec("a", 2, 0));
    store.add_interleaved_fields({spec("b", 3, 0), spec("c", 1, 0)});
    return store;
  };
  ParticleStore from = make(), to = make();
  const std::size_t n = 50;
  from.resize(n);
  to.resize(3);
  const auto value = [](std::size_t particle, int field, int c) { return 10.0 * double(particle) + 3.0 * field + c; };
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 2; ++c) from.component(0, c)[i] = value(i, 0, c);
    for (int c = 0; c < 3; ++c) from.column(1, c)[i] = value(i, 1, c);
    from.column(2, 0)[i] = value(i, 2, 0);
  }
  CHECK(from.row_width() == 6);
  const std::vector<std::uint32_t> moving{40, 2, 17};
  std::vector<double> rows;
  from.pack_rows(moving, rows);
  REQUIRE(rows.size() == 18);
  to.append_rows(rows);
  REQUIRE(to.size() == 6);
  for (std::size_t k = 0; k < moving.size(); ++k) {
    for (int c = 0; c < 2; ++c) CHECK(to.component(0, c)[3 + k] == value(moving[k], 0, c));
    for (int c = 0; c < 3; ++c) CHECK(to.column(1, c)[3 + k] == value(moving[k], 1, c));
    CHECK(to.column(2, 0)[3 + k] == value(moving[k], 2, 0));
  }
  from.select(moving);
  REQUIRE(from.size() == 3);
  for (std::size_t k = 0; k < moving.size(); ++k) CHECK(from.column(1, 2)[k] == value(moving[k], 1, 2));
  CHECK_THROWS_AS(to.append_rows(std::vector<double>(5, 0.0)), std::logic_error);
  // A store of the same fields and no particles takes the same rows (rank 0's gather).
  ParticleStore empty = from.same_fields();
  CHECK(empty.size() == 0);
  CHECK(empty.field_count() == from.field_count());
  empty.append_rows(rows);
  REQUIRE(empty.size() == 3);
  CHECK(empty.column(2, 0)[1] == value(moving[1], 2, 0));
}
