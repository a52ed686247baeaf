#pragma once
// Two-way coupling of the grains with the air (paper sections 2.1-2.2, Eq 17-20).
//
// At each air step the grains are deposited on the air's grid with the SPH kernel, each
// particle's weights normalised to one, so that no grain volume is lost: the solid fraction,
// the void fraction Phi = 1 - solid fraction and its rate, the grain velocity, and the drag
// law's exchange coefficient beta per cell. The air then advances on its own step, with the
// drag implicit. The drag the air solver applied in each cell, with the opposite sign, is
// shared among the grains there in proportion to their volume in that cell, so that the
// momentum the grains receive is exactly what the air gave (to round-off). Each grain also
// feels the pressure gradient: the force per unit volume -(1 - Phi) grad P of Eq 17 is, per
// unit grain mass, -grad P / rho_p. The grains take as many of their own steps as fit in
// the air's step with these accelerations, held in the particle field
// air_acceleration_m_per_s2.
//
// On many ranks every rank holds the air's whole grid: each deposits its own particles, the
// cells' sums are added up over ranks, and every rank advances the same air from the same
// fields (the grid is not divided yet: issue 35, item 2), then gives its own particles their
// drag and pressure gradient.

#include "sph_solver.hpp"

#include <grainflow/air.hpp>
#include <grainflow/boundary.hpp>
#include <grainflow/drag.hpp>
#include <grainflow/model_context.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace grainflow {

class GrainAirExchange {
 public:
  GrainAirExchange(AirSolver& air, const DragLaw& drag, const Boundary& boundary, const ModelContext& context);

  /// The next exchange at t, with no void fraction rate from before it (when the clock
  /// restarts: the end of settling, a run from a vacuum's checkpoint).
  void start_at(double t_s) {
    next_time_s_ = t_s;
    previous_time_s_ = -1;
  }

  /// When the next air step is due; the grains must not step past it.
  double next_exchange_time_s() const { return next_time_s_; }
  /// Deposits the grains, advances the air by its own step and sets every grain's air
  /// acceleration in `solver`'s field air_acceleration_m_per_s2 (registered by the core).
  void exchange(SphSolver& solver, ParticleStore::FieldId air_acceleration);

  /// Momentum per unit time the grains and the air received in the last exchange [N].
  Eigen::Vector3d force_on_grains_N() const { return force_on_grains_N_; }
  Eigen::Vector3d force_on_air_N() const { return force_on_air_N_; }
  double last_air_time_step_s() const { return last_dt_s_; }
  std::uint64_t air_steps() const { return air_steps_; }

  /// Totals over the exchanges of this process (not carried by checkpoints): the pressure
  /// solver's work and where the wall time went.
  struct Totals {
    std::uint64_t exchanges = 0, pressure_iterations = 0;
    int max_pressure_iterations = 0;
    double max_pressure_residual = 0, simulated_s = 0;
    double deposit_wall_s = 0, air_solve_wall_s = 0, grid_to_grains_wall_s = 0;
  };
  const Totals& totals() const { return totals_; }
  const AirSolver& air() const { return air_; }

  /// Cell fields of the last exchange, for output: solid fraction, exchange coefficient.
  std::span<const double> solid_fraction() const { return solid_fraction_; }
  std::span<const double> exchange_coefficient_kg_per_m3_s() const { return beta_; }
  const AirGrid& grid() const { return grid_; }

  /// What a checkpoint must hold to go on exactly: the clock, the last void fraction (for
  /// its rate) and the air's own state; empty before the first air step.
  std::vector<double> save_state() const;
  void restore_state(std::span<const double> state);

 private:
  struct Weight {
    std::uint32_t cell;
    double weight;
  };
  void deposit(const SphSolver& solver);
  void append_cell_weights(const Eigen::Vector3d& x, double h, bool plates, std::vector<Weight>& list) const;
  void sum_solid_fraction_and_grain_velocity(const SphSolver& solver);
  void evaluate_exchange_coefficients();
  void apply_to_grains(SphSolver& solver, ParticleStore::FieldId air_acceleration);

  AirSolver& air_;
  const DragLaw& drag_;
  const Boundary& boundary_;
  ModelContext context_;
  AirGrid grid_;
  std::size_t cells_ = 0;
  CubicSplineKernel kernel_;

  // Per particle: its cells and normalised weights (offsets into weights_), and the lowest
  // and highest of its cells.
  std::vector<std::uint32_t> weight_offsets_;
  std::vector<Weight> weights_;
  std::vector<std::uint32_t> lowest_cell_, highest_cell_;
  /// Each thread's weights for its contiguous block of particles, kept between air steps
  /// so that the deposit allocates nothing once the lists have grown to size.
  std::vector<std::vector<Weight>> thread_weights_;
  // Per cell.
  std::vector<double> solid_fraction_, void_fraction_, previous_void_fraction_, void_fraction_rate_, beta_;
  std::array<std::vector<double>, 3> grain_velocity_;

  double next_time_s_ = 0, previous_time_s_ = -1, last_dt_s_ = 0;
  std::uint64_t air_steps_ = 0;
  Totals totals_;
  Eigen::Vector3d force_on_grains_N_ = Eigen::Vector3d::Zero(), force_on_air_N_ = Eigen::Vector3d::Zero();
};

}  // namespace grainflow
