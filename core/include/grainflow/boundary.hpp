#pragma once
// grainflow plugin SDK: interface of a boundary treatment (plugin kind "boundary").
//
// A boundary model treats the patches of the case's geometry (ModelContext::geometry) for
// the grains, by ghost particles: images of real particles that the core appends after the
// real ones and includes in every SPH sum. The model says which images exist; the core
// refreshes their state from their sources at every stage. The model also filters pairs
// that a thin wall separates, applies wall friction and makes sure no particle passes
// through a wall. It chooses its treatment per patch name and declares no coordinates.

#include <grainflow/geometry.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace grainflow {

/// Raw views of the real particles' state, structure of arrays. Components of the stress
/// are ordered xx, yy, zz, xy, yz, zx.
struct ParticleView {
  std::size_t count = 0;
  std::array<double*, 3> position_m{};
  std::array<double*, 3> velocity_m_per_s{};
  std::array<double*, 3> reference_position_m{};
  std::array<const double*, 3> previous_position_m{};  ///< at the start of the time step
  std::array<const double*, 6> stress_Pa{};
  const double* smoothing_length_m = nullptr;
  const double* bulk_density_kg_per_m3 = nullptr;  ///< rho_b
  /// The part of each particle's acceleration due to wall ghosts (Eq 17 summed over the
  /// ghosts whose force is a wall force) in the last force evaluation; null before it.
  std::array<const double*, 3> wall_acceleration_m_per_s2{};
  double time_step_s = 0;  ///< the step just taken (in Boundary::after_step) [s]

  Eigen::Vector3d position(std::size_t i) const {
    return {position_m[0][i], position_m[1][i], position_m[2][i]};
  }
  /// The particles first, first + 1, ..., first + n - 1 as a view of their own.
  ParticleView block(std::size_t first, std::size_t n) const {
    ParticleView v = *this;
    v.count = n;
    for (int a = 0; a < 3; ++a) {
      v.position_m[a] += first;
      v.velocity_m_per_s[a] += first;
      v.reference_position_m[a] += first;
      v.previous_position_m[a] += first;
    }
    for (auto& s : v.stress_Pa) s += first;
    v.smoothing_length_m += first;
    v.bulk_density_kg_per_m3 += first;
    for (auto& w : v.wall_acceleration_m_per_s2)
      if (w) w += first;
    return v;
  }
  Eigen::Matrix3d stress(std::size_t i) const {
    Eigen::Matrix3d s;
    s << stress_Pa[0][i], stress_Pa[3][i], stress_Pa[5][i],
         stress_Pa[3][i], stress_Pa[1][i], stress_Pa[4][i],
         stress_Pa[5][i], stress_Pa[4][i], stress_Pa[2][i];
    return s;
  }
};

/// An image map shared by many ghosts: x_ghost = position_map x_source + position_offset_m,
/// a mirror across a patch (position_map = I - 2 n n^T), a periodic translation
/// (position_map = I) or a composition of them.
struct GhostImage {
  Eigen::Matrix3d position_map = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position_offset_m = Eigen::Vector3d::Zero();
  /// u_ghost = velocity_map u_source: at a wall the mirror (the normal component reversed,
  /// the tangential ones copied), at a no-slip wall -I, at a periodic image the identity.
  /// The velocity gradient (and so the stress) sees this velocity; the continuity equation
  /// (Eq 16) sees the image of the source's, position_map u_source, so that a wall is
  /// impermeable whatever its friction.
  Eigen::Matrix3d velocity_map = Eigen::Matrix3d::Identity();
  /// true: the ghost carries the mirror image of the source's stress (R sigma R^T with R
  /// the position map's linear part); false: the stress is copied unchanged, as in the
  /// paper's section 3.
  bool mirror_stress = false;
  /// true (a wall's single mirror whose ghosts copy the stress): the ghost's traction on
  /// the wall's plane continues the source's by the grains' weight across the wall, as for a
  /// wall at rest in Adami, Hu & Adams (J. Comput. Phys. 231, 2012, Eq. 27): with n the
  /// mirror's normal and s = n . (x_ghost - x_source),
  ///   sigma_ghost = sigma_source - s rho_b (g n^T + n g^T - (g . n) n n^T),
  /// so that the stress field's divergence across the wall is the weight's, -rho_b g, where a
  /// copy would make it zero. The components tangential to the wall are copied. Ignored for
  /// images that mirror the stress or compose two or more mirrors.
  bool extrapolate_traction = false;
  /// The force from this ghost on real particles is a force on a wall (or a free
  /// boundary) and enters the force balance; false for periodic images.
  bool exerts_wall_force = true;
  int tag = 0;  ///< the boundary model's own label, handed back in ghost_visible()
  /// The geometry's patches (indices into Geometry::patches) that take this image's force,
  /// -1 for none: the patch it mirrors across, or two or three for an image composed at
  /// an edge or a corner (the core then gives each the force's component along its normal
  /// and an equal share of the rest). Used only where exerts_wall_force.
  std::array<int, 3> wall_patches{-1, -1, -1};

  /// Whether both maps are diagonal (axis-aligned mirrors and translations only).
  bool axis_aligned() const {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        if (r != c && (position_map(r, c) != 0 || velocity_map(r, c) != 0)) return false;
    return true;
  }
};

struct Ghost {
  std::uint32_t source;  ///< index of the real particle it images
  std::uint32_t image;   ///< index into the image table
};

/// What after_step() did, for the log and the run's diagnostics.
struct BoundaryStepReport {
  std::size_t reflected = 0;  ///< particles put back after crossing a wall in this step
  std::size_t damped = 0;     ///< particles whose wall-parallel velocity friction reduced
  /// Per patch of the geometry (indexed like Geometry::patches, or empty where no friction
  /// acted): the sum over particles of the velocity that the patch's friction took from
  /// them in this step, u_before - u_after [m/s]. Times the particle mass over the time
  /// step, the friction force of the grains on the patch.
  std::vector<Eigen::Vector3d> friction_velocity_loss_m_per_s;
};

class Boundary {
 public:
  virtual ~Boundary() = default;

  /// Appends the images of real particles that lie within `layer_thickness_m` of a
  /// boundary (composed images at edges and corners included). On many ranks `particles`
  /// holds this rank's particles and then its halo's copies of other ranks' near its part of
  /// the domain: a particle's images must depend on that particle alone.
  virtual void make_ghosts(const ParticleView& particles, double layer_thickness_m,
                           std::vector<GhostImage>& images, std::vector<Ghost>& ghosts) const = 0;

  /// Whether pairs need filtering at all (there are walls inside the domain).
  virtual bool filters_pairs() const = 0;
  /// Whether a point lies within `distance_m` of a wall inside the domain: only pairs with
  /// such a point are passed to pair_visible() and ghost_visible().
  virtual bool near_interior_wall(const Eigen::Vector3d& point, double distance_m) const = 0;
  /// Whether two real particles at a and b see each other (no wall between them).
  virtual bool pair_visible(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const = 0;
  /// Whether a ghost, imaged from a source at `source` by image `image`, acts on a real
  /// particle at `particle`.
  virtual bool ghost_visible(const GhostImage& image, const Eigen::Vector3d& source,
                             const Eigen::Vector3d& particle) const = 0;

  /// Moves periodic particles back into the domain (positions and reference positions
  /// alike). Called before the core rebuilds its neighbour lists.
  virtual void wrap_periodic(ParticleView& particles) const = 0;

  /// After each time step: wall friction and no penetration of any wall. The core calls it
  /// concurrently on disjoint blocks of the particles (ParticleView::block), so it must act
  /// on each particle on its own.
  virtual BoundaryStepReport after_step(ParticleView& particles) const = 0;

  /// The geometry changed (an event removed a patch): the model sees the new state of
  /// ModelContext::geometry from now on.
  virtual void geometry_changed() {}
};

}  // namespace grainflow
