#pragma once
// grainflow plugin SDK: interface of a granular constitutive law (plugin kind "constitutive").
//
// The core computes the kinematics of every SPH particle (deformation gradient F since the
// particle's reference configuration, velocity gradient L, bulk density) and asks the law
// for the stress at that material point. The law keeps its own per-particle history
// (loading state, turning points, ...) in fields that the core stores, sorts, writes to
// snapshots and checkpoints.

#include <Eigen/Core>

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace grainflow {

/// One per-particle quantity a model asks the core to carry.
struct FieldSpec {
  std::string name;          ///< snake_case, units in the name where it has units
  int components = 1;
  std::string unit;          ///< "1" for dimensionless
  double initial_value = 0;
  std::string description;
};

/// The kinematic state of one SPH particle.
struct MaterialPoint {
  Eigen::Matrix3d deformation_gradient = Eigen::Matrix3d::Identity();  ///< F = dx/dX (Eq 11)
  Eigen::Matrix3d velocity_gradient_per_s = Eigen::Matrix3d::Zero();   ///< L_ij = du_i/dx_j
  double bulk_density_kg_per_m3 = 0;                                   ///< rho_b
  Eigen::Vector3d main_direction = Eigen::Vector3d::UnitZ();           ///< unit vector along gravity
};

/// What the law answers for one material point.
struct MaterialResponse {
  /// Cauchy stress, tension positive, symmetric: tau_ps + tau_pd of Eq 17.
  Eigen::Matrix3d stress_Pa = Eigen::Matrix3d::Zero();
  /// Largest longitudinal wave speed the point can carry in its present state; the core
  /// takes the Courant time step and the artificial viscosity's sound speed from it.
  double wave_speed_m_per_s = 0;
  /// Ask the core to make the current configuration the particle's reference (X = x), as
  /// the paper does at the end of unloading. Only acted on when the history is committed.
  bool reset_reference = false;
};

/// The case's choices of SPH method (its "sph" section) that a law is asked about.
struct SolverChoices {
  std::string integrator;            ///< "midpoint_rk2" or "leapfrog"
  double courant_number = 0;         ///< dt = courant_number min(h / (c + |u|))
  std::string deformation_gradient;  ///< "rate_integration" or "half_sphere"
};

/// How the SPH method damps its noise and its impacts (case: sph.stabilisation; docs/model.md
/// section 1, "Stabilisation").
enum class Stabilisation {
  /// Monaghan's artificial viscosity on every approaching pair, as the paper uses it. In a
  /// slow dense shear flow it acts as a shear viscosity of about alpha h c / 8, which can
  /// outweigh the law's own (docs/model.md gives the ratio).
  monaghan,
  /// Monaghan's term times Balsara's switch (J. Comput. Phys. 121, 1995): the pair's mean of
  /// f = |div u| / (|div u| + |curl u| + 1e-4 c / h), 1 in compression, 0 in pure shear,
  /// so that the law, not the method, sets how fast the grains shear.
  balsara,
};

/// A choice of SolverChoices that a law cannot give sound results with.
struct Refusal {
  std::string sph_key;   ///< the refused key of the case's "sph" section ("integrator", ...)
  std::string expected;  ///< what the law needs there, in words ("\"rate_integration\"")
  std::string reason;    ///< why, and where it was measured (a section of docs/)
};

class ConstitutiveLaw {
 public:
  virtual ~ConstitutiveLaw() = default;

  /// Per-particle history the law needs, in the order it expects them in evaluate().
  virtual std::vector<FieldSpec> history_fields() const = 0;

  /// Stress at one material point. `history` holds the particle's history fields one
  /// after the other (components contiguous); the law writes into `next_history` what
  /// they become if this state is accepted. The core commits `next_history` once per
  /// time step and discards it in the intermediate stages of the integrator. Called
  /// concurrently for different particles: must not modify the law object.
  virtual void evaluate(const MaterialPoint& point, std::span<const double> history,
                        std::span<double> next_history, MaterialResponse& response) const = 0;

  /// Asked once, before anything runs: the choice of the SPH method this law refuses, if
  /// any. The core then stops with a bad-input error that names the case's key, what the
  /// law expects and the reason.
  virtual std::optional<Refusal> refuse(const SolverChoices& /*solver*/) const { return std::nullopt; }

  /// The stabilisation a case gets when its "sph" section names none. The default leaves
  /// shear to the law; a law whose validation was done with Monaghan's term on every pair
  /// (the paper's) returns Stabilisation::monaghan.
  virtual Stabilisation default_stabilisation() const { return Stabilisation::balsara; }
};

}  // namespace grainflow
