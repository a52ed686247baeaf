#pragma once
// grainflow plugin SDK: the case's geometry, the one description of the apparatus that every
// model sees (ModelContext::geometry).
//
// The core reads the case's "geometry" section once: the domain box, its six faces and the
// named patches inside it (rectangles and convex polygons at any orientation, and what the
// generators such as hopper_bottom produce). Every patch has a name and a type; a model
// chooses its own treatment per patch name (mirror ghosts and wall friction for the grains,
// no-slip or slip for the air), by default the one its type implies, and never declares
// coordinates of its own. Events remove patches (a gate opening); a removed patch is gone
// for every model at once.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace grainflow {

/// What a patch is. Each model maps the type to a treatment of its own unless its
/// parameters name another for that patch (docs/cases.md, "geometry").
enum class PatchType {
  wall,      ///< solid: the grains are mirrored and feel wall friction; the air sticks to it
  symmetry,  ///< a plane of symmetry: mirrored, no friction; the air slips along it
  open,      ///< nothing there: grains leave, the air is at ambient pressure
  periodic,  ///< a face of the domain joined to the opposite face (both faces periodic)
};

constexpr const char* patch_type_name(PatchType type) {
  switch (type) {
    case PatchType::wall: return "wall";
    case PatchType::symmetry: return "symmetry";
    case PatchType::open: return "open";
    case PatchType::periodic: return "periodic";
  }
  return "unknown";
}

/// A flat convex polygon: one face of the domain, or a wall inside it.
struct Patch {
  std::string name;
  PatchType type = PatchType::wall;
  /// The plane n . x = offset_m that holds the patch; n has unit length. A face of the
  /// domain has n pointing into the domain.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0;
  /// Corners in order around the polygon.
  std::vector<Eigen::Vector3d> vertices_m;
  /// Per edge k (corner k to corner k + 1): the unit normal in the patch's plane pointing
  /// into the polygon and its offset, so that a point x lies inside the edge when
  /// edge_normals[k] . x - edge_offsets_m[k] >= 0.
  std::vector<Eigen::Vector3d> edge_normals;
  std::vector<double> edge_offsets_m;
  /// Whether edge k lies on a face of the domain: the patch is sealed to that face and
  /// counts as extending beyond it, so that nothing slips through the corner.
  std::vector<bool> edge_sealed;
  int axis = -1;  ///< 0, 1 or 2 where the normal is along that axis; -1 for an inclined patch
  int face = -1;  ///< 0-5 for the faces x_min, x_max, y_min, y_max, z_min, z_max; -1 inside
  bool removable = false;  ///< a gate: an event may remove it

  /// Signed distance of x from the plane, positive on the side the normal points to [m].
  double signed_distance_m(const Eigen::Vector3d& x) const { return normal.dot(x) - offset_m; }
  /// The coordinate of an axis-aligned patch's plane along its axis [m].
  double plane_coordinate_m() const { return normal[axis] * offset_m; }
  /// The mirror image of x across the plane (for an axis-aligned patch 2 c - x along the
  /// axis, exactly).
  Eigen::Vector3d mirror(const Eigen::Vector3d& x) const {
    if (axis < 0) return x - 2 * signed_distance_m(x) * normal;
    Eigen::Vector3d m = x;
    m[axis] = 2 * plane_coordinate_m() - x[axis];
    return m;
  }
  /// Whether x, projected along the normal, falls on the patch (its edges included, and
  /// everything beyond a sealed edge).
  bool covers(const Eigen::Vector3d& x) const {
    for (std::size_t k = 0; k < edge_normals.size(); ++k)
      if (!edge_sealed[k] && edge_normals[k].dot(x) - edge_offsets_m[k] < 0) return false;
    return true;
  }
  /// Whether x, projected along the normal, lies within `margin_m` of the patch.
  bool covers_within(const Eigen::Vector3d& x, double margin_m) const {
    for (std::size_t k = 0; k < edge_normals.size(); ++k)
      if (!edge_sealed[k] && edge_normals[k].dot(x) - edge_offsets_m[k] < -margin_m) return false;
    return true;
  }
  /// Whether the straight path from a to b passes through the patch: a and b strictly on
  /// opposite sides of its plane (a point on the plane counts on neither) and the crossing
  /// point on the patch.
  bool crossed_by(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    const double da = signed_distance_m(a), db = signed_distance_m(b);
    if (da * db >= 0) return false;
    const double t = da / (da - db);
    return covers(a + t * (b - a));
  }
  /// Area of the polygon [m^2].
  double area_m2() const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < vertices_m.size(); ++k)
      sum += vertices_m[k].cross(vertices_m[(k + 1) % vertices_m.size()]);
    return 0.5 * std::abs(sum.dot(normal));
  }
};

/// The domain box, its periodicity and every patch. The six faces come first, in the
/// order x_min, x_max, y_min, y_max, z_min, z_max, then the case's patches in its order.
struct Geometry {
  Eigen::Vector3d domain_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d domain_max_m = Eigen::Vector3d::Zero();
  std::array<bool, 3> periodic{};  ///< along x, y, z: the faces of that axis are joined
  int dimensions = 3;              ///< 3, or 2: the plane x-z, nothing varies along y
  std::vector<Patch> patches;
  std::vector<bool> removed;       ///< per patch: taken away by an event

  static constexpr std::array<const char*, 6> face_names = {"x_min", "x_max", "y_min", "y_max", "z_min", "z_max"};

  /// Index of the patch called `name`, or -1.
  int find(std::string_view name) const {
    for (std::size_t k = 0; k < patches.size(); ++k)
      if (patches[k].name == name) return int(k);
    return -1;
  }
  bool active(std::size_t k) const { return !removed[k]; }
  /// The patches' names, comma-separated, for messages ("x_min, x_max, ..., slit").
  std::string names() const {
    std::string list;
    for (const Patch& p : patches) list += (list.empty() ? "" : ", ") + p.name;
    return list;
  }
  /// The face patch of axis a, side 0 (min) or 1 (max).
  const Patch& face(int axis, int side) const { return patches[std::size_t(2 * axis + side)]; }
  /// Whether the straight path from a to b passes through an active patch inside the domain.
  bool blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    for (std::size_t k = 6; k < patches.size(); ++k)
      if (!removed[k] && patches[k].type != PatchType::open && patches[k].crossed_by(a, b)) return true;
    return false;
  }
};

}  // namespace grainflow
