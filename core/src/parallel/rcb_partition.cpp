#include "rcb_partition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace grainflow {

double PartBox::distance_m(const Eigen::Vector3d& x) const {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double outside = std::max({lower_m[a] - x[a], 0.0, x[a] - upper_m[a]});
    d2 += outside * outside;
  }
  return std::sqrt(d2);
}

RcbPartition::RcbPartition() {
  const double inf = std::numeric_limits<double>::infinity();
  nodes_.push_back(Node{});
  boxes_.push_back(PartBox{Eigen::Vector3d::Constant(-inf), Eigen::Vector3d::Constant(inf)});
}

int RcbPartition::owner(const Eigen::Vector3d& x) const {
  int k = 0;
  while (nodes_[std::size_t(k)].axis >= 0) {
    const Node& node = nodes_[std::size_t(k)];
    k = x[node.axis] < node.cut ? node.low : node.high;
  }
  return nodes_[std::size_t(k)].part;
}

RcbPartition RcbPartition::build(const Eigen::Vector3d& domain_lower_m, const Eigen::Vector3d& domain_upper_m,
                                 int parts, const std::array<const double*, 3>& x, std::size_t count,
                                 const Communicator& comm) {
  const double inf = std::numeric_limits<double>::infinity();
  // A node being cut: its first part and part count, the domain's share of its box (whose
  // longest side it is cut across), and its box as a part (faces at the domain's edge at
  // infinity).
  struct Pending {
    int node, first_part, parts;
    Eigen::Vector3d lower_m, upper_m, part_lower_m, part_upper_m;
  };
  RcbPartition partition;
  partition.nodes_.assign(1, Node{});
  partition.boxes_.assign(std::size_t(parts), PartBox{});
  std::vector<Pending> level{{0, 0, parts, domain_lower_m, domain_upper_m, Eigen::Vector3d::Constant(-inf),
                              Eigen::Vector3d::Constant(inf)}};
  std::vector<int> node_of_point(count, 0);  // each particle's node as an index into `level`, -1 once at a leaf
  const auto coordinate = [&](std::size_t i, int axis) { return x[std::size_t(axis)][i]; };
  while (!level.empty()) {
    std::vector<Pending> next;
    std::vector<int> cutting;  // indices into level of the nodes with more than one part
    for (std::size_t g = 0; g < level.size(); ++g) {
      if (level[g].parts == 1) {
        Node& leaf = partition.nodes_[std::size_t(level[g].node)];
        leaf.part = level[g].first_part;
        partition.boxes_[std::size_t(level[g].first_part)] = PartBox{level[g].part_lower_m, level[g].part_upper_m};
      } else {
        cutting.push_back(int(g));
      }
    }
    if (cutting.empty()) break;
    const std::size_t m = cutting.size();
    std::vector<int> axis(m), slot(level.size(), -1);
    const auto slot_of = [&](std::size_t i) { return node_of_point[i] < 0 ? -1 : slot[std::size_t(node_of_point[i])]; };
    std::vector<double> lo(m), hi(m), target(m);
    for (std::size_t k = 0; k < m; ++k) slot[std::size_t(cutting[k])] = int(k);
    // Each node is cut across the longest side of its particles' bounding box (of all
    // ranks: -min and max per axis, maximised), within the domain.
    std::vector<double> extent(6 * m, -inf);  // per node and axis: -min, max
    for (std::size_t i = 0; i < count; ++i)
      if (const int k = slot_of(i); k >= 0)
        for (int a = 0; a < 3; ++a) {
          double* e = &extent[6 * std::size_t(k) + 2 * std::size_t(a)];
          e[0] = std::max(e[0], -coordinate(i, a));
          e[1] = std::max(e[1], coordinate(i, a));
        }
    comm.max(extent);
    for (std::size_t k = 0; k < m; ++k) {
      const Pending& p = level[std::size_t(cutting[k])];
      axis[k] = 0, lo[k] = p.lower_m[0], hi[k] = p.upper_m[0];  // a node without particles
      double longest = -1;
      for (int a = 0; a < 3; ++a) {
        const double* e = &extent[6 * k + 2 * std::size_t(a)];
        const double lower = std::max(p.lower_m[a], -e[0]), upper = std::min(p.upper_m[a], e[1]);
        // Every particle lies below the bracket's top.
        if (upper - lower > longest) longest = upper - lower, axis[k] = a, lo[k] = lower, hi[k] = std::nextafter(upper, inf);
      }
    }
    // Particles per node, over all ranks; the low side takes floor(parts / 2) ranks' share.
    std::vector<double> total(m, 0.0), below(m);
    for (std::size_t i = 0; i < count; ++i)
      if (const int k = slot_of(i); k >= 0) total[std::size_t(k)] += 1;
    comm.sum(total);
    for (std::size_t k = 0; k < m; ++k) {
      const Pending& p = level[std::size_t(cutting[k])];
      target[k] = std::round(total[k] * double(p.parts / 2) / double(p.parts));
    }
    // Bisection for the lowest cut with at least `target` particles below it: 60 halvings
    // bring the bracket to round-off of the domain's size.
    for (int iteration = 0; iteration < 60; ++iteration) {
      std::fill(below.begin(), below.end(), 0.0);
      for (std::size_t i = 0; i < count; ++i) {
        const int k = slot_of(i);
        if (k >= 0 && coordinate(i, axis[std::size_t(k)]) < 0.5 * (lo[std::size_t(k)] + hi[std::size_t(k)]))
          below[std::size_t(k)] += 1;
      }
      comm.sum(below);
      for (std::size_t k = 0; k < m; ++k) (below[k] < target[k] ? lo[k] : hi[k]) = 0.5 * (lo[k] + hi[k]);
    }
    for (std::size_t k = 0; k < m; ++k) {
      const Pending& p = level[std::size_t(cutting[k])];
      const int low = int(partition.nodes_.size()), high = low + 1;
      partition.nodes_.push_back(Node{});
      partition.nodes_.push_back(Node{});
      Node& node = partition.nodes_[std::size_t(p.node)];
      node.axis = axis[k];
      node.cut = hi[k];
      node.low = low;
      node.high = high;
      const int low_parts = p.parts / 2;
      Pending low_side = p, high_side = p;
      low_side.node = low;
      low_side.parts = low_parts;
      low_side.upper_m[axis[k]] = low_side.part_upper_m[axis[k]] = hi[k];
      high_side.node = high;
      high_side.first_part = p.first_part + low_parts;
      high_side.parts = p.parts - low_parts;
      high_side.lower_m[axis[k]] = high_side.part_lower_m[axis[k]] = hi[k];
      next.push_back(low_side);  // at 2k in next: cutting[k]'s children in order
      next.push_back(high_side);
    }
    // Each particle follows its node's cut into a child (indices into `next`); a particle
    // whose node is a leaf now is done (-1).
    for (std::size_t i = 0; i < count; ++i) {
      const int k = slot_of(i);
      node_of_point[i] = k < 0 ? -1 : 2 * k + (coordinate(i, axis[std::size_t(k)]) < hi[std::size_t(k)] ? 0 : 1);
    }
    level = std::move(next);
  }
  return partition;
}

}  // namespace grainflow
