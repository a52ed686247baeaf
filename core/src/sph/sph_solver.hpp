#pragma once
// SPH solver for the granular continuum (paper section 2.1, Eq 15-17, Appendix A).
//
// State per particle: position x, velocity u, bulk density rho_b, reference position X
// (and the deformation gradient F when it is integrated in time). One time step is, by
// default, the paper's second-order Runge-Kutta (midpoint) scheme: rates at t_n, a half
// step, rates at the midpoint, the full step. The case may name a leapfrog instead (one
// evaluation of the rates per step, see Integrator). The constitutive law's history is
// committed with the rates at t_n, once per step.

#include "communicator.hpp"
#include "grain_decomposition.hpp"
#include "kernel.hpp"
#include "neighbour_list.hpp"
#include "particle_store.hpp"
#include "simd.hpp"

#include <grainflow/boundary.hpp>
#include <grainflow/constitutive.hpp>

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace grainflow {

enum class DeformationGradientMethod { half_sphere, rate_integration };

/// Time integration of the grains (case: sph.integrator); docs/model.md section 2.
enum class Integrator {
  /// The paper's: rates at t_n and at the midpoint, two evaluations of the rates per step.
  midpoint_rk2,
  /// Symplectic kick-drift, one evaluation per step: u += dt a(t_n), x += dt u. rho_b and F
  /// advance by the same dt at the start of the next evaluation, with the velocity gradient
  /// of the new velocity (so that stress and velocity update each other as a symplectic
  /// pair, and acoustic waves neither grow nor decay).
  leapfrog,
};

/// The solver's settings. The case's "sph" section fills the numerical ones
/// (sph_settings.hpp: every key read from the validated case, whose schema holds the only
/// defaults); the rest follows from the case's material, bed and geometry.
struct SphSettings {
  // From the case's "sph" section (case_schema.cpp documents each).
  double courant_number{};
  double force_time_step_factor{};
  double min_time_step_s{};
  double artificial_viscosity_alpha{};
  double artificial_viscosity_beta{};
  Stabilisation stabilisation{};  ///< the case's, or the law's default_stabilisation()
  DeformationGradientMethod deformation_gradient{};
  Integrator integrator{};
  double half_sphere_radius_factor{};
  bool velocity_gradient_correction{};
  double smoothing_length_factor{};  ///< eta in h = eta (m0/rho_b)^(1/d)
  double smoothing_length_min_factor{};
  double smoothing_length_max_factor{};
  double neighbour_skin_factor{};

  // From the rest of the case.
  /// 3, or 2 for the plane x-z: the particles then stand for a slab of depth slab_depth_m
  /// with nothing varying along y (2-D kernel, h = (m0/rho_b)^(1/2); docs/model.md section 9).
  int dimensions = 3;
  double slab_depth_m = 0;                ///< 2-D only: the y extent one particle stands for
  double particle_mass_kg = 0;            ///< m0, equal for all particles (in 2-D: over the slab's depth)
  double lattice_spacing_m = 0;           ///< the bed's lattice spacing
  double particle_density_kg_per_m3 = 0;  ///< rho_p
  Eigen::Vector3d gravity_m_per_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d domain_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d domain_max_m = Eigen::Vector3d::Zero();

  /// The mass in the SPH sums (Eq 15-17): m0 in 3-D [kg]; m0 per unit depth in 2-D [kg/m],
  /// so that sum m W_2d is still a bulk density in kg/m^3.
  double pair_mass() const { return dimensions == 2 ? particle_mass_kg / slab_depth_m : particle_mass_kg; }
  /// h in the bed as laid out, h0 = eta times the lattice spacing [m]; the clamps of h are
  /// factors of it.
  double bed_smoothing_length_m() const { return smoothing_length_factor * lattice_spacing_m; }
};

/// Wall-clock seconds spent in each stage of the step, accumulated.
struct StageTimes {
  double neighbour_search = 0, ghosts = 0, kinematics = 0, constitutive = 0, forces = 0, integration = 0,
         boundary = 0;
};

/// Raised when the run goes unstable; the message is the diagnosis.
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SphSolver {
 public:
  /// The state of a real particle or ghost that the pair loops read, in one record so that
  /// a neighbour costs two cache lines: x, h, u and volume m0/rho_b in the first; rho_b,
  /// the wave speed and sigma/rho_b^2 (xx yy zz xy yz zx) in the second.
  struct alignas(64) PairPoint {
    double x, y, z, h, vx, vy, vz, volume;
    double rho, c, s[6];
  };
  static_assert(sizeof(PairPoint) == 128 && offsetof(PairPoint, rho) == 64,
                "the vectorised pair loops load PairPoint as two lines of eight doubles");

  SphSolver(const SphSettings& settings, const ConstitutiveLaw& law, Boundary& boundary, ParticleStore& store);

  /// Adds particles at rest at `positions` (reference = position); the k-th gets the id first_id + k (its index in
  /// the bed's lattice: the field particle_id, whatever rank holds it later).
  void add_particles(const std::vector<Eigen::Vector3d>& positions, double bulk_density_kg_per_m3,
                     std::size_t first_id = 0);
  /// What each rank holds when the particles are divided among the ranks.
  enum class Holding {
    every_particle,  ///< every rank added the same particles (a checkpoint read whole)
    own_share,       ///< each rank added its GrainDecomposition::own_block() of them
  };
  /// Divides the particles among the ranks of `comm` (issue 35; grain_decomposition.hpp):
  /// from here each rank steps the particles of its box, and the step, the diagnostics and
  /// the instability checks are global. One rank: nothing changes.
  void distribute(const Communicator& comm, Holding holding = Holding::every_particle);
  const Communicator& communicator() const { return comm_; }
  /// Copies of other ranks' particles this rank holds since the last list build (0 on one rank).
  std::size_t halo_size() const;
  /// The particles of every rank, for a file that holds them all: this rank's store on one
  /// rank; on many, every rank's gathered into `scratch` on rank 0 (empty on the others).
  const ParticleStore& particles_of_all_ranks(ParticleStore& scratch) const;

  /// One step of the integrator; returns the step taken [s]. With a finite time_to_sync_s (the time left
  /// until the air's next exchange) the steps divide that interval evenly: the step is
  /// time_to_sync_s / ceil(time_to_sync_s / Courant step), so the grains arrive at the sync
  /// time without a sliver of a step.
  double step(double time_to_sync_s = std::numeric_limits<double>::infinity());
  /// The step the state at hand allows [s], its rates evaluated first, and the particle that
  /// sets it (Run refuses a case whose first step is below sph.min_time_step_s before it
  /// writes anything).
  std::pair<double, std::string> startable_time_step();
  /// Makes the diagnostics (wall force, Courant step, per-image wall forces) those of the
  /// state at hand, with no step's friction: the run proper's first row is then a function
  /// of its start state alone, whether it follows settling or starts from a checkpoint.
  void evaluate_diagnostics_of_state();
  /// One particle's state for a diagnosis: index, position, velocity, packing, stress.
  std::string describe_particle(std::size_t i) const;
  /// Whether the next step() will rebuild the neighbour lists (it updates the smoothing
  /// lengths as that step would). A checkpoint taken there continues bit for bit.
  bool next_step_rebuilds_neighbours() {
    update_smoothing_lengths();
    return !neighbour_lists_valid();
  }
  /// Ends the neighbour lists' validity (after a wall was removed, say).
  void invalidate_neighbours() { rebuild_needed_ = true; }

  double time_s() const { return time_s_; }
  void set_time_s(double t) { time_s_ = t; }
  std::uint64_t step_count() const { return steps_; }
  double last_time_step_s() const { return last_dt_; }
  /// The Courant limit of the last step [s] (the step taken may be shorter, see step()).
  double last_courant_time_step_s() const { return last_courant_dt_; }
  /// How the step's two conditions fall over the particles at the current state (after a
  /// step: its rates), for benchmarks (grainflow-bench, docs/performance.md).
  struct TimeStepCensus {
    double wave_time_step_s = 0;   ///< min_k courant_number h_k / (c_k + |u_k|)
    double force_time_step_s = 0;  ///< min_k force_time_step_factor sqrt(h_k / |a_k|)
    /// The particles whose own force step is shorter than wave_time_step_s: those that
    /// hold the whole step below the Courant condition.
    std::size_t force_limited_particles = 0;
  };
  TimeStepCensus time_step_census() const;
  /// Dynamic relaxation: after each step velocities are multiplied by exp(-dt/time);
  /// 0 turns it off. Used while the bed settles, never in the run proper.
  void set_velocity_damping_time_s(double time_s) { damping_time_s_ = time_s; }

  /// Diagnostics of the state at the start of the last step (rates at t_n).
  double kinetic_energy_J() const;
  double max_speed_m_per_s() const;
  /// Force of the grains on all walls and free boundaries [N] at the start of the last
  /// step, summed over the ghost-particle interactions.
  Eigen::Vector3d wall_force_N() const { return wall_force_N_; }
  /// Friction force of the grains on all walls in the last step [N]: the particle mass over
  /// the step times the velocity the boundary's friction took from them (after_step()).
  Eigen::Vector3d wall_friction_force_N() const;
  /// The whole force of the grains on the walls: wall_force_N() + wall_friction_force_N().
  Eigen::Vector3d total_wall_force_N() const { return wall_force_N_ + wall_friction_force_N(); }
  /// Whether every force evaluation also sums the wall ghosts' forces per image (a second
  /// pass over the ghost pairs, for observers of the force on each patch).
  void set_attribute_wall_forces(bool on) { attribute_wall_forces_ = on; }
  /// With set_attribute_wall_forces(true): the grains' force on the walls of each ghost
  /// image [N], indexed like ghost_images(); their sum is wall_force_N() up to round-off.
  /// On many ranks, the force on this rank's particles (the images are the rank's own).
  const std::vector<Eigen::Vector3d>& image_wall_force_N() const { return image_wall_force_N_; }
  const std::vector<GhostImage>& ghost_images() const { return images_; }
  /// What the boundary's after_step() reported for the last step (friction per patch).
  const BoundaryStepReport& last_boundary_report() const { return last_report_; }
  /// Of all ranks' particles.
  double total_mass_kg() const { return settings_.particle_mass_kg * double(comm_.sum(store_.size())); }
  std::size_t reflected_last_step() const { return last_report_.reflected; }

  const SphSettings& settings() const { return settings_; }
  const ParticleStore& store() const { return store_; }
  ParticleStore& store() { return store_; }
  const NeighbourList& neighbours() const { return neighbours_; }
  const StageTimes& stage_times() const { return times_; }
  std::size_t neighbour_rebuilds() const { return rebuilds_; }
  /// A continued run counts on from its checkpoint's count.
  void set_neighbour_rebuilds(std::size_t count) { rebuilds_ = count; }

  /// Field ids of the core's particle fields.
  struct Fields {
    ParticleStore::FieldId position, velocity, bulk_density, reference_position, stress, smoothing_length,
        wave_speed, deformation_gradient, reset_inverse, neighbour_count, air_acceleration, particle_id;
    std::vector<ParticleStore::FieldId> history;  ///< the constitutive law's, in its order
  };
  const Fields& fields() const { return fields_; }

  /// Views for the boundary model and for output.
  ParticleView particle_view();

  /// Evaluates the rates at the current state without advancing (for tests and output).
  void evaluate_current_state();
  /// du/dt of Eq 17 of the last evaluation of the rates, three per real particle [m/s^2].
  std::span<const double> acceleration_m_per_s2() const { return acceleration_; }
  /// d rho_b / dt of each real particle (Eq 16) in the last evaluation [kg/(m^3 s)].
  std::span<const double> density_rate_kg_per_m3_s() const { return {density_rate_.data(), store_.size()}; }

  /// Real particles (this rank's, then its halo's copies of other ranks') then ghosts, as the last stage of the last step left them (positions
  /// at the midpoint of that step): for interpolation onto grids and probes.
  std::span<const PairPoint> pair_points() const {
    return std::span<const PairPoint>(points_).first(points_.empty() ? 0 : points_.size() - 1);  // not the sentinel
  }
  /// Of pair_points(), this rank's particles and their ghosts (not the halo's copies of other
  /// ranks' particles, nor their ghosts): what every rank adds to a sample of the fields, so
  /// that the ranks' parts sum to the one-rank sample.
  std::vector<PairPoint> own_pair_points() const;
  /// Re-packs pair_points() from the current state (between steps, for output only: the
  /// next step packs again, and builds the same lists from the same state, so this changes
  /// nothing in the run).
  void refresh_pair_points();

  /// What a checkpoint must hold beyond the particle fields, and its restoration.
  struct ClockState {
    double time_s = 0, first_time_step_s = 0, last_time_step_s = 0;
    std::uint64_t steps = 0;
    /// Leapfrog: the step by which rho_b and F still have to advance (0: none).
    double lagged_update_time_step_s = 0;
  };
  ClockState clock_state() const { return {time_s_, first_dt_, last_dt_, steps_, lagged_update_dt_}; }
  void restore_clock_state(const ClockState& c);
  Boundary& boundary() { return boundary_; }

 private:
  /// Displacement x - X and label X, for the half-sphere estimator.
  struct ReferencePoint {
    double u[3], X[3];
  };

  void update_smoothing_lengths();
  /// Whether the lists built last still hold every pair in range, on every rank.
  bool neighbour_lists_valid() const;
  void rebuild();
  /// The ghosts the boundary makes of this rank's particles and, distributed, of its halo
  /// (which it first chooses and receives): sets first_ghost_.
  void make_halo_and_ghosts(double range_m);
  /// Distributed: the halo's records of the pair loops, and the reference points and the
  /// viscosity switch where they are used, copied from their owners.
  void refresh_halo_records(bool stress_stage);
  /// Pads every neighbour list to a multiple of eight entries with `sentinel`.
  void pad_neighbour_lists(std::uint32_t sentinel);
  void pack_kinematics();
  /// What the core needs to know of each image: whether its maps are diagonal, and where its
  /// velocity for the stress is not the image of its source's (Eq 16 takes the image's).
  void classify_images();
  void pack_ghost_kinematics();
  void pack_ghost_stress();
  /// Adds to a ghost's packed stress the weight's change across the wall of normal n.
  void add_weight_across_wall(const Eigen::Vector3d& n, const PairPoint& source, PairPoint& ghost) const;
  void kinematics_pass();
  /// Eq 16 at the ghosts whose velocity for the stress is not the image of their source's.
  void correct_continuity_at_images();
  void half_sphere_pass();
  void constitutive_pass(bool commit);
  /// Particle i's present configuration becomes its reference (the law asked for it).
  void reset_reference(std::size_t i, const Eigen::Matrix3d& estimated, double* F);
  void force_pass();
  void acceleration_pass();  ///< Eq 17 for every real particle, and its part due to wall ghosts
  void sum_wall_force();
  void attribute_wall_forces_to_images();
  /// The rates at the current state; with lagged_update_dt_s > 0 (leapfrog) rho_b and F
  /// first advance by that step with the velocity gradient just computed.
  void evaluate_rates(bool commit, double lagged_update_dt_s = 0);
  void advance_density_and_deformation(double dt_s);
  /// The state update of one step from the rates at t_n (evaluated by step()).
  void midpoint_rk2_update(double dt);
  void leapfrog_update(double dt);
  double courant_time_step() const;
  /// Each particle's two limits of the step [s] (sph_solver.cpp).
  struct TimeStepLimits;
  TimeStepLimits time_step_limits() const;
  void check_health(const char* where) const;
  /// Why the time step is what it is: the particle that sets it and the limit (wave speed
  /// or acceleration), for the diagnosis of a collapsing step.
  std::string time_step_limit() const;
  /// time_step_limit() of the rank whose particle sets the global step `dt_s`.
  std::string global_time_step_limit(double dt_s) const;
  /// Where a particle of this rank is unhealthy, the diagnosis; empty otherwise.
  std::string health_problem(const char* where) const;
  void resize_work_arrays();

  SphSettings settings_;
  const ConstitutiveLaw& law_;
  Boundary& boundary_;
  ParticleStore& store_;
  CubicSplineKernel kernel_;
  Fields fields_{};
  std::size_t history_size_ = 0;

  CellGrid grid_;
  NeighbourList neighbours_;  ///< every neighbour (real or ghost) of every real particle
  Communicator comm_;
  std::unique_ptr<GrainDecomposition> decomposition_;  ///< null on one rank
  /// Records before the ghosts in points_: this rank's particles, then its halo.
  std::size_t first_ghost_ = 0;
  std::vector<GhostImage> images_;
  std::vector<char> image_axis_aligned_;       ///< per image: its maps are diagonal (signs per axis)
  /// Per image: the mirror's unit normal where its ghosts' traction is extrapolated by the
  /// weight (GhostImage::extrapolate_traction), else zero.
  std::vector<Eigen::Vector3d> traction_normal_;
  /// Per image: velocity_map - position_map, nonzero where the ghost's velocity for the stress
  /// is not the image of its source's (a no-slip wall); Eq 16 takes the image's.
  std::vector<Eigen::Matrix3d> continuity_velocity_offset_;
  bool any_continuity_offset_ = false;
  std::vector<Ghost> ghosts_;
  std::vector<PairPoint> points_;              ///< real particles, then ghosts
  std::vector<ReferencePoint> reference_points_;
  std::vector<double> wall_weight_;            ///< 1 for ghosts whose force is a wall force, else 0
  /// Balsara's switch of each record (real particles, ghosts, the sentinel), written by the
  /// constitutive pass; empty with Monaghan's term alone.
  std::vector<double> viscosity_switch_;
  /// f of grad_i W_ij = f (x_i - x_j) for the list entries of this stage, eight at a time.
  std::vector<simd::v8d> pair_gradient_factor_;
  std::array<std::vector<double>, 3> position_at_build_;
  std::vector<double> smoothing_length_at_build_;
  double skin_m_ = 0;
  bool rebuild_needed_ = true;
  std::size_t rebuilds_ = 0;

  // Rates and work arrays, one entry per real particle.
  std::vector<double> density_rate_;
  std::vector<double> acceleration_;       ///< du/dt of Eq 17, three per particle [m/s^2]
  std::array<std::vector<double>, 3> wall_acceleration_;  ///< its part due to wall ghosts [m/s^2]
  // 3x3 matrices per particle, row major, 9 consecutive values each (one memory stream).
  std::vector<double> velocity_gradient_;                 ///< L_ab
  std::vector<double> estimated_deformation_gradient_;    ///< half sphere
  std::vector<double> deformation_rate_;                  ///< dF/dt = L F (midpoint rule with F integrated)
  // State at t_n for the Runge-Kutta step.
  std::array<std::vector<double>, 3> position_n_, velocity_n_;
  std::vector<double> density_n_;
  std::vector<double> deformation_gradient_n_;

  double time_s_ = 0;
  double damping_time_s_ = 0;
  double last_dt_ = 0;
  double lagged_update_dt_ = 0;
  double last_courant_dt_ = 0;
  double first_dt_ = 0;
  std::uint64_t steps_ = 0;
  Eigen::Vector3d wall_force_N_ = Eigen::Vector3d::Zero();
  bool attribute_wall_forces_ = false;
  std::vector<Eigen::Vector3d> image_wall_force_N_;
  BoundaryStepReport last_report_;
  StageTimes times_;
};

}  // namespace grainflow
