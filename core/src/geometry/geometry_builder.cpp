#include "geometry_builder.hpp"

#include "case.hpp"
#include "input_error.hpp"
#include "json_schema.hpp"
#include "json_vector.hpp"

#include <fmt/format.h>

#include <cmath>

namespace grainflow {

using nlohmann::json;
using Eigen::Vector3d;

namespace {

constexpr const char* kAxisNames = "xyz";


/// A unit vector, with components that are zero to round-off made exactly zero, so that an
/// axis-aligned direction is exactly +-1 along its axis (mirrors then give the same bits as
/// a sign flip).
Vector3d snapped_unit(Vector3d v) {
  v.normalize();
  int nonzero = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(v[a]) < 1e-14) v[a] = 0;
    nonzero += v[a] != 0 ? 1 : 0;
  }
  if (nonzero == 1)
    for (int a = 0; a < 3; ++a)
      if (v[a] != 0) v[a] = v[a] > 0 ? 1.0 : -1.0;
  return v;
}

PatchType patch_type(const std::string& s) {
  if (s == "symmetry") return PatchType::symmetry;
  if (s == "open") return PatchType::open;
  if (s == "periodic") return PatchType::periodic;
  return PatchType::wall;
}

class Builder {
 public:
  Builder(int dimensions, std::string source) : source_(std::move(source)) { g_.dimensions = dimensions; }

  Geometry build(const json& section) {
    read_domain(section.at("domain"));
    read_faces(section.at("faces"));
    const json& patches = section.at("patches");
    for (std::size_t k = 0; k < patches.size(); ++k) read_patch(patches[k], "/geometry/patches/" + std::to_string(k));
    generate_hopper_bottom(section.at("hopper_bottom"));
    g_.removed.assign(g_.patches.size(), false);
    return std::move(g_);
  }

 private:
  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    throw InputError(fmt::format("{}: {}: {}", source_, path, message));
  }

  void read_domain(const json& domain) {
    g_.domain_min_m = json_vector3(domain.at("min_m"));
    g_.domain_max_m = json_vector3(domain.at("max_m"));
    for (int a = 0; a < 3; ++a)
      if (!(g_.domain_max_m[a] > g_.domain_min_m[a]))
        fail(fmt::format("/geometry/domain/max_m/{}", a),
             fmt::format("expected a coordinate above min_m ({} m), found {} m", g_.domain_min_m[a],
                         g_.domain_max_m[a]));
    tolerance_m_ = 1e-9 * (g_.domain_max_m - g_.domain_min_m).maxCoeff();
  }

  void read_faces(const json& faces) {
    for (int f = 0; f < 6; ++f) {
      const int axis = f / 2, side = f % 2;
      Patch p;
      p.name = Geometry::face_names[std::size_t(f)];
      p.type = patch_type(faces.at(p.name).get<std::string>());
      p.axis = axis;
      p.face = f;
      p.normal = Vector3d::Zero();
      p.normal[axis] = side == 0 ? 1.0 : -1.0;
      p.offset_m = side == 0 ? g_.domain_min_m[axis] : -g_.domain_max_m[axis];
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const double plane = side == 0 ? g_.domain_min_m[axis] : g_.domain_max_m[axis];
      for (const auto& [cu, cv] : {std::pair{0, 0}, {1, 0}, {1, 1}, {0, 1}}) {
        Vector3d corner;
        corner[axis] = plane;
        corner[u] = cu ? g_.domain_max_m[u] : g_.domain_min_m[u];
        corner[v] = cv ? g_.domain_max_m[v] : g_.domain_min_m[v];
        p.vertices_m.push_back(corner);
      }
      if (side == 1) std::reverse(p.vertices_m.begin(), p.vertices_m.end());  // counter-clockwise about the normal
      finish_edges(p);
      g_.patches.push_back(std::move(p));
    }
    for (int a = 0; a < 3; ++a) {
      const bool lo = g_.patches[std::size_t(2 * a)].type == PatchType::periodic;
      const bool hi = g_.patches[std::size_t(2 * a + 1)].type == PatchType::periodic;
      if (lo != hi)
        fail(std::string("/geometry/faces/") + Geometry::face_names[std::size_t(2 * a + (lo ? 1 : 0))],
             fmt::format("expected \"periodic\" like {}, found \"{}\"",
                         Geometry::face_names[std::size_t(2 * a + (lo ? 0 : 1))],
                         patch_type_name(g_.patches[std::size_t(2 * a + (lo ? 1 : 0))].type)));
      g_.periodic[std::size_t(a)] = lo;
    }
  }

  void read_patch(const json& q, const std::string& path) {
    const bool rectangle = q.contains("min_m") || q.contains("max_m");
    const bool polygon = q.contains("vertices_m");
    if (rectangle == polygon)
      fail(path, std::string("expected either \"min_m\" and \"max_m\" (an axis-aligned rectangle) or \"vertices_m\" "
                             "(a convex polygon), found ") + (rectangle ? "both" : "neither"));
    const std::string name = q.at("name");
    const PatchType type = patch_type(q.at("type").get<std::string>());
    const bool removable = q.at("removable");
    if (polygon) {
      std::vector<Vector3d> corners;
      for (const auto& v : q.at("vertices_m")) corners.push_back(json_vector3(v));
      add_polygon(name, type, corners, removable, path);
    } else {
      if (!q.contains("min_m") || !q.contains("max_m"))
        fail(path, fmt::format("expected both \"min_m\" and \"max_m\" for a rectangle, found only \"{}\"",
                               q.contains("min_m") ? "min_m" : "max_m"));
      add_rectangle(name, type, json_vector3(q.at("min_m")), json_vector3(q.at("max_m")), removable, path);
    }
  }

  /// An axis-aligned rectangle, flat along exactly one axis (its normal, +axis).
  void add_rectangle(const std::string& name, PatchType type, const Vector3d& lo, const Vector3d& hi, bool removable,
                     const std::string& path) {
    int flat = 0, axis = 2;
    for (int a = 0; a < 3; ++a) {
      if (lo[a] == hi[a]) {
        ++flat;
        axis = a;
      } else if (lo[a] > hi[a]) {
        fail(path + "/max_m", fmt::format("expected max_m >= min_m on every axis, found {} from {} to {} m",
                                          kAxisNames[a], lo[a], hi[a]));
      }
    }
    if (flat != 1)
      fail(path, fmt::format("expected min_m and max_m equal on exactly one axis (the rectangle's normal), found {} "
                             "such axes",
                             flat));
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    std::vector<Vector3d> corners;
    for (const auto& [cu, cv] : {std::pair{0, 0}, {1, 0}, {1, 1}, {0, 1}}) {
      Vector3d c;
      c[axis] = lo[axis];
      c[u] = cu ? hi[u] : lo[u];
      c[v] = cv ? hi[v] : lo[v];
      corners.push_back(c);
    }
    add_polygon(name, type, corners, removable, path);
  }

  void add_polygon(const std::string& name, PatchType type, const std::vector<Vector3d>& corners, bool removable,
                   const std::string& path) {
    if (g_.find(name) >= 0)
      fail(path + "/name", fmt::format("expected a name no other patch or face has, found \"{}\" again", name));
    Patch p;
    p.name = name;
    p.type = type;
    p.removable = removable;
    p.vertices_m = corners;
    // Newell's normal: its length is twice the area, its direction follows the corners' order.
    Vector3d newell = Vector3d::Zero();
    for (std::size_t k = 0; k < corners.size(); ++k) newell += corners[k].cross(corners[(k + 1) % corners.size()]);
    const double size = (g_.domain_max_m - g_.domain_min_m).maxCoeff();
    if (!(newell.norm() > 1e-12 * size * size))
      fail(path, "expected a polygon of non-zero area, found its corners on one line");
    p.normal = snapped_unit(newell);
    for (int a = 0; a < 3; ++a)
      if (std::abs(std::abs(p.normal[a]) - 1) == 0) p.axis = a;
    p.offset_m = p.axis >= 0 ? p.normal[p.axis] * corners[0][p.axis] : p.normal.dot(corners[0]);
    for (std::size_t k = 0; k < corners.size(); ++k) {
      const double off = p.signed_distance_m(corners[k]);
      if (std::abs(off) > tolerance_m_)
        fail(path, fmt::format("expected the corners in one plane, found corner {} {:.3g} m off the plane of the "
                               "first three",
                               k, off));
      for (int a = 0; a < 3; ++a)
        if (corners[k][a] < g_.domain_min_m[a] - tolerance_m_ || corners[k][a] > g_.domain_max_m[a] + tolerance_m_)
          fail(path, fmt::format("expected the patch inside the domain ({} to {} m along {}), found a corner at {} m",
                                 g_.domain_min_m[a], g_.domain_max_m[a], kAxisNames[a], corners[k][a]));
    }
    if (p.axis >= 0) {
      const double at = corners[0][p.axis];
      if (!(at > g_.domain_min_m[p.axis] && at < g_.domain_max_m[p.axis]))
        fail(path, fmt::format("expected the patch strictly inside the domain along its normal ({} to {} m along {}), "
                               "found it at {} m: the domain's faces are in geometry.faces",
                               g_.domain_min_m[p.axis], g_.domain_max_m[p.axis], kAxisNames[p.axis], at));
    }
    finish_edges(p);
    for (std::size_t k = 0; k < corners.size(); ++k)
      for (std::size_t m = 0; m < corners.size(); ++m)
        if (p.edge_normals[k].dot(corners[m]) - p.edge_offsets_m[k] < -tolerance_m_)
          fail(path, fmt::format("expected a convex polygon, found corner {} outside edge {} (split it into convex "
                                 "patches)",
                                 m, k));
    g_.patches.push_back(std::move(p));
  }

  /// Edge normals (into the polygon, in its plane), offsets, and the edges sealed to a face.
  void finish_edges(Patch& p) const {
    const std::size_t n = p.vertices_m.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Vector3d& a = p.vertices_m[k];
      const Vector3d& b = p.vertices_m[(k + 1) % n];
      const Vector3d inward = snapped_unit(p.normal.cross(b - a));
      p.edge_normals.push_back(inward);
      int axis = -1;
      for (int c = 0; c < 3; ++c)
        if (inward[c] == 1 || inward[c] == -1) axis = c;
      p.edge_offsets_m.push_back(axis >= 0 ? inward[axis] * a[axis] : inward.dot(a));
      bool sealed = false;
      for (int c = 0; c < 3; ++c)
        for (double plane : {g_.domain_min_m[c], g_.domain_max_m[c]})
          sealed = sealed || (std::abs(a[c] - plane) <= tolerance_m_ && std::abs(b[c] - plane) <= tolerance_m_);
      p.edge_sealed.push_back(sealed);
    }
  }

  /// The flat-bottomed hopper of the paper (or a wedge hopper): walls from the side walls to
  /// a central slit along x at height_m, across the whole depth, and the slit as a gate.
  void generate_hopper_bottom(const json& h) {
    if (!h.at("enabled").get<bool>()) return;
    const std::string path = "/geometry/hopper_bottom";
    const double z = h.at("height_m"), width = h.at("slit_width_m"), centre = h.at("slit_centre_x_m");
    const double angle_deg = h.at("wall_angle_from_vertical_deg");
    const Vector3d& lo = g_.domain_min_m;
    const Vector3d& hi = g_.domain_max_m;
    const double x0 = centre - 0.5 * width, x1 = centre + 0.5 * width;
    if (!(x0 > lo[0] && x1 < hi[0]))
      fail(path + "/slit_width_m", fmt::format("expected the slit inside the domain ({} to {} m in x), found it from "
                                               "{} to {} m",
                                               lo[0], hi[0], x0, x1));
    if (!(z > lo[2] && z < hi[2]))
      fail(path + "/height_m",
           fmt::format("expected a height inside the domain ({} to {} m), found {} m", lo[2], hi[2], z));
    if (angle_deg == 90) {
      add_rectangle("hopper_bottom_left", PatchType::wall, {lo[0], lo[1], z}, {x0, hi[1], z}, false, path);
      add_rectangle("slit", PatchType::wall, {x0, lo[1], z}, {x1, hi[1], z}, true, path);
      add_rectangle("hopper_bottom_right", PatchType::wall, {x1, lo[1], z}, {hi[0], hi[1], z}, false, path);
      return;
    }
    // Inclined walls rise from the slit's edges to the side walls (or to the top).
    const double slope = std::tan(angle_deg * M_PI / 180.0);  // horizontal run per unit rise
    const auto wall = [&](const char* name, double from_x, double to_x) {
      double top = z + std::abs(to_x - from_x) / slope;
      if (top > hi[2]) {
        top = hi[2];
        to_x = from_x + (to_x > from_x ? 1 : -1) * (hi[2] - z) * slope;
      }
      add_polygon(name, PatchType::wall,
                  {{from_x, lo[1], z}, {to_x, lo[1], top}, {to_x, hi[1], top}, {from_x, hi[1], z}}, false, path);
    };
    wall("hopper_bottom_left", x0, lo[0]);
    add_rectangle("slit", PatchType::wall, {x0, lo[1], z}, {x1, hi[1], z}, true, path);
    wall("hopper_bottom_right", x1, hi[0]);
  }

  Geometry g_;
  std::string source_;
  double tolerance_m_ = 0;
};

}  // namespace

Geometry build_geometry(const json& section, int dimensions, const std::string& source) {
  return Builder(dimensions, source).build(section);
}

Geometry geometry_from_json(const json& section, int dimensions) {
  const ValidationContext context{"geometry", nullptr};
  const json resolved = validate_json(case_schema()["properties"]["geometry"], section, "/geometry", context);
  return build_geometry(resolved, dimensions, "geometry");
}

std::string describe_geometry(const Geometry& g) {
  std::string text;
  for (std::size_t k = 0; k < g.patches.size(); ++k) {
    const Patch& p = g.patches[k];
    if (!text.empty()) text += "; ";
    text += fmt::format("{} {}", p.name, patch_type_name(p.type));
    if (p.face < 0)
      text += fmt::format(" ({}{} m2{})", p.axis >= 0 ? std::string("normal ") + kAxisNames[p.axis] : "inclined",
                          fmt::format(", {:.4g}", p.area_m2()), p.removable ? ", removable" : "");
  }
  return text;
}

}  // namespace grainflow
