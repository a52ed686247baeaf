// Cell-grid neighbour search against brute force on random particles.
#include "neighbour_list.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

using namespace grainflow;

TEST_CASE("neighbour lists equal brute force on random particles with random radii") {
  // Reference: the O(n^2) search over all pairs; the lists must be equal as sets.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(0.0, 1.0), rad(0.02, 0.05);
  const std::size_t n = 1500, queries = 1000;  // the last 500 play the ghosts
  std::vector<double> x(n), y(n), z(n), r(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = coord(rng);
    y[i] = 0.3 * coord(rng);
    z[i] = coord(rng);
    r[i] = rad(rng);
  }
  const double skin = 0.01;
  const double range = 2 * 0.05 + skin;
  const CellGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0.3, 1), range);
  // A filter that refuses pairs straddling x = 0.5, like a plate would.
  // Flagging only the points near the plane must not change the lists.
  std::vector<std::uint8_t> near_plane(n);
  for (std::size_t i = 0; i < n; ++i) near_plane[i] = std::abs(x[i] - 0.5) < range;
  const auto straddles = [&](std::uint32_t i, std::uint32_t j) { return (x[i] - 0.5) * (x[j] - 0.5) > 0; };
  for (PairListKind kind : {PairListKind::full, PairListKind::half}) {
    for (int filtered : {0, 1, 2}) {  // none, asked about every pair, asked about flagged pairs
      NeighbourList list;
      PairFilter filter;
      if (filtered > 0) filter.accepts = straddles;
      if (filtered == 2) filter.concerned = near_plane;
      build_neighbour_list(grid, x, y, z, r, queries, skin, filter, kind, list);
      for (std::size_t i = 0; i < queries; ++i) {
        std::set<std::uint32_t> expected;
        for (std::size_t j = 0; j < n; ++j) {
          if (j == i) continue;
          if (kind == PairListKind::half && j < queries && j < i) continue;
          const double d2 = (x[i] - x[j]) * (x[i] - x[j]) + (y[i] - y[j]) * (y[i] - y[j]) + (z[i] - z[j]) * (z[i] - z[j]);
          const double reach = r[i] + r[j] + skin;
          if (d2 < reach * reach && (!filtered || straddles(std::uint32_t(i), std::uint32_t(j))))
            expected.insert(std::uint32_t(j));
        }
        const std::set<std::uint32_t> found(list.indices.begin() + list.offsets[i],
                                            list.indices.begin() + list.offsets[i + 1]);
        REQUIRE(found == expected);
      }
    }
  }
}

TEST_CASE("neighbour lists of no query points are empty") {
  const std::vector<double> x = {0.1, 0.2}, y = {0.1, 0.1}, z = {0.1, 0.1}, r = {0.05, 0.05};
  const CellGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1), 0.2);
  NeighbourList list;
  build_neighbour_list(grid, x, y, z, r, 0, 0.01, PairFilter{}, PairListKind::full, list);
  CHECK(list.offsets == std::vector<std::uint32_t>{0});
  CHECK(list.indices.empty());
}

TEST_CASE("cell sort order groups points by cell and is a permutation") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coord(0.0, 1.0);
  std::vector<double> x(500), y(500), z(500);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = coord(rng);
    y[i] = coord(rng);
    z[i] = coord(rng);
  }
  const CellGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1), 0.2);
  const auto order = cell_sort_order(grid, x, y, z);
  std::vector<std::uint32_t> sorted(order.begin(), order.end());
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) CHECK(sorted[i] == i);
  for (std::size_t k = 1; k < order.size(); ++k)
    CHECK(grid.linear_cell_of(x[order[k - 1]], y[order[k - 1]], z[order[k - 1]]) <=
          grid.linear_cell_of(x[order[k]], y[order[k]], z[order[k]]));
}
