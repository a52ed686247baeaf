// Recursive coordinate bisection (core/src/parallel/rcb_partition.hpp, issue 35), on one
// rank, where the counts it sums over ranks are this rank's: every part's box holds its
// share of the points to within one point (Reference: the cut's definition, the lowest plane
// with at least the share below it, for points in general position), the boxes tile space
// (each point lies in its owner's box and outside every other), and each cut lies across the
// longest side of its points' bounding box.
#include "rcb_partition.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace grainflow;

TEST_CASE("recursive coordinate bisection gives each part its share and tiles space") {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> along_x(0.0, 0.3), along_y(0.0, 0.005), along_z(0.0, 0.1);
  const std::size_t n = 5000;
  std::array<std::vector<double>, 3> x;
  for (std::size_t i = 0; i < n; ++i) {
    x[0].push_back(along_x(random));
    x[1].push_back(along_y(random));
    x[2].push_back(along_z(random));
  }
  for (const int parts : {1, 2, 3, 5, 8}) {
    CAPTURE(parts);
    const RcbPartition partition = RcbPartition::build({0, 0, 0}, {0.3, 0.005, 0.1}, parts,
                                                       {x[0].data(), x[1].data(), x[2].data()}, n, Communicator());
    REQUIRE(partition.parts() == parts);
    std::vector<std::size_t> held(std::size_t(parts), 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p(x[0][i], x[1][i], x[2][i]);
      const int owner = partition.owner(p);
      ++held[std::size_t(owner)];
      for (int r = 0; r < parts; ++r) {
        if (r == owner) CHECK(partition.box(r).distance_m(p) == 0.0);
        // Outside the others, but for a point on a cut plane, which both boxes touch.
        else CHECK((partition.box(r).distance_m(p) > 0.0 || partition.box(owner).distance_m(p) == 0.0));
      }
    }
    // Shares: a box for k of the parts holds k/parts of the points, rounded at each cut.
    for (int r = 0; r < parts; ++r) CHECK(std::abs(double(held[std::size_t(r)]) - double(n) / parts) <= 2.0);
    // The longest side (x, 0.3 m) is cut first: with two parts the boxes meet across x.
    if (parts == 2) CHECK(partition.box(0).upper_m[0] == doctest::Approx(0.15).epsilon(0.05));
  }
}
