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

/// Every point (real and ghost) binned by cell: the points of cell c are
/// binned[cell_start[c]] .. binned[cell_start[c + 1] - 1].
struct CellBins {
  std::vector<std::uint32_t> cell_of_point, cell_start, binned;

  CellBins(const CellGrid& grid, std::span<const double> x, std::span<const double> y, std::span<const double> z)
      : cell_of_point(x.size()), cell_start(grid.cell_count() + 1, 0), binned(x.size()) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      cell_of_point[i] = std::uint32_t(grid.linear_cell_of(x[i], y[i], z[i]));
      ++cell_start[cell_of_point[i] + 1];
    }
    std::partial_sum(cell_start.begin(), cell_start.end(), cell_start.begin());
    std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < x.size(); ++i) binned[fill[cell_of_point[i]]++] = std::uint32_t(i);
  }
  std::uint32_t begin(std::size_t cell) const { return cell_start[cell]; }
  std::uint32_t end(std::size_t cell) const { return cell_start[cell + 1]; }
};

/// The neighbours of each query point: its cell's candidates (gathered once per cell and
/// thread), then the distances to them eight at a time.
class PairScan {
 public:
  PairScan(const CellGrid& grid, std::span<const double> x, std::span<const double> y, std::span<const double> z,
           std::span<const double> radius, std::size_t query_count, double skin_m, const PairFilter& filter,
           PairListKind kind)
      : grid_(grid), bins_(grid, x, y, z), x_(x), y_(y), z_(z), radius_(radius), query_count_(query_count),
        skin_m_(skin_m), filter_(filter), kind_(kind),
        query_radius_max_(query_count ? *std::max_element(radius.begin(), radius.begin() + std::ptrdiff_t(query_count))
                                      : 0.0),
        candidates_(static_cast<std::size_t>(omp_get_max_threads())) {}

  /// Visits the candidates of query point i in a fixed order, appending those kept to `list`:
  /// the distances to all candidates eight at a time, then the few within range one by one.
  void scan(std::size_t i, std::vector<std::uint32_t>& list) {
    CellCandidates& c = candidates_[std::size_t(omp_get_thread_num())];
    const Eigen::Vector3d xi(x_[i], y_[i], z_[i]);
    if (c.cell != bins_.cell_of_point[i]) {
      const auto centre = grid_.cell_of(xi[0], xi[1], xi[2]);
      const Eigen::Vector3d lo = grid_.cell_lower_corner_m(centre);
      const Eigen::Vector3d hi = grid_.cell_lower_corner_m({centre[0] + 1, centre[1] + 1, centre[2] + 1});
      // A point outside the grid belongs to its nearest cell without lying in it: its own candidates.
      const bool inside = (xi.array() >= lo.array()).all() && (xi.array() <= hi.array()).all();
      gather(centre, inside ? lo : xi, inside ? hi : xi, c);
      c.cell = inside ? bins_.cell_of_point[i] : SIZE_MAX;
    }
    const double reach_i = radius_[i] + skin_m_;
    std::fill(c.within.begin(), c.within.end(), 0);
    for (std::size_t block = 0; block < c.count; block += 8) {
      using simd::v8d;
      v8d cx, cy, cz, cr;
      std::memcpy(&cx, c.x.data() + block, sizeof(v8d));
      std::memcpy(&cy, c.y.data() + block, sizeof(v8d));
      std::memcpy(&cz, c.z.data() + block, sizeof(v8d));
      std::memcpy(&cr, c.radius.data() + block, sizeof(v8d));
      const v8d rx = xi[0] - cx, ry = xi[1] - cy, rz = xi[2] - cz, range = reach_i + cr;
      c.within[block / 64] |= std::uint64_t(simd::less_mask(rx * rx + ry * ry + rz * rz, range * range)) << (block % 64);
    }
    const bool ask_filter = bool(filter_.accepts);
    const bool ask_always = filter_.concerned.empty() || filter_.concerned[i];
    for (std::size_t word = 0; word < c.within.size(); ++word)
      for (std::uint64_t bits = c.within[word]; bits; bits &= bits - 1) {
        const std::uint32_t j = c.index[word * 64 + std::size_t(std::countr_zero(bits))];
        if (j == i || (kind_ == PairListKind::half && j < query_count_ && j < i)) continue;
        if (ask_filter && (ask_always || filter_.concerned[j]) && !filter_.accepts(std::uint32_t(i), j)) continue;
        list.push_back(j);
      }
  }

 private:
  /// The candidates of every query point inside the box [lo, hi]: the points of the 27 cells
  /// around `centre` that are within the widest range of the box (points nearer the box than
  /// that are nearer every point in it, in floating point too, since rounding is monotonic).
  void gather(const std::array<int, 3>& centre, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
              CellCandidates& c) const {
    const auto dims = grid_.cells();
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
          cell_list[listed] = grid_.linear({cx, cy, cz});
          most += bins_.end(cell_list[listed]) - bins_.begin(cell_list[listed]);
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
      for (std::uint32_t k = bins_.begin(cell_list[l]); k < bins_.end(cell_list[l]); ++k) {
        const std::uint32_t j = bins_.binned[k];
        const double gx = std::max({0.0, lo[0] - x_[j], x_[j] - hi[0]});
        const double gy = std::max({0.0, lo[1] - y_[j], y_[j] - hi[1]});
        const double gz = std::max({0.0, lo[2] - z_[j], z_[j] - hi[2]});
        const double range = query_radius_max_ + radius_[j] + skin_m_;
        cx[m] = x_[j];
        cy[m] = y_[j];
        cz[m] = z_[j];
        cr[m] = radius_[j];
        ci[m] = j;
        m += gx * gx + gy * gy + gz * gz < range * range;
      }
    c.count = m;
    c.pad();
  }

  const CellGrid& grid_;
  const CellBins bins_;
  std::span<const double> x_, y_, z_, radius_;
  const std::size_t query_count_;
  const double skin_m_;
  const PairFilter& filter_;
  const PairListKind kind_;
  const double query_radius_max_;
  std::vector<CellCandidates> candidates_;  ///< one per thread
};

}  // namespace

void build_neighbour_list(const CellGrid& grid, std::span<const double> x, std::span<const double> y,
                          std::span<const double> z, std::span<const double> radius, std::size_t query_count,
                          double skin_m, const PairFilter& filter, PairListKind kind, NeighbourList& out) {
  PairScan pairs(grid, x, y, z, radius, query_count, skin_m, filter, kind);
  // One scan per point, in a list of each thread's own, joined in point order.
  std::vector<std::vector<std::uint32_t>> scratch;
  build_ordered_lists(query_count, scratch, out.offsets, out.indices,
                      [&](std::size_t i, std::vector<std::uint32_t>& list) { pairs.scan(i, list); });
}

}  // namespace grainflow
