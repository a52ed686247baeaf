#pragma once
// grainflow plugin SDK: interface of an observer (plugin kind "observer"), a measurement.
//
// A case lists its observers, each a plugin chosen by name with its parameters:
//   "observers": [{"model": "hopper"}, {"model": "mass_flow", "name": "outlet", "parameters": {"patch": "slit"}}]
// An observer reads the run through ObserverView (the particles, the geometry, the air's
// fields in air and the particle fields interpolated at any point), all read-only, and
// gives back its own columns of series.csv, its own entry of summary.json (under its name)
// and its own state in checkpoints, so that a continued run measures as a straight one.
// It changes nothing in the run: a case measures the same with or without it.
//
// An observer may also ask for the force on each patch of the geometry (uses_patch_forces():
// the core then attributes the wall ghosts' forces to their patches at every force
// evaluation, a second pass over the ghost pairs) and draw on the particle fields sampled
// on the case's output grid (ObserverView::grid, sampled on first use in a view).
//
// The core calls, in this order: columns() once; start() at t = 0 (the end of settling,
// or the start of a run without settling) or restore_state() when a run continues from a
// checkpoint that holds its state; after_step() after every step from then on; row() for
// every row of series.csv; summary() when the run ends (also when it fails or is stopped).
//
// On many (MPI) ranks every rank builds its own observers and calls them alike, but its view
// holds only the particles it owns: a measurement over the particles combines the ranks'
// parts through ObserverView::ranks (a count or a sum, an extreme, a median over all
// particles), while sample(), samples() and grid() are already global. Each of these is
// collective: every rank calls it at the same point with as many values, which a measurement
// whose decisions rest on global values (time, counts, sums) does by itself. An observer
// whose state holds only such values then has the same state on every rank, and rank 0's
// row, summary and checkpoint are the run's. On one rank every reduction returns its input.

#include <grainflow/air.hpp>
#include <grainflow/boundary.hpp>
#include <grainflow/geometry.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace grainflow {

/// The particle fields at a point, by SPH interpolation (Eq 15) over real particles and
/// wall ghosts.
struct FieldSample {
  double packing_fraction = 0;  ///< sum_j m0 W(x - x_j, h_j) / rho_p: falls to 0 across a free surface
  double weight = 0;            ///< Shepard sum_j V_j W(x - x_j, h_j); 0 where no particle reaches
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();  ///< sum_j V_j u_j W / weight
  std::array<double, 6> stress_Pa{};                           ///< likewise, xx yy zz xy yz zx
};

/// The particle fields sampled at the centres of the case's output grid (output.grid).
struct FieldGrid {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  ///< the lower corner of cell (0, 0, 0)
  double cell_size_m = 0;
  std::array<int, 3> cells{};
  std::vector<FieldSample> samples;  ///< one per cell, x fastest, then y, then z

  Eigen::Vector3d centre(int i, int j, int k) const {
    return origin_m + cell_size_m * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
  }
  const FieldSample& at(int i, int j, int k) const {
    return samples[(std::size_t(k) * std::size_t(cells[1]) + std::size_t(j)) * std::size_t(cells[0]) + std::size_t(i)];
  }
};

/// The air's state for observers, in air only.
struct AirView {
  const AirSolver* solver = nullptr;            ///< velocity, pressure, drag on the grains, grid
  std::span<const double> solid_fraction;       ///< the grains' 1 - Phi at the air's cell centres
};

/// Reductions over the ranks of a run on many ranks (each collective; on one rank, each
/// leaves its values as they are). The defaults are one rank's, for a view built by hand.
struct RankReduction {
  int ranks = 1;
  /// Each element summed over the ranks, in place, the same on every rank.
  std::function<void(std::span<double>)> sum = [](std::span<double>) {};
  /// Each element's smallest and largest over the ranks, in place.
  std::function<void(std::span<double>)> min = [](std::span<double>) {};
  std::function<void(std::span<double>)> max = [](std::span<double>) {};
  /// Every rank's values, one rank after another in rank order (each rank may give any
  /// number), on every rank: for a median or a fit over all particles.
  std::function<std::vector<double>(std::span<const double>)> gather = [](std::span<const double> mine) {
    return std::vector<double>(mine.begin(), mine.end());
  };
  double sum_of(double value) const {
    sum(std::span<double>(&value, 1));
    return value;
  }
};

/// What an observer sees, between two steps.
struct ObserverView {
  double time_s = 0;
  std::uint64_t steps = 0;
  ParticleView particles;                       ///< the real particles (on many ranks, this rank's); read, never write
  double particle_mass_kg = 0;                  ///< m0 of every particle (2-D: of the slab's depth)
  double total_mass_kg = 0;
  const Geometry* geometry = nullptr;
  const AirView* air = nullptr;                 ///< null in a vacuum
  /// The particle fields at a point (the core builds its interpolation on first use).
  std::function<FieldSample(const Eigen::Vector3d&)> sample;
  /// The same at many points at once (on many ranks one exchange for all of them).
  std::function<std::vector<FieldSample>(std::span<const Eigen::Vector3d>)> samples;
  /// The particle fields on the output grid (sampled on first use in this view).
  std::function<const FieldGrid&()> grid;
  /// The grains' force on each patch of the geometry, indexed like Geometry::patches [N]
  /// (2-D: on the slab's depth): the wall ghosts' pair forces of the last force evaluation
  /// (an image at an edge or corner shared among its patches, docs/model.md) plus the wall
  /// friction of the last step. Only for observers whose uses_patch_forces() is true; for
  /// the others, and before the first step, zero.
  std::function<const std::vector<Eigen::Vector3d>&()> patch_force_N;
  /// Sums, extremes and gathers over the ranks (see the top of this file).
  RankReduction ranks;
};

class Observer {
 public:
  virtual ~Observer() = default;
  /// Its columns of series.csv, names with units ("flow_rate_kg_per_s"), in the order
  /// row() gives them. Unique across the case's observers (the core checks).
  virtual std::vector<std::string> columns() const = 0;
  /// Whether it reads ObserverView::patch_force_N (the core then attributes the wall forces).
  virtual bool uses_patch_forces() const { return false; }
  /// Where its measurements start (t = 0, or a continued run without its state).
  virtual void start(const ObserverView& view) = 0;
  /// After every step (keep it cheap: a pass over the particles at most).
  virtual void after_step(const ObserverView& view) { (void)view; }
  /// Appends one value per column, for a row of series.csv at view.time_s.
  virtual void row(const ObserverView& view, std::vector<double>& values) = 0;
  /// Its entry of summary.json.
  virtual nlohmann::json summary(const ObserverView& view) const = 0;
  /// Everything it needs to go on measuring as it would have, for checkpoints.
  virtual nlohmann::json save_state() const = 0;
  virtual void restore_state(const nlohmann::json& state) = 0;
};

}  // namespace grainflow
