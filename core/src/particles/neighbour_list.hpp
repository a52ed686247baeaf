#pragma once
// Neighbour search on a uniform cell grid, 27 cells around each particle (section 3), and
// Verlet lists with a skin in compressed sparse row form.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace grainflow {

/// Uniform cells over a box; a point outside the box goes to the nearest cell.
class CellGrid {
 public:
  CellGrid() = default;
  CellGrid(const Eigen::Vector3d& lower_m, const Eigen::Vector3d& upper_m, double min_cell_size_m);

  std::array<int, 3> cells() const { return cells_; }
  std::size_t cell_count() const { return std::size_t(cells_[0]) * cells_[1] * cells_[2]; }
  double cell_size_m(int axis) const { return size_[axis]; }
  std::array<int, 3> cell_of(double x, double y, double z) const;
  std::size_t linear(const std::array<int, 3>& c) const { return (std::size_t(c[2]) * cells_[1] + c[1]) * cells_[0] + c[0]; }
  std::size_t linear_cell_of(double x, double y, double z) const { return linear(cell_of(x, y, z)); }
  /// The corner of cell c with the lowest coordinates (c may lie beyond the grid).
  Eigen::Vector3d cell_lower_corner_m(const std::array<int, 3>& c) const {
    return {lower_[0] + c[0] * size_[0], lower_[1] + c[1] * size_[1], lower_[2] + c[2] * size_[2]};
  }

 private:
  Eigen::Vector3d lower_ = Eigen::Vector3d::Zero();
  std::array<double, 3> size_{1, 1, 1};
  std::array<int, 3> cells_{1, 1, 1};
};

/// Order that sorts points by cell (stable: ties keep their order).
std::vector<std::uint32_t> cell_sort_order(const CellGrid& grid, std::span<const double> x, std::span<const double> y,
                                           std::span<const double> z);

/// Neighbours of each of the first `query_count` points among all points, in CSR form:
/// the neighbours of i are indices[offsets[i] .. offsets[i+1]), in cell order.
struct NeighbourList {
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> indices;
  std::size_t size(std::size_t i) const { return offsets[i + 1] - offsets[i]; }
};

/// Accepts or refuses pairs (i, j) within range; i is a query point.
struct PairFilter {
  /// Empty: every pair is accepted.
  std::function<bool(std::uint32_t i, std::uint32_t j)> accepts;
  /// One flag per point, or empty: when given, a pair of two unflagged points is accepted
  /// without asking `accepts` (the points near an interior wall are the flagged ones).
  std::span<const std::uint8_t> concerned;
};

/// Which pairs among the query points a list holds.
enum class PairListKind {
  full,  ///< every neighbour j of i
  half   ///< among query points only j > i (each pair once); every non-query neighbour
};

/// Lists, for each query point i < query_count, the points j with
/// |x_i - x_j| < radius[i] + radius[j] + skin_m that `filter` accepts.
/// `radius` has one entry per point (the smoothing length h, so that the range is the
/// support 2 h_ij plus the skin).
void build_neighbour_list(const CellGrid& grid, std::span<const double> x, std::span<const double> y,
                          std::span<const double> z, std::span<const double> radius, std::size_t query_count,
                          double skin_m, const PairFilter& filter, PairListKind kind, NeighbourList& out);

}  // namespace grainflow
