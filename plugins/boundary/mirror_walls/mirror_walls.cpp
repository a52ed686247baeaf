// Plugin "mirror_walls": the boundary treatment of the paper's section 3, on the case's
// geometry (ModelContext::geometry).
//
// Each patch of the geometry (the domain's six faces and the patches inside it) gets a
// treatment, by default the one its type implies:
//   wall      mirror-image ghost particles whose normal velocity is reversed and everything
//             else copied (section 3), and the paper's wall friction;
//   symmetry  mirror ghosts that also carry the mirrored stress, so that the patch exerts no
//             tangential traction and no friction;
//   open      nothing: grains pass or leave.
// Periodic faces (the geometry's) carry translated copies. A patch inside the domain is
// solid on both faces and hides particles on one side from those on the other; it may be
// inclined (a mirror across its plane) as well as axis-aligned. Wall friction, per patch:
//   paper    (section 3) within h of a wall, while |tau_tn / tau_nn| < wall_friction, the
//            wall-parallel velocity is multiplied by friction_velocity_factor every step;
//   coulomb  the wall's shear traction is Coulomb friction and nothing else: its ghosts carry
//            the mirrored stress (no shear of their own) and, within h of the wall, every step
//            the wall-parallel velocity loses up to wall_friction times the normal impulse the
//            wall gave the particle in that step (its ghosts' push, a_wall . n dt, and the
//            reflection of a particle that crossed it): sticking below that, sliding at it;
//   no_slip  a rough wall that holds the grains at rest on it through their own stress: its
//            ghosts reverse the whole velocity (the wall's velocity is zero, so the velocity
//            gradient across it is the grains' shear) and copy the stress (the shear traction
//            passes), and nothing damps the velocity; wall_friction plays no part.
// ghost_stress "extrapolated" continues a wall's traction across it by the grains' weight
// (GhostImage::extrapolate_traction) instead of copying it.
// No particle passes through a wall or a
// plane of symmetry: one that crossed in a step is put back at its mirror point with no
// normal velocity. In 2-D (the plane x-z) the front and rear faces are left out.

#include <grainflow/boundary.hpp>
#include <grainflow/plugin.hpp>

#include <Eigen/Core>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace {

using grainflow::ParameterError;
using grainflow::Patch;
using grainflow::PatchType;
using Eigen::Matrix3d;
using Eigen::Vector3d;

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "patches": {"type": "object", "default": {}, "description": "Treatment per patch name (a face such as \"z_min\" or a patch of the geometry); a patch not named here gets the treatment its type implies.",
      "additionalProperties": {"type": "object", "properties": {
        "treatment": {"type": "string", "enum": ["wall", "symmetry", "open"],
          "description": "wall: mirror ghosts and wall friction (section 3); symmetry: mirror ghosts carrying the mirrored stress, no friction; open: nothing.",
          "absent": "the patch's type"},
        "wall_friction": {"type": "number", "unit": "1", "minimum": 0,
          "description": "mu_w of this patch.", "absent": "wall_friction"},
        "friction_law": {"type": "string", "enum": ["paper", "coulomb", "no_slip"],
          "description": "This patch's friction.", "absent": "friction_law"}
      }}},
    "friction_law": {"type": "string", "enum": ["paper", "coulomb", "no_slip"], "default": "paper",
      "description": "paper: section 3's damping of the wall-parallel velocity while |tau_tn/tau_nn| < mu_w, with the ghosts' stress as ghost_stress says; coulomb: the wall's shear traction is Coulomb friction, up to mu_w times the wall's normal impulse, sticking below it (the ghosts carry the mirrored stress); no_slip: a rough wall, the grains at rest on it and the shear traction their own stress (the ghosts reverse the whole velocity and copy the stress; mu_w unused)."},
    "wall_friction": {"type": "number", "unit": "1", "default": 0.3, "minimum": 0,
      "description": "mu_w: grains stick while |tau_tn/tau_nn| < mu_w within h of a wall (section 3)."},
    "friction_velocity_factor": {"type": "number", "unit": "1", "default": 0.95, "minimum": 0, "maximum": 1,
      "description": "Factor on the wall-parallel velocity of a sticking particle, every step (section 3: 0.95)."},
    "ghost_stress": {"type": "string", "enum": ["copy", "extrapolated", "mirror"], "default": "copy",
      "description": "Ghosts of walls copy the source's stress (section 3); or copy it with the traction on the wall's plane continued across the wall by the grains' weight, so that the stress's divergence there is the weight's (extrapolated: Adami, Hu & Adams 2012, for a wall at rest; a mirror's ghosts only, not an edge's or corner's); or carry its mirror image (tangential traction cancels). Those of planes of symmetry, and of coulomb walls, always carry the mirror image."}
  }
})json";

enum class Treatment { wall, symmetry, open, periodic };
enum class Friction { paper, coulomb, no_slip };

Friction friction_law(const std::string& name) {
  if (name == "coulomb") return Friction::coulomb;
  if (name == "no_slip") return Friction::no_slip;
  return Friction::paper;
}

/// How one patch is treated, and the patch.
struct Treated {
  std::size_t index = 0;  ///< in the geometry
  const Patch* patch = nullptr;
  Treatment treatment = Treatment::wall;
  double wall_friction = 0.3;
  Friction friction = Friction::paper;
  /// Whether the ghosts carry the mirrored stress whatever ghost_stress says.
  bool mirrors_stress() const { return treatment == Treatment::symmetry || friction == Friction::coulomb; }
  bool no_slip() const { return treatment == Treatment::wall && friction == Friction::no_slip; }
};

/// One way of imaging a particle along one axis.
struct AxisImage {
  double sign = 1, offset = 0;
  bool wall = false;      ///< a wall or plane of symmetry (force counted), not a periodic copy
  int patch = -1;         ///< index in the geometry of the interior patch it mirrors across
  bool symmetry = false;  ///< the image carries the mirrored stress
  bool no_slip = false;   ///< the image reverses the whole velocity, not only its normal component
  int wall_patch = -1;    ///< index in the geometry of the patch (face or interior) that takes its force
};

class MirrorWalls final : public grainflow::Boundary {
 public:
  MirrorWalls(const grainflow::ModelContext& context, const nlohmann::json& p) : geometry_(*context.geometry) {
    const double default_friction = p.at("wall_friction");
    const nlohmann::json& chosen = p.at("patches");
    for (const auto& [name, _] : chosen.items())
      if (geometry_.find(name) < 0)
        throw ParameterError("/patches/" + name, fmt::format("expected the name of a patch of the geometry ({}), "
                                                             "found \"{}\"",
                                                             geometry_.names(), name));
    for (std::size_t k = 0; k < geometry_.patches.size(); ++k) {
      const Patch& patch = geometry_.patches[k];
      Treated t{k, &patch, implied_treatment(patch.type), default_friction, friction_law(p.at("friction_law"))};
      if (chosen.contains(patch.name)) {
        const nlohmann::json& c = chosen[patch.name];
        if (c.contains("treatment")) {
          if (patch.type == PatchType::periodic)
            throw ParameterError("/patches/" + patch.name + "/treatment",
                                 fmt::format("expected no treatment for a periodic face (the geometry joins it to "
                                             "its opposite face), found \"{}\"",
                                             c["treatment"].get<std::string>()));
          t.treatment = treatment(c["treatment"].get<std::string>());
        }
        t.wall_friction = c.value("wall_friction", default_friction);
        if (c.contains("friction_law")) t.friction = friction_law(c["friction_law"]);
      }
      if (patch.face >= 0) {
        faces_[std::size_t(patch.face)] = t;
      } else if (t.treatment != Treatment::open) {
        interior_.push_back(t);
      }
    }
    if (context.dimensions == 2) {
      // The plane x-z: nothing varies along y, so the front and rear faces have no ghosts,
      // no friction and nothing to keep out.
      if (faces_[2].treatment == Treatment::wall || faces_[3].treatment == Treatment::wall)
        context.log_warning("mirror_walls: in 2-D the front and rear walls are left out (their friction has no place "
                            "in the plane x-z)");
      faces_[2].treatment = faces_[3].treatment = Treatment::open;
    }
    friction_factor_ = p.at("friction_velocity_factor");
    mirror_stress_ = p.at("ghost_stress") == "mirror";
    extrapolate_traction_ = p.at("ghost_stress") == "extrapolated";
    const auto no_slip = [](const Treated& t) { return t.no_slip(); };
    if (mirror_stress_ && (std::any_of(faces_.begin(), faces_.end(), no_slip) ||
                           std::any_of(interior_.begin(), interior_.end(), no_slip)))
      throw ParameterError("/ghost_stress", "expected \"copy\" beside a no_slip wall (its ghosts carry the grains' "
                                            "shear into the wall; mirrored, they would carry none), found \"mirror\"");
  }

  void make_ghosts(const grainflow::ParticleView& particles, double layer, std::vector<grainflow::GhostImage>& images,
                   std::vector<grainflow::Ghost>& ghosts) const override {
    std::map<std::array<double, 26>, std::uint32_t> image_index;  // image parameters -> index in `images`
    const auto add = [&](std::size_t source, const grainflow::GhostImage& im) {
      std::array<double, 26> key{};
      for (int e = 0; e < 9; ++e) {
        key[std::size_t(e)] = im.position_map(e / 3, e % 3);
        key[std::size_t(9 + e)] = im.velocity_map(e / 3, e % 3);
      }
      for (int a = 0; a < 3; ++a) key[std::size_t(18 + a)] = im.position_offset_m[a];
      key[21] = double(im.tag);
      key[22] = (im.mirror_stress ? 1.0 : 0.0) + (im.extrapolate_traction ? 2.0 : 0.0);
      for (int k = 0; k < 3; ++k) key[std::size_t(23 + k)] = im.wall_patches[std::size_t(k)];
      auto it = image_index.find(key);
      if (it == image_index.end()) {
        it = image_index.emplace(key, std::uint32_t(images.size())).first;
        images.push_back(im);
      }
      ghosts.push_back(grainflow::Ghost{std::uint32_t(source), it->second});
    };
    for (std::size_t i = 0; i < particles.count; ++i) {
      const Vector3d x = particles.position(i);
      std::array<std::vector<AxisImage>, 3> options;
      for (int a = 0; a < 3; ++a) {
        options[a].push_back(AxisImage{});  // identity
        add_face_images(a, x, layer, options[a]);
        for (const Treated& t : interior_) {
          const Patch& pl = *t.patch;
          if (!geometry_.active(t.index) || pl.axis != a || std::abs(pl.signed_distance_m(x)) >= layer || !pl.covers(x))
            continue;
          options[a].push_back(AxisImage{-1, 2 * pl.plane_coordinate_m(), true, int(t.index), t.mirrors_stress(),
                                         t.no_slip(), int(t.index)});
        }
      }
      // Axis-aligned images: one option per axis, every combination.
      for_each_combination(options, {true, true, true}, [&](const grainflow::GhostImage& im, bool identity) {
        if (!identity) add(i, im);
      });
      // An inclined patch's mirror, alone and composed with the images along the axes
      // perpendicular to its normal (the mirrors that commute with it).
      for (const Treated& t : interior_) {
        const Patch& pl = *t.patch;
        if (!geometry_.active(t.index) || pl.axis >= 0 || std::abs(pl.signed_distance_m(x)) >= layer ||
            !pl.covers(x))
          continue;
        const std::array<bool, 3> perpendicular = {pl.normal[0] == 0, pl.normal[1] == 0, pl.normal[2] == 0};
        const Matrix3d mirror = Matrix3d::Identity() - 2 * pl.normal * pl.normal.transpose();
        for_each_combination(options, perpendicular, [&](grainflow::GhostImage im, bool) {
          im.position_offset_m = mirror * im.position_offset_m + 2 * pl.offset_m * pl.normal;
          im.position_map = mirror * im.position_map;
          im.velocity_map = t.no_slip() ? Matrix3d(-im.velocity_map) : Matrix3d(mirror * im.velocity_map);
          im.exerts_wall_force = true;
          im.mirror_stress = im.mirror_stress || t.mirrors_stress();
          im.extrapolate_traction = extrapolate_traction_ && !im.mirror_stress;
          im.tag = int(t.index);
          add_wall_patch(im, int(t.index));
          add(i, im);
        });
      }
    }
  }

  bool filters_pairs() const override {
    for (const Treated& t : interior_)
      if (geometry_.active(t.index)) return true;
    return false;
  }

  bool near_interior_wall(const Vector3d& point, double distance_m) const override {
    for (const Treated& t : interior_)
      if (geometry_.active(t.index) && std::abs(t.patch->signed_distance_m(point)) < distance_m &&
          t.patch->covers_within(point, distance_m))
        return true;
    return false;
  }

  bool pair_visible(const Vector3d& a, const Vector3d& b) const override {
    for (const Treated& t : interior_)
      if (geometry_.active(t.index) && t.patch->crossed_by(a, b)) return false;
    return true;
  }

  bool ghost_visible(const grainflow::GhostImage& image, const Vector3d& source, const Vector3d& particle) const override {
    // A mirror image stands for its source's side of the wall: the particle must be on that
    // side of the patch the image mirrors across, and see the source (translations applied).
    if (image.tag >= 0) {
      const Patch& p = geometry_.patches[std::size_t(image.tag)];
      if (p.signed_distance_m(source) * p.signed_distance_m(particle) <= 0) return false;
    }
    Vector3d anchor = source;
    for (int a = 0; a < 3; ++a)
      if (image.position_map(a, a) == 1) anchor[a] += image.position_offset_m[a];
    return pair_visible(anchor, particle);
  }

  void wrap_periodic(grainflow::ParticleView& v) const override {
    const Vector3d& lower = geometry_.domain_min_m;
    const Vector3d& upper = geometry_.domain_max_m;
    for (int a = 0; a < 3; ++a) {
      if (!geometry_.periodic[std::size_t(a)]) continue;
      const double length = upper[a] - lower[a];
      for (std::size_t i = 0; i < v.count; ++i) {
        double shift = 0;
        if (v.position_m[a][i] < lower[a]) shift = length;
        if (v.position_m[a][i] >= upper[a]) shift = -length;
        v.position_m[a][i] += shift;
        v.reference_position_m[a][i] += shift;
      }
    }
  }

  grainflow::BoundaryStepReport after_step(grainflow::ParticleView& v) const override {
    grainflow::BoundaryStepReport report;
    for (std::size_t i = 0; i < v.count; ++i) {
      const Vector3d start = velocity(v, i);
      if (keep_out_of_walls(v, i)) ++report.reflected;
      if (apply_wall_friction(v, i, start, report.friction_velocity_loss_m_per_s)) ++report.damped;
    }
    return report;
  }

 private:
  static Treatment implied_treatment(PatchType type) {
    switch (type) {
      case PatchType::wall: return Treatment::wall;
      case PatchType::symmetry: return Treatment::symmetry;
      case PatchType::open: return Treatment::open;
      case PatchType::periodic: return Treatment::periodic;
    }
    return Treatment::open;
  }
  static Treatment treatment(const std::string& s) {
    if (s == "wall") return Treatment::wall;
    if (s == "symmetry") return Treatment::symmetry;
    return Treatment::open;
  }

  /// Calls visit(image, identity) for every combination of one option per axis, the axes
  /// not in `use` held at the identity. Options combine in the order x, y, z.
  template <class Visit>
  void for_each_combination(const std::array<std::vector<AxisImage>, 3>& options, std::array<bool, 3> use,
                            Visit visit) const {
    const std::size_t nx = use[0] ? options[0].size() : 1, ny = use[1] ? options[1].size() : 1,
                      nz = use[2] ? options[2].size() : 1;
    for (std::size_t ox = 0; ox < nx; ++ox)
      for (std::size_t oy = 0; oy < ny; ++oy)
        for (std::size_t oz = 0; oz < nz; ++oz) {
          const AxisImage* parts[3] = {&options[0][ox], &options[1][oy], &options[2][oz]};
          grainflow::GhostImage im;
          bool wall = false, symmetry = false;
          int patch = -1;
          for (int a = 0; a < 3; ++a) {
            im.position_map(a, a) = parts[a]->sign;
            // The velocity: reversed across a mirror (wholly at a no-slip wall), copied by a translation.
            if (parts[a]->no_slip) im.velocity_map = -im.velocity_map;
            else im.velocity_map(a, a) *= parts[a]->sign;
            im.position_offset_m[a] = parts[a]->offset;
            wall = wall || parts[a]->wall;
            symmetry = symmetry || parts[a]->symmetry;
            if (parts[a]->patch >= 0) patch = parts[a]->patch;
            if (parts[a]->wall_patch >= 0) add_wall_patch(im, parts[a]->wall_patch);
          }
          im.mirror_stress = mirror_stress_ || symmetry;
          im.extrapolate_traction = extrapolate_traction_ && wall && !im.mirror_stress;
          im.exerts_wall_force = wall;
          im.tag = patch;
          visit(im, ox == 0 && oy == 0 && oz == 0);
        }
  }

  /// Names `patch` among the patches that take the image's force.
  static void add_wall_patch(grainflow::GhostImage& im, int patch) {
    for (int& slot : im.wall_patches)
      if (slot < 0) {
        slot = patch;
        return;
      }
  }

  void add_face_images(int a, const Vector3d& x, double layer, std::vector<AxisImage>& out) const {
    const double lower = geometry_.domain_min_m[a], upper = geometry_.domain_max_m[a], length = upper - lower;
    for (int side = 0; side < 2; ++side) {
      const double face = side == 0 ? lower : upper;
      const Treated& treated = faces_[std::size_t(2 * a + side)];
      const Treatment type = treated.treatment;
      if (std::abs(x[a] - face) >= layer) continue;
      const int patch = int(treated.index);
      if (type == Treatment::wall)
        out.push_back(AxisImage{-1, 2 * face, true, -1, treated.mirrors_stress(), treated.no_slip(), patch});
      else if (type == Treatment::symmetry) out.push_back(AxisImage{-1, 2 * face, true, -1, true, false, patch});
      else if (type == Treatment::periodic) out.push_back(AxisImage{1, side == 0 ? length : -length, false, -1});
    }
  }

  /// Puts a particle that crossed a wall in this step back at its mirror point.
  bool keep_out_of_walls(grainflow::ParticleView& v, std::size_t i) const {
    bool moved = false;
    for (int a = 0; a < 3; ++a) {
      for (int side = 0; side < 2; ++side) {
        const Treatment type = faces_[std::size_t(2 * a + side)].treatment;
        if (type != Treatment::wall && type != Treatment::symmetry) continue;
        const double face = side == 0 ? geometry_.domain_min_m[a] : geometry_.domain_max_m[a];
        const double outside = side == 0 ? face - v.position_m[a][i] : v.position_m[a][i] - face;
        if (outside > 0) {
          v.position_m[a][i] = 2 * face - v.position_m[a][i];
          v.velocity_m_per_s[a][i] = 0;
          moved = true;
        }
      }
    }
    for (const Treated& t : interior_) {
      if (!geometry_.active(t.index)) continue;
      const Patch& p = *t.patch;
      const Vector3d start(v.previous_position_m[0][i], v.previous_position_m[1][i], v.previous_position_m[2][i]);
      const double before = p.signed_distance_m(start), after = p.signed_distance_m(v.position(i));
      if (before * after >= 0 || before == 0) continue;
      const Vector3d end = v.position(i);
      if (!p.covers(start + before / (before - after) * (end - start))) continue;
      const Vector3d back = p.mirror(end);
      Vector3d u = velocity(v, i);
      if (p.axis >= 0) u[p.axis] = 0;
      else u -= u.dot(p.normal) * p.normal;
      for (int a = 0; a < 3; ++a) v.position_m[a][i] = back[a];
      set_velocity(v, i, u);
      moved = true;
    }
    return moved;
  }

  static Vector3d velocity(const grainflow::ParticleView& v, std::size_t i) {
    return {v.velocity_m_per_s[0][i], v.velocity_m_per_s[1][i], v.velocity_m_per_s[2][i]};
  }
  static void set_velocity(grainflow::ParticleView& v, std::size_t i, const Vector3d& u) {
    for (int a = 0; a < 3; ++a) v.velocity_m_per_s[a][i] = u[a];
  }

  /// Coulomb friction of one wall (normal n into the grains) on particle i in this step:
  /// the wall-parallel velocity loses up to mu_w times the normal impulse per unit mass the
  /// wall gave (its ghosts' push, and the reflection since `start`). Returns the loss.
  Vector3d coulomb_friction(grainflow::ParticleView& v, std::size_t i, const Vector3d& n, const Vector3d& start,
                            double wall_friction) const {
    Vector3d u = velocity(v, i);
    double push = std::max(0.0, n.dot(u - start));  // the reflection
    if (v.wall_acceleration_m_per_s2[0]) {
      const Vector3d a(v.wall_acceleration_m_per_s2[0][i], v.wall_acceleration_m_per_s2[1][i],
                       v.wall_acceleration_m_per_s2[2][i]);
      push += std::max(0.0, n.dot(a)) * v.time_step_s;
    }
    const Vector3d tangential = u - u.dot(n) * n;
    const double speed = tangential.norm();
    if (!(speed > 0) || !(push > 0)) return Vector3d::Zero();
    const Vector3d taken = tangential * (std::min(speed, wall_friction * push) / speed);
    set_velocity(v, i, u - taken);
    return taken;
  }

  /// The wall friction on one particle, for each wall within h of it; adds the velocity each
  /// patch took to `loss` (per patch of the geometry, sized on first use).
  bool apply_wall_friction(grainflow::ParticleView& v, std::size_t i, const Vector3d& start,
                           std::vector<Vector3d>& loss) const {
    const Vector3d x = v.position(i);
    const double h = v.smoothing_length_m[i];
    bool damped = false;
    // n: the wall's normal into the grains.
    const auto stick = [&](const Vector3d& n, int axis, const Treated& wall) {
      if (wall.friction == Friction::no_slip) return;  // the ghosts' stress holds the grains
      if (wall.friction == Friction::coulomb) {
        const Vector3d taken = coulomb_friction(v, i, n, start, wall.wall_friction);
        if (taken.isZero()) return;
        if (loss.empty()) loss.assign(geometry_.patches.size(), Vector3d::Zero());
        loss[wall.index] += taken;
        damped = true;
        return;
      }
      const Vector3d traction = v.stress(i) * n;
      const double normal = n.dot(traction);
      if (!(normal < 0)) return;  // no compression against the wall: no friction
      const double tangential = (traction - normal * n).norm();
      if (tangential >= wall.wall_friction * std::abs(normal)) return;  // sliding
      const Vector3d before = velocity(v, i);
      if (axis >= 0) {
        for (int a = 0; a < 3; ++a)
          if (a != axis) v.velocity_m_per_s[a][i] *= friction_factor_;
      } else {
        const Vector3d along_normal = before.dot(n) * n;
        set_velocity(v, i, along_normal + friction_factor_ * (before - along_normal));
      }
      if (loss.empty()) loss.assign(geometry_.patches.size(), Vector3d::Zero());
      loss[wall.index] += before - velocity(v, i);
      damped = true;
    };
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side) {
        const Treated& face = faces_[std::size_t(2 * a + side)];
        const double gap = side == 0 ? x[a] - geometry_.domain_min_m[a] : geometry_.domain_max_m[a] - x[a];
        if (face.treatment == Treatment::wall && gap < h) stick(face.patch->normal, a, face);
      }
    for (const Treated& t : interior_) {
      const Patch& p = *t.patch;
      const double d = p.signed_distance_m(x);
      if (!geometry_.active(t.index) || t.treatment != Treatment::wall || std::abs(d) >= h || !p.covers(x)) continue;
      stick(d > 0 ? p.normal : Vector3d(-p.normal), p.axis, t);
    }
    return damped;
  }

  const grainflow::Geometry& geometry_;
  std::array<Treated, 6> faces_{};
  std::vector<Treated> interior_;  ///< patches inside the domain that are not open
  double friction_factor_ = 0.95;
  bool mirror_stress_ = false;
  bool extrapolate_traction_ = false;  ///< ghost_stress "extrapolated"
};

}  // namespace

GRAINFLOW_PLUGIN(MirrorWalls, "mirror_walls", "2.1.0",
                 "Mirror ghost particles at the geometry's walls and planes of symmetry (any orientation), periodic "
                 "faces, wall friction (section 3)",
                 kSchema)
