#pragma once
// Sampling the particle fields at arbitrary points by SPH interpolation (Eq 15), for grid
// output, probes and the air coupling's diagnostics.

#include "communicator.hpp"
#include "neighbour_list.hpp"
#include "sph_solver.hpp"

#include <grainflow/observer.hpp>

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace grainflow {

class ParticleSampler {
 public:
  /// Samples `points` (real particles and ghosts, so that walls are complete) with the
  /// solver's kernel and mass; in 2-D nothing varies along y and distances are in x-z.
  /// On many ranks `points` are this rank's particles and their ghosts only
  /// (SphSolver::own_pair_points()), and each sample adds up the ranks' parts: at(), at_many()
  /// and sample_grid() are then collective.
  ParticleSampler(std::span<const SphSolver::PairPoint> points, const SphSettings& settings,
                  const Communicator& ranks = Communicator());

  using Sample = FieldSample;  ///< packing fraction, Shepard weight, velocity, stress (observer.hpp)
  Sample at(const Eigen::Vector3d& x) const;
  std::vector<Sample> at_many(std::span<const Eigen::Vector3d> xs) const;

  /// This rank's Shepard sums at x: the sample's numerators, not yet divided by its weight.
  Sample sums_at(const Eigen::Vector3d& x) const;
  /// Adds up the ranks' sums of every sample (collective), then divides each by its weight.
  void complete(std::span<Sample> sums) const;

 private:
  std::span<const SphSolver::PairPoint> points_;
  Communicator ranks_;
  double mass_, density_;
  bool plane_;        ///< 2-D: the particles lie on the plane y = plane_y_m_
  double plane_y_m_;
  CellGrid grid_;
  std::vector<std::uint32_t> cell_start_, sorted_;
  CubicSplineKernel kernel_;
};

/// A uniform grid of cells (the air grid of the paper: 80 x 4 x 200 cells of 1.25 mm).
struct GridSpec {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
  double cell_size_m = 1.25e-3;
  std::array<int, 3> cells{};
  Eigen::Vector3d centre(int i, int j, int k) const {
    return origin_m + cell_size_m * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
  }
  std::size_t count() const { return std::size_t(cells[0]) * cells[1] * cells[2]; }
};

struct GridArray {
  std::string name;
  int components = 1;
  std::vector<double> values;  ///< cell-major (x fastest), components interleaved
};

/// The particle fields at every cell centre.
FieldGrid sample_grid(const ParticleSampler& sampler, const GridSpec& grid);
/// Packing fraction, velocity, stress and tau_zz of every cell, as arrays for output.
std::vector<GridArray> grid_arrays(const FieldGrid& grid);

/// Writes cell data as VTK ImageData (raw appended Float64), for ParaView and
/// python/grainflow.
void write_grid_vti(const std::filesystem::path& file, const GridSpec& grid, const std::vector<GridArray>& arrays);

}  // namespace grainflow
