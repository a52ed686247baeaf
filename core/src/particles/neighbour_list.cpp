#include "neighbour_list.hpp"

#include "ordered_lists.hpp"
#include "simd.hpp"

#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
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

namespace {

/// The candidates of a cell's 27-cell neighbourhood that can be within range of a point in
/// that cell, in scan order (cells by z, y, x, each cell's points in index order), as
/// contiguous columns padded to whole groups of eight with points that are never in range.
/// Gathered once for all the query points of the cell, which the cell sort of the store
/// makes consecutive.
struct CellCandidates {
  static constexpr double kFar = 1e100;
  std::size_t cell = SIZE_MAX;  ///< whose candidates these are (SIZE_MAX: one point's only)
  std::size_t count = 0;        ///< candidates, the padding included
  std::vector<double> x, y, z, radius;
  std::vector<std::uint32_t> index;
  std::vector<std::uint64_t> within;  ///< one bit per candidate: within range of the query point

  /// Sizes the columns for `most` candidates and the padding.
  void make_room(std::size_t most) {
    for (auto* v : {&x, &y, &z, &radius}) v->resize(most + 8);
    index.resize(most + 8);
  }
  /// Pads the `count` candidates written to whole groups of eight.
  void pad() {
    for (; count % 8; ++count) {
      x[count] = y[count] = z[count] = kFar;
      radius[count] = 0;
      index[count] = 0;
    }
    within.resize((count + 63) / 64);
  }
};

}  // namespace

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
  const double query_radius_max =
      query_count ? *std::max_element(radius.begin(), radius.begin() + std::ptrdiff_t(query_count)) : 0.0;
  std::vector<CellCandidates> candidates(static_cast<std::size_t>(omp_get_max_threads()));

  // The candidates of every query point inside the box [lo, hi]: the points of the 27 cells
  // around `centre` that are within the widest range of the box (points nearer the box than
  // that are nearer every point in it, in floating point too, since rounding is monotonic).
  const auto gather = [&](const std::array<int, 3>& centre, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                          CellCandidates& c) {
    std::array<std::size_t, 27> cell_list{};
    std::size_t listed = 0, most = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      const int cz = centre[2] + dz;
      if (cz < 0 || cz >= dims[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int cy = centre[1] + dy;
        if (cy < 0 || cy >= dims[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int cx = centre[0] + dx;
          if (cx < 0 || cx >= dims[0]) continue;
          cell_list[listed] = grid.linear({cx, cy, cz});
          most += cell_start[cell_list[listed] + 1] - cell_start[cell_list[listed]];
          ++listed;
        }
      }
    }
    c.make_room(most);
    // Every point written, the next one over it unless it is near enough (no branches).
    std::size_t m = 0;
    double *cx = c.x.data(), *cy = c.y.data(), *cz = c.z.data(), *cr = c.radius.data();
    std::uint32_t* ci = c.index.data();
    for (std::size_t l = 0; l < listed; ++l)
      for (std::uint32_t k = cell_start[cell_list[l]]; k < cell_start[cell_list[l] + 1]; ++k) {
        const std::uint32_t j = binned[k];
        const double gx = std::max({0.0, lo[0] - x[j], x[j] - hi[0]});
        const double gy = std::max({0.0, lo[1] - y[j], y[j] - hi[1]});
        const double gz = std::max({0.0, lo[2] - z[j], z[j] - hi[2]});
        const double range = query_radius_max + radius[j] + skin_m;
        cx[m] = x[j];
        cy[m] = y[j];
        cz[m] = z[j];
        cr[m] = radius[j];
        ci[m] = j;
        m += gx * gx + gy * gy + gz * gz < range * range;
      }
    c.count = m;
    c.pad();
  };

  // Visits the candidates of query point i in a fixed order, appending those kept to `list`:
  // the distances to all candidates eight at a time, then the few within range one by one.
  const auto scan = [&](std::size_t i, std::vector<std::uint32_t>& list) {
    CellCandidates& c = candidates[std::size_t(omp_get_thread_num())];
    const Eigen::Vector3d xi(x[i], y[i], z[i]);
    if (c.cell != cell_of_point[i]) {
      const auto centre = grid.cell_of(xi[0], xi[1], xi[2]);
      const Eigen::Vector3d lo = grid.cell_lower_corner_m(centre);
      const Eigen::Vector3d hi = grid.cell_lower_corner_m({centre[0] + 1, centre[1] + 1, centre[2] + 1});
      // A point outside the grid belongs to its nearest cell without lying in it: its own candidates.
      const bool inside = (xi.array() >= lo.array()).all() && (xi.array() <= hi.array()).all();
      gather(centre, inside ? lo : xi, inside ? hi : xi, c);
      c.cell = inside ? cell_of_point[i] : SIZE_MAX;
    }
    const std::size_t count = c.count;
    const double reach_i = radius[i] + skin_m;
    std::fill(c.within.begin(), c.within.end(), 0);
    for (std::size_t block = 0; block < count; block += 8) {
      using simd::v8d;
      v8d cx, cy, cz, cr;
      std::memcpy(&cx, c.x.data() + block, sizeof(v8d));
      std::memcpy(&cy, c.y.data() + block, sizeof(v8d));
      std::memcpy(&cz, c.z.data() + block, sizeof(v8d));
      std::memcpy(&cr, c.radius.data() + block, sizeof(v8d));
      const v8d rx = xi[0] - cx, ry = xi[1] - cy, rz = xi[2] - cz, range = reach_i + cr;
      c.within[block / 64] |= std::uint64_t(simd::less_mask(rx * rx + ry * ry + rz * rz, range * range)) << (block % 64);
    }
    const bool ask_filter = bool(filter.accepts);
    const bool ask_always = filter.concerned.empty() || filter.concerned[i];
    for (std::size_t word = 0; word < c.within.size(); ++word)
      for (std::uint64_t bits = c.within[word]; bits; bits &= bits - 1) {
        const std::uint32_t j = c.index[word * 64 + std::size_t(std::countr_zero(bits))];
        if (j == i || (kind == PairListKind::half && j < query_count && j < i)) continue;
        if (ask_filter && (ask_always || filter.concerned[j]) && !filter.accepts(std::uint32_t(i), j)) continue;
        list.push_back(j);
      }
  };

  // One scan per point, in a list of each thread's own, joined in point order.
  std::vector<std::vector<std::uint32_t>> scratch;
  build_ordered_lists(query_count, scratch, out.offsets, out.indices, scan);
}

}  // namespace grainflow
