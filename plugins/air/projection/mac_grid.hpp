#pragma once
// Indexing of the uniform Cartesian grid of the air solver (model-notes section 3: cubic
// cells, 80 x 4 x 200 of 1.25 mm in the paper's case): pressure at cell centres, each
// velocity component on the faces normal to its axis (the staggered "MAC" arrangement).
// Arrays are stored x fastest, as grainflow::AirGrid's cell fields: (k * ny + j) * nx + i.

#include <array>
#include <cstddef>

namespace grainflow::projection {

/// Loops over fewer points than this run on one thread: starting the threads would cost
/// more than they save (the coarse multigrid levels, small test grids).
constexpr std::size_t kParallelPoints = 16384;

/// A box of nx x ny x nz points, x fastest.
struct Lattice {
  std::array<int, 3> n{};

  std::size_t size() const { return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]); }
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(k) * std::size_t(n[1]) + std::size_t(j)) * std::size_t(n[0]) + std::size_t(i);
  }
  std::size_t index(const std::array<int, 3>& x) const { return index(x[0], x[1], x[2]); }
  std::ptrdiff_t stride(int axis) const {
    return axis == 0 ? 1 : axis == 1 ? std::ptrdiff_t(n[0]) : std::ptrdiff_t(n[0]) * n[1];
  }
  /// The point of linear index `at`.
  std::array<int, 3> point(std::size_t at) const {
    const int i = int(at % std::size_t(n[0]));
    const std::size_t rest = at / std::size_t(n[0]);
    return {i, int(rest % std::size_t(n[1])), int(rest / std::size_t(n[1]))};
  }
};

/// Calls visit(x) once for every point x of the lattice, k slowest and i fastest, in
/// parallel over (k, j) when the lattice has at least min_parallel_points points: what
/// visit writes for one point must not depend on what it writes for another.
template <class Visit>
void for_each_point(const Lattice& L, std::size_t min_parallel_points, Visit&& visit) {
#pragma omp parallel for collapse(2) schedule(static) if (L.size() >= min_parallel_points)
  for (int k = 0; k < L.n[2]; ++k)
    for (int j = 0; j < L.n[1]; ++j)
      for (int i = 0; i < L.n[0]; ++i) visit(std::array<int, 3>{i, j, k});
}

/// Coordinate x + s on an axis of n points: wrapped where the axis is periodic, -1 where
/// it falls outside.
inline int shifted(int x, int s, int n, bool periodic) {
  const int y = x + s;
  if (periodic) return ((y % n) + n) % n;
  return (y < 0 || y >= n) ? -1 : y;
}

/// A cell-centred grid: cells per axis, their spacing (the coarse levels of the multigrid
/// may be anisotropic) and which axes are periodic.
struct CellGrid {
  std::array<int, 3> cells{};
  std::array<double, 3> spacing_m{};
  std::array<bool, 3> periodic{};

  Lattice cell_lattice() const { return Lattice{cells}; }
  /// The faces normal to `axis`: cells + 1 planes along it, or cells where it is periodic
  /// (the last plane is the first one).
  Lattice face_lattice(int axis) const {
    Lattice l{cells};
    if (!periodic[axis]) ++l.n[axis];
    return l;
  }
};

}  // namespace grainflow::projection
