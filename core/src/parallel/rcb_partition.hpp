#pragma once
// Recursive coordinate bisection of the grains among ranks (issue 35, item 1): each box is
// cut across its longest side where the particles of all ranks divide in proportion to the
// ranks on either side, down to one box per rank. The boxes tile space, so a particle's
// owner is the box it lies in, and a halo is the particles within a distance of another
// rank's box. LAMMPS balances uneven particle loads the same way (`balance rcb`); the cuts
// are found by bisection on the coordinate with the counts summed over ranks, so every rank
// computes the same cuts from its own particles alone.

#include "communicator.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace grainflow {

/// An axis-aligned box; a face at +-infinity where the box reaches the domain's edge (so
/// that particles a little outside the domain still belong to a box).
struct PartBox {
  Eigen::Vector3d lower_m, upper_m;
  /// Distance from x to the box [m], 0 inside.
  double distance_m(const Eigen::Vector3d& x) const;
};

class RcbPartition {
 public:
  /// One part, all of space.
  RcbPartition();
  /// Cuts the domain [domain_lower_m, domain_upper_m] into `parts` boxes. `x` holds this
  /// rank's particles' coordinates (three columns of `count`); `comm` sums the counts over
  /// the ranks that hold the other particles (one rank: all of them are here).
  static RcbPartition build(const Eigen::Vector3d& domain_lower_m, const Eigen::Vector3d& domain_upper_m, int parts,
                            const std::array<const double*, 3>& x, std::size_t count, const Communicator& comm);

  int parts() const { return int(boxes_.size()); }
  /// The part whose box holds x.
  int owner(const Eigen::Vector3d& x) const;
  const PartBox& box(int part) const { return boxes_[std::size_t(part)]; }

 private:
  /// An inner node cuts at `cut` across `axis`: x[axis] < cut goes to `low`, the rest to
  /// `high`; a leaf (axis -1) is part `part`.
  struct Node {
    int axis = -1;
    double cut = 0;
    int low = -1, high = -1, part = 0;
  };
  std::vector<Node> nodes_;
  std::vector<PartBox> boxes_;
};

}  // namespace grainflow
