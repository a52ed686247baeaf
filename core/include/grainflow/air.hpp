#pragma once
// grainflow plugin SDK: interface of an air solver (plugin kind "air").
// The volume-averaged air of the paper's section 2.2 on a uniform Cartesian grid. The core
// deposits the grains on the grid, asks the solver to advance, and interpolates the air's
// velocity and pressure gradient back to the grains.

#include <Eigen/Core>

#include <array>
#include <span>

namespace grainflow {

struct AirGrid {
  std::array<int, 3> cells{};          ///< number of cells per axis
  double cell_size_m = 0;
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
};

/// Grain quantities per cell centre, deposited by the core with a smooth kernel.
struct AirCoupling {
  std::span<const double> void_fraction;                 ///< Phi
  std::span<const double> void_fraction_rate_per_s;      ///< dPhi/dt
  std::array<std::span<const double>, 3> grain_velocity_m_per_s;
  std::span<const double> exchange_coefficient_kg_per_m3_s;  ///< beta of the drag law
};

class AirSolver {
 public:
  virtual ~AirSolver() = default;
  virtual AirGrid grid() const = 0;
  /// Largest step the air can take on its own (its Courant number).
  virtual double max_time_step_s() const = 0;
  /// Advances the air by dt with the grains frozen as given.
  virtual void advance(double dt_s, const AirCoupling& grains) = 0;
  /// Air velocity and pressure gradient at cell centres, after advance().
  virtual std::array<std::span<const double>, 3> velocity_m_per_s() const = 0;
  virtual std::array<std::span<const double>, 3> pressure_gradient_Pa_per_m() const = 0;
};

}  // namespace grainflow
