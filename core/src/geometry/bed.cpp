#include "bed.hpp"

#include "input_error.hpp"
#include "json_vector.hpp"

#include <fmt/format.h>

#include <array>
#include <deque>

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

/// Keeps the lattice points connected to the one nearest `seed` by steps to a lattice
/// neighbour that cross no wall, and none within half a spacing of a wall (a flood fill
/// from a seed point, as DualSPHysics's GenCase fills a region).
std::vector<Eigen::Vector3d> filled_from(const std::vector<Eigen::Vector3d>& lattice, const std::array<long, 3>& n,
                                         const Geometry& g, const Eigen::Vector3d& seed, double spacing_m) {
  const auto index = [&](long i, long j, long k) { return std::size_t((k * n[1] + j) * n[0] + i); };
  std::size_t start = 0;
  for (std::size_t p = 1; p < lattice.size(); ++p)
    if ((lattice[p] - seed).squaredNorm() < (lattice[start] - seed).squaredNorm()) start = p;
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
      if (reached[q] || g.blocked(lattice[p], lattice[q])) continue;
      reached[q] = 1;
      front.push_back(q);
    }
  }
  std::vector<Eigen::Vector3d> kept;
  for (std::size_t p = 0; p < lattice.size(); ++p)
    if (reached[p] && !near_wall(g, lattice[p], 0.5 * spacing_m * (1 - 1e-9))) kept.push_back(lattice[p]);
  return kept;
}

}  // namespace

std::vector<Eigen::Vector3d> bed_lattice(const json& bed, const Geometry& g, const std::string& source) {
  const double spacing = bed["spacing_m"];
  const Eigen::Vector3d lower = json_vector3(bed["min_m"]);
  std::array<long, 3> counts{};
  for (int a = 0; a < 3; ++a) counts[std::size_t(a)] = bed["counts"][a].get<long>();
  for (int a = 0; a < 3; ++a) {
    const double top = lower[a] + double(counts[std::size_t(a)]) * spacing;
    if (lower[a] < g.domain_min_m[a] - 1e-3 * spacing || top > g.domain_max_m[a] + 1e-3 * spacing)
      throw InputError(fmt::format("{}: /bed: expected the lattice inside the domain, found it spanning {} to {} m on "
                                   "axis {} (domain {} to {} m)",
                                   source, lower[a], top, a, g.domain_min_m[a], g.domain_max_m[a]));
  }
  // 2-D (docs/model.md section 9): one layer of particles on the mid-plane y, each standing
  // for the domain's whole depth.
  if (g.dimensions == 2 && counts[1] != 1)
    throw InputError(fmt::format("{}: /bed/counts/1: expected 1 with \"dimensions\": 2 (one layer in the plane x-z, "
                                 "standing for the whole depth), found {}",
                                 source, counts[1]));
  std::vector<Eigen::Vector3d> positions;
  positions.reserve(std::size_t(counts[0] * counts[1] * counts[2]));
  for (long k = 0; k < counts[2]; ++k)
    for (long j = 0; j < counts[1]; ++j)
      for (long i = 0; i < counts[0]; ++i)
        positions.push_back(lower + spacing * Eigen::Vector3d(double(i) + 0.5, double(j) + 0.5, double(k) + 0.5));
  if (g.dimensions == 2)
    for (auto& x : positions) x[1] = 0.5 * (g.domain_min_m[1] + g.domain_max_m[1]);
  if (bed.contains("fill_from_m")) {
    positions = filled_from(positions, counts, g, json_vector3(bed["fill_from_m"]), spacing);
    if (positions.empty())
      throw InputError(fmt::format("{}: /bed/fill_from_m: expected a seed point from which the lattice can be "
                                   "reached, found every point cut off",
                                   source));
  }
  return positions;
}

}  // namespace grainflow
