#include "neighbour_list.hpp"

#include "ordered_lists.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace grainflow {

CellGrid::CellGrid(const Eigen::Vector3d& lower_m, const Eigen::Vector3d& upper_m, double min_cell_size_m)
    : lower_(lower_m) {
  for (int a = 0; a < 3; ++a) {
    const double extent = std::max(upper_m[a] - lower_m[a], min_cell_size_m);
    cells_[a] = std::max(1, int(std::floor(extent / min_cell_size_m)));
    size_[a] = extent / cells_[a];
  }
}

std::array<int, 3> CellGrid::cell_of(double x, double y, double z) const {
  const double p[3] = {x, y, z};
  std::array<int, 3> c{};
  for (int a = 0; a < 3; ++a) c[a] = std::clamp(int(std::floor((p[a] - lower_[a]) / size_[a])), 0, cells_[a] - 1);
  return c;
}

std::vector<std::uint32_t> cell_sort_order(const CellGrid& grid, std::span<const double> x, std::span<const double> y,
                                           std::span<const double> z) {
  const std::size_t n = x.size();
  std::vector<std::uint32_t> cell(n);
  std::vector<std::uint32_t> start(grid.cell_count() + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = std::uint32_t(grid.linear_cell_of(x[i], y[i], z[i]));
    ++start[cell[i] + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[start[cell[i]]++] = std::uint32_t(i);
  return order;
}

void build_neighbour_list(const CellGrid& grid, std::span<const double> x, std::span<const double> y,
                          std::span<const double> z, std::span<const double> radius, std::size_t query_count,
                          double skin_m, const PairFilter& filter, PairListKind kind, NeighbourList& out) {
  const std::size_t n = x.size();
  // Bin every point (real and ghost) by cell.
  const std::size_t cells = grid.cell_count();
  std::vector<std::uint32_t> cell_of_point(n);
  std::vector<std::uint32_t> cell_start(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of_point[i] = std::uint32_t(grid.linear_cell_of(x[i], y[i], z[i]));
    ++cell_start[cell_of_point[i] + 1];
  }
  std::partial_sum(cell_start.begin(), cell_start.end(), cell_start.begin());
  std::vector<std::uint32_t> binned(n);
  {
    std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) binned[fill[cell_of_point[i]]++] = std::uint32_t(i);
  }
  const auto dims = grid.cells();

  // Visits the candidates of query point i in a fixed order, appending those kept to `list`.
  const auto scan = [&](std::size_t i, std::vector<std::uint32_t>& list) {
    const auto c = grid.cell_of(x[i], y[i], z[i]);
    for (int dz = -1; dz <= 1; ++dz) {
      const int cz = c[2] + dz;
      if (cz < 0 || cz >= dims[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int cy = c[1] + dy;
        if (cy < 0 || cy >= dims[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int cx = c[0] + dx;
          if (cx < 0 || cx >= dims[0]) continue;
          const std::size_t cell = grid.linear({cx, cy, cz});
          for (std::uint32_t k = cell_start[cell]; k < cell_start[cell + 1]; ++k) {
            const std::uint32_t j = binned[k];
            if (j == i || (kind == PairListKind::half && j < query_count && j < i)) continue;
            const double rx = x[i] - x[j], ry = y[i] - y[j], rz = z[i] - z[j];
            const double range = radius[i] + radius[j] + skin_m;
            if (rx * rx + ry * ry + rz * rz >= range * range) continue;
            if (filter && !filter(std::uint32_t(i), j)) continue;
            list.push_back(j);
          }
        }
      }
    }
  };

  // One scan per point, in a list of each thread's own, joined in point order.
  std::vector<std::vector<std::uint32_t>> scratch;
  build_ordered_lists(query_count, scratch, out.offsets, out.indices, scan);
}

}  // namespace grainflow
