// Plugin "mirror_walls": the boundary treatment of the paper's section 3.
//
// Each face of the domain box is a solid wall, a free boundary, periodic or open. Solid
// walls and free boundaries carry a layer of mirror-image ghost particles whose normal
// velocity is reversed: at a solid wall everything else is copied (section 3); a free
// boundary is a plane of symmetry, its images carry the mirrored stress too, so that it
// exerts no tangential traction and no friction. Periodic faces carry translated copies. Inside the domain, plates
// (axis-aligned rectangles, solid on both faces, e.g. the hopper bottom and its slit gate)
// mirror the particles on each side; a plate hides particles on one side from those on
// the other. Wall friction (section 3): within h of a solid wall, while
// |tau_tn / tau_nn| < wall_friction, the wall-parallel velocity is multiplied by
// friction_velocity_factor every step. No particle passes through a solid wall, a free
// boundary or a plate: one that crossed in a step is put back at its mirror point with
// no normal velocity. In 2-D (the plane x-z) the front and rear faces are left out.

#include <grainflow/boundary.hpp>
#include <grainflow/plugin.hpp>

#include <Eigen/Core>
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace {

using grainflow::ParameterError;
using Eigen::Vector3d;

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "faces": {"type": "object", "description": "Treatment of each face of the domain box.", "properties": {
      "x_min": {"type": "string", "enum": ["solid", "free", "periodic", "open"], "default": "solid", "description": "Face x = domain min."},
      "x_max": {"type": "string", "enum": ["solid", "free", "periodic", "open"], "default": "solid", "description": "Face x = domain max."},
      "y_min": {"type": "string", "enum": ["solid", "free", "periodic", "open"], "default": "free", "description": "Face y = domain min (front)."},
      "y_max": {"type": "string", "enum": ["solid", "free", "periodic", "open"], "default": "free", "description": "Face y = domain max (rear)."},
      "z_min": {"type": "string", "enum": ["solid", "free", "periodic", "open"], "default": "solid", "description": "Face z = domain min (floor)."},
      "z_max": {"type": "string", "enum": ["solid", "free", "periodic", "open"], "default": "open", "description": "Face z = domain max (top)."}
    }},
    "plates": {"type": "array", "default": [], "description": "Solid rectangles inside the domain, both faces walls.",
      "items": {"type": "object", "required": ["name", "min_m", "max_m"], "properties": {
        "name": {"type": "string", "description": "Name, used by events that remove the plate."},
        "min_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
          "description": "Lower corner; equal to max_m along the plate's normal axis."},
        "max_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
          "description": "Upper corner."},
        "removable": {"type": "boolean", "default": false, "description": "A gate: an event may remove it."}
      }}},
    "hopper_bottom": {"type": "object", "description": "Shorthand for a flat hopper bottom with a central slit: plates hopper_bottom_left, slit (removable) and hopper_bottom_right across the whole depth.",
      "properties": {
        "enabled": {"type": "boolean", "default": false, "description": "Add the hopper bottom."},
        "height_m": {"type": "number", "unit": "m", "default": 0.1, "exclusiveMinimum": 0, "description": "z of the bottom plate (paper: 100 mm)."},
        "slit_width_m": {"type": "number", "unit": "m", "default": 0.04, "exclusiveMinimum": 0, "description": "Width of the slit along x (not given by the paper; model-notes: 40 mm)."},
        "slit_centre_x_m": {"type": "number", "unit": "m", "default": 0.05, "description": "x of the slit's centre line."}
      }},
    "wall_friction": {"type": "number", "unit": "1", "default": 0.3, "minimum": 0,
      "description": "mu_w: grains stick while |tau_tn/tau_nn| < mu_w within h of a solid wall (section 3)."},
    "friction_velocity_factor": {"type": "number", "unit": "1", "default": 0.95, "minimum": 0, "maximum": 1,
      "description": "Factor on the wall-parallel velocity of a sticking particle, every step (section 3: 0.95)."},
    "ghost_stress": {"type": "string", "enum": ["copy", "mirror"], "default": "copy",
      "description": "Ghosts of solid walls copy the source's stress (section 3) or carry its mirror image (tangential traction cancels); those of free boundaries always carry the mirror image."}
  }
})json";

enum class FaceType { solid, free, periodic, open };

FaceType face_type(const std::string& s) {
  if (s == "solid") return FaceType::solid;
  if (s == "free") return FaceType::free;
  if (s == "periodic") return FaceType::periodic;
  return FaceType::open;
}

struct Plate {
  std::string name;
  int axis = 2;            ///< normal axis
  double position_m = 0;   ///< coordinate of the plate along its normal
  Vector3d min_m, max_m;   ///< extent (equal along the normal)
  Vector3d covered_min_m, covered_max_m;  ///< the extent, infinite beyond edges sealed to a domain face
  bool removable = false;
  bool removed = false;

  /// Whether the projection of p along the normal falls on the plate.
  bool covers(const Vector3d& p) const {
    for (int a = 0; a < 3; ++a)
      if (a != axis && (p[a] < covered_min_m[a] || p[a] > covered_max_m[a])) return false;
    return true;
  }
};

/// One way of imaging a particle along one axis.
struct AxisImage {
  double sign = 1, offset = 0, velocity_sign = 1;
  bool wall = false;   ///< a wall or free boundary (force counted), not a periodic copy
  int plate = -1;      ///< index of the plate it mirrors across
  bool symmetry = false;  ///< a free boundary: the image carries the mirrored stress
};

class MirrorWalls final : public grainflow::Boundary {
 public:
  MirrorWalls(const grainflow::ModelContext& context, const nlohmann::json& p)
      : lower_(context.domain_min_m), upper_(context.domain_max_m) {
    static const char* names[6] = {"x_min", "x_max", "y_min", "y_max", "z_min", "z_max"};
    for (int f = 0; f < 6; ++f) faces_[f] = face_type(p.at("faces").at(names[f]).get<std::string>());
    for (int a = 0; a < 3; ++a) {
      const bool lo = faces_[2 * a] == FaceType::periodic, hi = faces_[2 * a + 1] == FaceType::periodic;
      if (lo != hi)
        throw ParameterError(std::string("/faces/") + names[2 * a + (lo ? 1 : 0)],
                             fmt::format("expected \"periodic\" like {}, found \"{}\"", names[2 * a + (lo ? 0 : 1)],
                                         p["faces"][names[2 * a + (lo ? 1 : 0)]].get<std::string>()));
    }
    if (context.dimensions == 2) {
      // The plane x-z: nothing varies along y, so the front and rear faces have no ghosts,
      // no friction and nothing to keep out.
      if (faces_[2] == FaceType::solid || faces_[3] == FaceType::solid)
        context.log_warning("mirror_walls: in 2-D the solid front and rear faces are left out (their friction "
                            "has no place in the plane x-z)");
      faces_[2] = faces_[3] = FaceType::open;
    }
    nlohmann::json plates = p.at("plates");
    const auto& bottom = p.at("hopper_bottom");
    if (bottom.at("enabled").get<bool>()) {
      const double z = bottom.at("height_m"), width = bottom.at("slit_width_m"), centre = bottom.at("slit_centre_x_m");
      const double x0 = centre - 0.5 * width, x1 = centre + 0.5 * width;
      if (!(x0 > lower_[0] && x1 < upper_[0]))
        throw ParameterError("/hopper_bottom/slit_width_m",
                             fmt::format("expected the slit inside the domain ({} to {} m in x), found it from {} to {} m",
                                         lower_[0], upper_[0], x0, x1));
      const auto plate = [&](const char* name, double from, double to, bool removable) {
        plates.push_back({{"name", name},
                          {"min_m", {from, lower_[1], z}},
                          {"max_m", {to, upper_[1], z}},
                          {"removable", removable}});
      };
      plate("hopper_bottom_left", lower_[0], x0, false);
      plate("slit", x0, x1, true);
      plate("hopper_bottom_right", x1, upper_[0], false);
    }
    for (std::size_t k = 0; k < plates.size(); ++k) {
      const auto& q = plates[k];
      const std::string path = "/plates/" + std::to_string(k);
      Plate plate;
      plate.name = q.at("name");
      plate.removable = q.at("removable");
      for (int a = 0; a < 3; ++a) {
        plate.min_m[a] = plate.covered_min_m[a] = q.at("min_m")[a];
        plate.max_m[a] = plate.covered_max_m[a] = q.at("max_m")[a];
      }
      int flat = 0;
      for (int a = 0; a < 3; ++a) {
        if (plate.min_m[a] == plate.max_m[a]) {
          ++flat;
          plate.axis = a;
        } else if (plate.min_m[a] > plate.max_m[a]) {
          throw ParameterError(path + "/max_m", fmt::format("expected max_m >= min_m on every axis, found axis {} "
                                                            "from {} to {} m", a, plate.min_m[a], plate.max_m[a]));
        }
      }
      if (flat != 1)
        throw ParameterError(path, fmt::format("expected min_m and max_m equal on exactly one axis (the plate's "
                                               "normal), found {} such axes", flat));
      plate.position_m = plate.min_m[plate.axis];
      // An edge on a face of the domain is sealed to it: the plate extends beyond that face,
      // so that a particle overshooting the side wall in the step it crosses the plate's
      // plane cannot slip through the corner.
      for (int a = 0; a < 3; ++a) {
        if (a == plate.axis) continue;
        if (plate.min_m[a] <= lower_[a]) plate.covered_min_m[a] = -std::numeric_limits<double>::infinity();
        if (plate.max_m[a] >= upper_[a]) plate.covered_max_m[a] = std::numeric_limits<double>::infinity();
      }
      if (!(plate.position_m > lower_[plate.axis] && plate.position_m < upper_[plate.axis]))
        throw ParameterError(path + "/min_m", fmt::format("expected the plate strictly inside the domain along its "
                                                          "normal ({} to {} m), found {} m; use faces for the box",
                                                          lower_[plate.axis], upper_[plate.axis], plate.position_m));
      for (const auto& other : plates_)
        if (other.name == plate.name)
          throw ParameterError(path + "/name", fmt::format("expected a name unused by other plates, found \"{}\" "
                                                           "twice", plate.name));
      plates_.push_back(plate);
    }
    wall_friction_ = p.at("wall_friction");
    friction_factor_ = p.at("friction_velocity_factor");
    mirror_stress_ = p.at("ghost_stress") == "mirror";
  }

  void make_ghosts(const grainflow::ParticleView& particles, double layer, std::vector<grainflow::GhostImage>& images,
                   std::vector<grainflow::Ghost>& ghosts) const override {
    std::map<std::array<double, 11>, std::uint32_t> image_index;  // image parameters -> index in `images`
    for (std::size_t i = 0; i < particles.count; ++i) {
      const Vector3d x = particles.position(i);
      std::array<std::vector<AxisImage>, 3> options;
      for (int a = 0; a < 3; ++a) {
        options[a].push_back(AxisImage{});  // identity
        add_face_images(a, x, layer, options[a]);
        for (std::size_t k = 0; k < plates_.size(); ++k) {
          const Plate& pl = plates_[k];
          if (pl.removed || pl.axis != a || std::abs(x[a] - pl.position_m) >= layer || !pl.covers(x)) continue;
          options[a].push_back(AxisImage{-1, 2 * pl.position_m, -1, true, int(k)});
        }
      }
      for (std::size_t ox = 0; ox < options[0].size(); ++ox)
        for (std::size_t oy = 0; oy < options[1].size(); ++oy)
          for (std::size_t oz = 0; oz < options[2].size(); ++oz) {
            if (ox == 0 && oy == 0 && oz == 0) continue;
            const AxisImage* parts[3] = {&options[0][ox], &options[1][oy], &options[2][oz]};
            grainflow::GhostImage im;
            int plate = -1;
            bool wall = false, symmetry = false;
            for (int a = 0; a < 3; ++a) {
              im.position_sign[a] = parts[a]->sign;
              im.position_offset_m[a] = parts[a]->offset;
              im.velocity_sign[a] = parts[a]->velocity_sign;
              wall = wall || parts[a]->wall;
              symmetry = symmetry || parts[a]->symmetry;
              if (parts[a]->plate >= 0) plate = parts[a]->plate;
            }
            im.mirror_stress = mirror_stress_ || symmetry;
            im.exerts_wall_force = wall;
            im.tag = plate;
            const std::array<double, 11> key = {im.position_sign[0],      im.position_sign[1],
                                                im.position_sign[2],      im.position_offset_m[0],
                                                im.position_offset_m[1],  im.position_offset_m[2],
                                                im.velocity_sign[0],      im.velocity_sign[1],
                                                im.velocity_sign[2],      double(plate),
                                                im.mirror_stress ? 1.0 : 0.0};
            auto it = image_index.find(key);
            if (it == image_index.end()) {
              it = image_index.emplace(key, std::uint32_t(images.size())).first;
              images.push_back(im);
            }
            ghosts.push_back(grainflow::Ghost{std::uint32_t(i), it->second});
          }
    }
  }

  bool filters_pairs() const override {
    for (const auto& p : plates_)
      if (!p.removed) return true;
    return false;
  }

  bool near_interior_wall(const Vector3d& point, double distance_m) const override {
    for (const auto& p : plates_) {
      if (p.removed || std::abs(point[p.axis] - p.position_m) >= distance_m) continue;
      bool over = true;
      for (int a = 0; a < 3; ++a)
        if (a != p.axis && (point[a] < p.covered_min_m[a] - distance_m || point[a] > p.covered_max_m[a] + distance_m))
          over = false;
      if (over) return true;
    }
    return false;
  }

  bool pair_visible(const Vector3d& a, const Vector3d& b) const override {
    for (const auto& p : plates_) {
      if (p.removed) continue;
      const double da = a[p.axis] - p.position_m, db = b[p.axis] - p.position_m;
      if (da * db >= 0) continue;  // same side (or on the plane)
      const double t = da / (da - db);
      if (p.covers(a + t * (b - a))) return false;
    }
    return true;
  }

  bool ghost_visible(const grainflow::GhostImage& image, const Vector3d& source, const Vector3d& particle) const override {
    // A mirror image stands for its source's side of the wall: the particle must be on that
    // side of the plate the image mirrors across, and see the source (translations applied).
    if (image.tag >= 0) {
      const Plate& p = plates_[std::size_t(image.tag)];
      if ((source[p.axis] - p.position_m) * (particle[p.axis] - p.position_m) <= 0) return false;
    }
    Vector3d anchor = source;
    for (int a = 0; a < 3; ++a)
      if (image.position_sign[a] > 0) anchor[a] += image.position_offset_m[a];
    return pair_visible(anchor, particle);
  }

  void wrap_periodic(grainflow::ParticleView& v) const override {
    for (int a = 0; a < 3; ++a) {
      if (faces_[2 * a] != FaceType::periodic) continue;
      const double length = upper_[a] - lower_[a];
      for (std::size_t i = 0; i < v.count; ++i) {
        double shift = 0;
        if (v.position_m[a][i] < lower_[a]) shift = length;
        if (v.position_m[a][i] >= upper_[a]) shift = -length;
        v.position_m[a][i] += shift;
        v.reference_position_m[a][i] += shift;
      }
    }
  }

  grainflow::BoundaryStepReport after_step(grainflow::ParticleView& v) const override {
    grainflow::BoundaryStepReport report;
    for (std::size_t i = 0; i < v.count; ++i) {
      if (keep_out_of_walls(v, i)) ++report.reflected;
      if (apply_wall_friction(v, i)) ++report.damped;
    }
    return report;
  }

  std::vector<std::string> removable_walls() const override {
    std::vector<std::string> names;
    for (const auto& p : plates_)
      if (p.removable) names.push_back(p.name);
    return names;
  }

  void remove_wall(const std::string& name) override {
    for (auto& p : plates_)
      if (p.name == name && p.removable) {
        p.removed = true;
        return;
      }
    throw std::invalid_argument("mirror_walls: no removable plate named \"" + name + "\"");
  }

  bool wall_rectangle(const std::string& name, Vector3d& min_m, Vector3d& max_m) const override {
    for (const auto& p : plates_)
      if (p.name == name) {
        min_m = p.min_m;
        max_m = p.max_m;
        return true;
      }
    return false;
  }

 private:
  void add_face_images(int a, const Vector3d& x, double layer, std::vector<AxisImage>& out) const {
    const double length = upper_[a] - lower_[a];
    for (int side = 0; side < 2; ++side) {
      const double face = side == 0 ? lower_[a] : upper_[a];
      const FaceType type = faces_[2 * a + side];
      if (std::abs(x[a] - face) >= layer) continue;
      if (type == FaceType::solid) out.push_back(AxisImage{-1, 2 * face, -1, true, -1});
      else if (type == FaceType::free) out.push_back(AxisImage{-1, 2 * face, -1, true, -1, true});
      else if (type == FaceType::periodic) out.push_back(AxisImage{1, side == 0 ? length : -length, 1, false, -1});
    }
  }

  /// Puts a particle that crossed a wall in this step back at its mirror point.
  bool keep_out_of_walls(grainflow::ParticleView& v, std::size_t i) const {
    bool moved = false;
    for (int a = 0; a < 3; ++a) {
      for (int side = 0; side < 2; ++side) {
        const FaceType type = faces_[2 * a + side];
        if (type != FaceType::solid && type != FaceType::free) continue;
        const double face = side == 0 ? lower_[a] : upper_[a];
        const double outside = side == 0 ? face - v.position_m[a][i] : v.position_m[a][i] - face;
        if (outside > 0) {
          v.position_m[a][i] = 2 * face - v.position_m[a][i];
          v.velocity_m_per_s[a][i] = 0;
          moved = true;
        }
      }
    }
    for (const auto& p : plates_) {
      if (p.removed) continue;
      const int a = p.axis;
      const double before = v.previous_position_m[a][i] - p.position_m, after = v.position_m[a][i] - p.position_m;
      if (before * after >= 0 || before == 0) continue;
      Vector3d start(v.previous_position_m[0][i], v.previous_position_m[1][i], v.previous_position_m[2][i]);
      const Vector3d end = v.position(i);
      if (!p.covers(start + before / (before - after) * (end - start))) continue;
      v.position_m[a][i] = 2 * p.position_m - v.position_m[a][i];
      v.velocity_m_per_s[a][i] = 0;
      moved = true;
    }
    return moved;
  }

  /// Section 3's wall friction on one particle, for each solid wall within h of it.
  bool apply_wall_friction(grainflow::ParticleView& v, std::size_t i) const {
    const Vector3d x = v.position(i);
    const double h = v.smoothing_length_m[i];
    bool damped = false;
    const auto stick = [&](int axis, double inward_sign) {
      Vector3d n = Vector3d::Zero();
      n[axis] = inward_sign;
      const Vector3d traction = v.stress(i) * n;
      const double normal = n.dot(traction);
      if (!(normal < 0)) return;  // no compression against the wall: no friction
      const double tangential = (traction - normal * n).norm();
      if (tangential >= wall_friction_ * std::abs(normal)) return;  // sliding
      for (int a = 0; a < 3; ++a)
        if (a != axis) v.velocity_m_per_s[a][i] *= friction_factor_;
      damped = true;
    };
    for (int a = 0; a < 3; ++a) {
      if (faces_[2 * a] == FaceType::solid && x[a] - lower_[a] < h) stick(a, 1.0);
      if (faces_[2 * a + 1] == FaceType::solid && upper_[a] - x[a] < h) stick(a, -1.0);
    }
    for (const auto& p : plates_) {
      if (p.removed || std::abs(x[p.axis] - p.position_m) >= h || !p.covers(x)) continue;
      stick(p.axis, x[p.axis] > p.position_m ? 1.0 : -1.0);
    }
    return damped;
  }

  Vector3d lower_, upper_;
  std::array<FaceType, 6> faces_{};
  std::vector<Plate> plates_;
  double wall_friction_ = 0.3, friction_factor_ = 0.95;
  bool mirror_stress_ = false;
};

}  // namespace

GRAINFLOW_PLUGIN(MirrorWalls, "mirror_walls", "1.0.0",
                 "Mirror ghost particles at walls and free boundaries, periodic faces, plates, wall friction (section 3)",
                 kSchema)
