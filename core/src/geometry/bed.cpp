#include "bed.hpp"

#include "input_error.hpp"
#include "json_vector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <deque>
#include <optional>

namespace grainflow {

using nlohmann::json;

namespace {


/// Whether x is closer than `distance_m` to an active wall (or plane of symmetry) inside
/// the domain.
bool near_wall(const Geometry& g, const Eigen::Vector3d& x, double distance_m) {
  for (std::size_t k = 6; k < g.patches.size(); ++k) {
    const Patch& p = g.patches[k];
    if (g.active(k) && p.type != PatchType::open && std::abs(p.signed_distance_m(x)) < distance_m && p.covers(x))
      return true;
  }
  return false;
}

/// The lattice of the case's "bed": `counts` points `spacing_m` apart from `min_m`, x
/// fastest; in 2-D on the domain's mid-plane in y. Positions are computed from the index,
/// so that counting the bed needs no storage for it.
struct Lattice {
  Eigen::Vector3d lower_m;
  double spacing_m;
  std::array<long, 3> counts;
  std::optional<double> plane_y_m;  // 2-D: every point's y

  std::size_t size() const { return std::size_t(counts[0] * counts[1] * counts[2]); }
  Eigen::Vector3d position(std::size_t p) const {
    const std::size_t nx = std::size_t(counts[0]), ny = std::size_t(counts[1]);
    Eigen::Vector3d x = lower_m + spacing_m * Eigen::Vector3d(double(p % nx) + 0.5, double(p / nx % ny) + 0.5,
                                                             double(p / (nx * ny)) + 0.5);
    if (plane_y_m) x[1] = *plane_y_m;
    return x;
  }
};

/// Marks the lattice points connected to the one nearest `seed` by steps to a lattice
/// neighbour that cross no wall, and none within half a spacing of a wall (a flood fill
/// from a seed point, as DualSPHysics's GenCase fills a region): one byte per point.
std::vector<char> filled_from(const Lattice& lattice, const Geometry& g, const Eigen::Vector3d& seed) {
  const std::array<long, 3>& n = lattice.counts;
  const auto index = [&](long i, long j, long k) { return std::size_t((k * n[1] + j) * n[0] + i); };
  std::size_t start = 0;
  for (std::size_t p = 1; p < lattice.size(); ++p)
    if ((lattice.position(p) - seed).squaredNorm() < (lattice.position(start) - seed).squaredNorm()) start = p;
  std::vector<char> reached(lattice.size(), 0);
  std::deque<std::size_t> front = {start};
  reached[start] = 1;
  while (!front.empty()) {
    const std::size_t p = front.front();
    front.pop_front();
    const long i = long(p % std::size_t(n[0])), j = long(p / std::size_t(n[0]) % std::size_t(n[1])),
               k = long(p / std::size_t(n[0] * n[1]));
    const std::array<std::array<long, 3>, 6> steps = {{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}};
    for (const auto& s : steps) {
      const long a = i + s[0], b = j + s[1], c = k + s[2];
      if (a < 0 || b < 0 || c < 0 || a >= n[0] || b >= n[1] || c >= n[2]) continue;
      const std::size_t q = index(a, b, c);
      if (reached[q] || g.blocked(lattice.position(p), lattice.position(q))) continue;
      reached[q] = 1;
      front.push_back(q);
    }
  }
  const double clearance_m = 0.5 * lattice.spacing_m * (1 - 1e-9);
  for (std::size_t p = 0; p < lattice.size(); ++p)
    if (reached[p] && near_wall(g, lattice.position(p), clearance_m)) reached[p] = 0;
  return reached;
}

}  // namespace

BedLattice bed_lattice(const json& bed, const Geometry& g, const std::string& source, std::size_t keep_at_most) {
  Lattice lattice{json_vector3(bed["min_m"]), bed["spacing_m"].get<double>(), {}, std::nullopt};
  for (int a = 0; a < 3; ++a) lattice.counts[std::size_t(a)] = bed["counts"][a].get<long>();
  for (int a = 0; a < 3; ++a) {
    const double top = lattice.lower_m[a] + double(lattice.counts[std::size_t(a)]) * lattice.spacing_m;
    if (lattice.lower_m[a] < g.domain_min_m[a] - 1e-3 * lattice.spacing_m ||
        top > g.domain_max_m[a] + 1e-3 * lattice.spacing_m)
      throw InputError(fmt::format("{}: /bed: expected the lattice inside the domain, found it spanning {} to {} m on "
                                   "axis {} (domain {} to {} m)",
                                   source, lattice.lower_m[a], top, a, g.domain_min_m[a], g.domain_max_m[a]));
  }
  // 2-D (docs/model.md section 9): one layer of particles on the mid-plane y, each standing
  // for the domain's whole depth.
  if (g.dimensions == 2 && lattice.counts[1] != 1)
    throw InputError(fmt::format("{}: /bed/counts/1: expected 1 with \"dimensions\": 2 (one layer in the plane x-z, "
                                 "standing for the whole depth), found {}",
                                 source, lattice.counts[1]));
  if (g.dimensions == 2) lattice.plane_y_m = 0.5 * (g.domain_min_m[1] + g.domain_max_m[1]);
  BedLattice result;
  if (!bed.contains("fill_from_m")) {
    result.particle_count = lattice.size();
    result.positions.reserve(std::min(result.particle_count, keep_at_most));
    for (std::size_t p = 0; p < result.particle_count && p < keep_at_most; ++p)
      result.positions.push_back(lattice.position(p));
    return result;
  }
  const std::vector<char> kept = filled_from(lattice, g, json_vector3(bed["fill_from_m"]));
  for (std::size_t p = 0; p < kept.size(); ++p) {
    if (!kept[p]) continue;
    if (result.particle_count++ < keep_at_most) result.positions.push_back(lattice.position(p));
  }
  if (result.particle_count == 0)
    throw InputError(fmt::format("{}: /bed/fill_from_m: expected a seed point from which the lattice can be "
                                 "reached, found every point cut off",
                                 source));
  return result;
}

}  // namespace grainflow
