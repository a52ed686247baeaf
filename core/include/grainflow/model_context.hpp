#pragma once
// grainflow plugin SDK: what the core tells every model when it builds it.

#include <grainflow/geometry.hpp>

#include <Eigen/Core>

#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace grainflow {

/// The case-wide facts a model may need. Units are SI and in the names.
struct ModelContext {
  double particle_diameter_m = 0;           ///< diameter of the real grains, Dp
  double particle_density_kg_per_m3 = 0;    ///< density of the grain material, rho_p
  Eigen::Vector3d gravity_m_per_s2 = Eigen::Vector3d::Zero();
  /// The domain, its faces and patches, and which patches events have removed; owned by
  /// the core, alive as long as the model. Never null for a model the core builds.
  const Geometry* geometry = nullptr;
  double initial_spacing_m = 0;             ///< SPH lattice spacing, h0 = (m0/rho_b0)^(1/3)
  double initial_bulk_density_kg_per_m3 = 0;
  int dimensions = 3;                       ///< 3, or 2: the plane x-z, nothing varies along y
  bool with_air = false;                    ///< the case has an air model (else a vacuum)
  /// The model's name in the case: an observer's "name" (default its model's name), else
  /// the kind ("constitutive", "air", ...).
  std::string name;
  /// The folder of the case file, for parameters that name files relative to it.
  std::string case_directory;
  /// The ranks the case runs on (issue 35): how many, this one's number, and their MPI
  /// communicator as MPI_Comm_c2f gives it (MPI_Comm_f2c turns it back), for a model that
  /// calls a parallel library itself (the air's hypre solver); -1 where MPI is not running
  /// (one rank not started by a launcher, a build without MPI). An observer that only needs
  /// global sums uses ObserverView::ranks instead.
  int ranks = 1;
  int rank = 0;
  int mpi_communicator = -1;
  /// Messages go through the core's log; a model never prints by itself.
  std::function<void(std::string_view)> log_info = [](std::string_view) {};
  std::function<void(std::string_view)> log_warning = [](std::string_view) {};
};

/// Thrown by a model's constructor when parameters that passed the schema still do not
/// make sense together. `path` is relative to the model's "parameters" object, as a JSON
/// pointer ("/walls/2/min_m"); the core prefixes the file and the model's place in it.
class __attribute__((visibility("default"))) ParameterError : public std::invalid_argument {
 public:
  ParameterError(std::string path, const std::string& message)
      : std::invalid_argument(message), path_(std::move(path)) {}
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

}  // namespace grainflow
