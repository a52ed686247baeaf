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

/// The first active wall (or plane of symmetry) from patch `first` on that lies closer than
/// `distance_m` to x, or -1 (first = 6: the patches inside the domain; 0: the faces too).
int wall_near(const Geometry& g, const Eigen::Vector3d& x, double distance_m, std::size_t first = 6) {
  for (std::size_t k = first; k < g.patches.size(); ++k) {
    const Patch& p = g.patches[k];
    if (g.active(k) && p.type != PatchType::open && p.type != PatchType::periodic &&
        std::abs(p.signed_distance_m(x)) < distance_m && p.covers(x))
      return int(k);
  }
  return -1;
}

/// The first active wall inside the domain that the straight path from a to b crosses, or -1.
int wall_between(const Geometry& g, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  for (std::size_t k = 6; k < g.patches.size(); ++k)
    if (g.active(k) && g.patches[k].type != PatchType::open && g.patches[k].crossed_by(a, b)) return int(k);
  return -1;
}

std::string point_text(const Eigen::Vector3d& x) { return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", x[0], x[1], x[2]); }

/// The lattice of the case's "bed": `counts` points `spacing_m` apart from `min_m`, x
/// fastest; in 2-D on the domain's mid-plane in y. Positions are computed from the index,
/// so that counting the bed needs no storage for it.
struct Lattice {
  Eigen::Vector3d lower_m;
  double spacing_m;
  std::array<long, 3> counts;
  std::optional<double> plane_y_m;  // 2-D: every point's y

  std::size_t size() const { return std::size_t(counts[0] * counts[1] * counts[2]); }
  /// Half a spacing, less a rounding margin: how close to a wall a particle may start.
  double clearance_m() const { return 0.5 * spacing_m * (1 - 1e-9); }
  Eigen::Vector3d position(std::size_t p) const {
    const std::size_t nx = std::size_t(counts[0]), ny = std::size_t(counts[1]);
    Eigen::Vector3d x = lower_m + spacing_m * Eigen::Vector3d(double(p % nx) + 0.5, double(p / nx % ny) + 0.5,
                                                             double(p / (nx * ny)) + 0.5);
    if (plane_y_m) x[1] = *plane_y_m;
    return x;
  }
};

/// Refuses a seed point (bed.fill_from_m; in 2-D taken on the lattice's plane) that lies
/// outside the lattice, on a wall (a face's or a patch's, within a thousandth of a spacing:
/// on neither side), or across a wall from the lattice point nearest it (the pocket behind
/// a wedge's wall).
void refuse_bad_seed(const Lattice& lattice, const Geometry& g, const Eigen::Vector3d& seed, std::size_t start,
                     const std::string& source) {
  const auto refuse = [&](const std::string& what) {
    throw InputError(fmt::format("{}: /bed/fill_from_m: expected a seed point inside the bed's lattice, off every "
                                 "wall and on the same side of each as the lattice point nearest it, found {} m, {}",
                                 source, point_text(seed), what));
  };
  for (int a = 0; a < 3; ++a) {
    if (a == 1 && lattice.plane_y_m) continue;  // 2-D: the seed is on the lattice's plane
    const double top = lattice.lower_m[a] + double(lattice.counts[std::size_t(a)]) * lattice.spacing_m;
    if (!(seed[a] >= lattice.lower_m[a] && seed[a] <= top))
      refuse(fmt::format("outside the lattice on axis {} (it spans {:.6g} to {:.6g} m; the domain {:.6g} to {:.6g} m)", a,
                         lattice.lower_m[a], top, g.domain_min_m[a], g.domain_max_m[a]));
  }
  if (const int k = wall_near(g, seed, 1e-3 * lattice.spacing_m, 0); k >= 0)
    refuse(fmt::format("on the {} {} ({:.3g} m from it)", patch_type_name(g.patches[std::size_t(k)].type),
                       g.patches[std::size_t(k)].name, std::abs(g.patches[std::size_t(k)].signed_distance_m(seed))));
  if (const int k = wall_between(g, seed, lattice.position(start)); k >= 0)
    refuse(fmt::format("the wall {} between it and that point, {} m", g.patches[std::size_t(k)].name,
                       point_text(lattice.position(start))));
}

/// Marks the lattice points connected to the one nearest `seed` by steps to a lattice
/// neighbour that cross no wall, and none within half a spacing of a wall (a flood fill
/// from a seed point, as DualSPHysics's GenCase fills a region): one byte per point.
std::vector<char> filled_from(const Lattice& lattice, const Geometry& g, const Eigen::Vector3d& seed,
                              const std::string& source) {
  const std::array<long, 3>& n = lattice.counts;
  const auto index = [&](long i, long j, long k) { return std::size_t((k * n[1] + j) * n[0] + i); };
  std::size_t start = 0;
  for (std::size_t p = 1; p < lattice.size(); ++p)
    if ((lattice.position(p) - seed).squaredNorm() < (lattice.position(start) - seed).squaredNorm()) start = p;
  refuse_bad_seed(lattice, g, seed, start, source);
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
  for (std::size_t p = 0; p < lattice.size(); ++p)
    if (reached[p] && wall_near(g, lattice.position(p), lattice.clearance_m()) >= 0) reached[p] = 0;
  return reached;
}

/// Refuses a whole lattice (no seed) with particles closer than half a spacing to a wall
/// inside the domain (a hopper bottom through the bed), naming each such wall with the
/// count of particles near it (a particle is counted at the first).
void refuse_particles_on_walls(const Lattice& lattice, const Geometry& g, const std::string& source) {
  std::vector<std::size_t> near(g.patches.size(), 0);
  for (std::size_t p = 0; p < lattice.size(); ++p)
    if (const int k = wall_near(g, lattice.position(p), lattice.clearance_m()); k >= 0) ++near[std::size_t(k)];
  std::string found;
  for (std::size_t k = 0; k < near.size(); ++k)
    if (near[k] > 0)
      found += fmt::format("{}{} particles closer to the {} {}", found.empty() ? "" : ", ", near[k],
                           patch_type_name(g.patches[k].type), g.patches[k].name);
  if (!found.empty())
    throw InputError(fmt::format("{}: /bed: expected every particle at least half a spacing ({:.3g} m) from the "
                                 "walls inside the domain, found {} (move the bed, or keep the part a seed point "
                                 "reaches: /bed/fill_from_m)",
                                 source, 0.5 * lattice.spacing_m, found));
}

/// The particles [first, end) that `choose` picks of `count` (all without it), within the bed.
std::pair<std::size_t, std::size_t> chosen_range(const ChooseBedShare& choose, std::size_t count) {
  const BedShare share = choose ? choose(count) : BedShare{};
  const std::size_t first = std::min(share.first, count);
  return {first, first + std::min(share.count, count - first)};
}

}  // namespace

BedLattice bed_lattice(const json& bed, const Geometry& g, const std::string& source, const ChooseBedShare& choose) {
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
    refuse_particles_on_walls(lattice, g, source);
    result.particle_count = lattice.size();
    const auto [first, end] = chosen_range(choose, result.particle_count);
    result.first_particle = first;
    result.positions.reserve(end - first);
    for (std::size_t p = first; p < end; ++p) result.positions.push_back(lattice.position(p));
    return result;
  }
  Eigen::Vector3d seed = json_vector3(bed["fill_from_m"]);
  if (lattice.plane_y_m) seed[1] = *lattice.plane_y_m;
  const std::vector<char> kept = filled_from(lattice, g, seed, source);
  result.particle_count = std::size_t(std::count_if(kept.begin(), kept.end(), [](char k) { return k != 0; }));
  const auto [first, end] = chosen_range(choose, result.particle_count);
  result.first_particle = first;
  for (std::size_t p = 0, particle = 0; p < kept.size() && particle < end; ++p) {
    if (!kept[p]) continue;
    if (particle++ >= first) result.positions.push_back(lattice.position(p));
  }
  if (result.particle_count == 0)
    throw InputError(fmt::format("{}: /bed/fill_from_m: expected a seed point from which the lattice can be "
                                 "reached, found every point cut off",
                                 source));
  return result;
}

}  // namespace grainflow
