#pragma once
// grainflow plugin SDK: interface of an air solver (plugin kind "air").
//
// The volume-averaged air of the paper's section 2.2 (Eq 18, 19; model-notes section 3) on
// a uniform Cartesian grid of cubic cells:
//
//   d(Phi)/dt + div(Phi u) = 0                                                     (Eq 19)
//   rho [d(Phi u)/dt + div(Phi u u)] = -Phi grad P + mu laplacian(Phi u) - S_p      (Eq 18)
//   S_p = beta (u - u_p)
//
// with Phi the void fraction, u the air velocity, P the pressure, u_p the grain velocity and
// beta the momentum exchange coefficient of the drag law. The core deposits the grains on
// the grid (Phi, dPhi/dt, u_p, beta at cell centres), asks the solver to advance, and
// interpolates the air velocity and pressure gradient back to the grains; the force the
// air exerts on the grains per unit volume is S_p - (1 - Phi) grad P (Eq 17). The solver
// treats the drag implicitly, so that its step is bounded by its own Courant number and
// not by the drag relaxation time of the packed bed (about 1.5e-5 s). Its walls are the
// patches of the case's geometry (ModelContext::geometry), each with a treatment it chooses.

#include <array>
#include <span>
#include <vector>

namespace grainflow {

/// Cell-centred fields are stored x fastest: index (k * ny + j) * nx + i.
struct AirGrid {
  std::array<int, 3> cells{};  ///< number of cells along x, y, z
  double cell_size_m = 0;
  std::array<double, 3> origin_m{};  ///< lower corner of the grid
  std::array<bool, 3> periodic{};    ///< periodic along x, y, z
};

/// Grain quantities at cell centres, deposited by the core with a smooth kernel.
struct AirCoupling {
  std::span<const double> void_fraction;              ///< Phi, in (0, 1]
  std::span<const double> void_fraction_rate_per_s;   ///< dPhi/dt
  std::array<std::span<const double>, 3> grain_velocity_m_per_s;
  std::span<const double> exchange_coefficient_kg_per_m3_s;  ///< beta of the drag law
};

/// What the last advance() did, for the log and the closing reports.
struct AirStepReport {
  int pressure_iterations = 0;
  double pressure_residual = 0;         ///< relative residual of the pressure equation at exit
  double max_divergence_error_per_s = 0;  ///< max |div(Phi u) + dPhi/dt| after the step
};

class AirSolver {
 public:
  virtual ~AirSolver() = default;
  virtual AirGrid grid() const = 0;
  /// Largest step the air can take from its present state (its own Courant number).
  virtual double max_time_step_s() const = 0;
  /// Advances the air by dt with the grains frozen as given.
  virtual void advance(double dt_s, const AirCoupling& grains) = 0;
  virtual AirStepReport last_step() const = 0;
  /// The drag on the grains over the last step [N/m^3] at cell centres: minus the drag the
  /// solver applied to the air, assigned to cells so that the sum over cells of this times
  /// the cell volume is exactly minus the momentum per unit time the air received, and
  /// that no cell without grains carries any. The core hands it to the grains in each
  /// cell, which makes the exchange conserve momentum to round-off.
  virtual std::array<std::span<const double>, 3> drag_on_grains_N_per_m3() const = 0;
  /// Air velocity, pressure and pressure gradient at cell centres, after advance().
  virtual std::array<std::span<const double>, 3> velocity_m_per_s() const = 0;
  virtual std::span<const double> pressure_Pa() const = 0;
  virtual std::array<std::span<const double>, 3> pressure_gradient_Pa_per_m() const = 0;
  /// Gas properties the drag law needs.
  virtual double gas_density_kg_per_m3() const = 0;
  virtual double gas_viscosity_Pa_s() const = 0;
  virtual double ambient_pressure_Pa() const = 0;
  /// Everything advance() needs to go on exactly as it would have, for checkpoints.
  virtual std::vector<double> save_state() const = 0;
  virtual void restore_state(std::span<const double> state) = 0;
  /// The geometry changed (an event removed a patch): the solver takes the new state of
  /// ModelContext::geometry into account from its next advance() on.
  virtual void geometry_changed() {}
};

}  // namespace grainflow
