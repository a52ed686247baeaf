#pragma once
// Helpers of the air solver's tests: a solver built from case parameters as the core builds
// it (validated against the plugin's schema, defaults filled in), and grain fields at the
// cell centres in plain arrays.

#include "communicator.hpp"
#include "geometry_builder.hpp"
#include "json_schema.hpp"
#include "projection_solver.hpp"

#include <grainflow/air.hpp>
#include <grainflow/model_context.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace grainflow::air_test {

/// Parameters with the schema's defaults filled in.
inline nlohmann::json resolve(const nlohmann::ordered_json& schema, const nlohmann::json& parameters) {
  return validate_json(schema, parameters, "", ValidationContext{"air test", nullptr});
}

/// A case's "geometry" section for a box with the given face types (the rest default).
inline nlohmann::json box(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
                          const nlohmann::json& faces = nlohmann::json::object()) {
  return {{"domain", {{"min_m", {min_m[0], min_m[1], min_m[2]}}, {"max_m", {max_m[0], max_m[1], max_m[2]}}}},
          {"faces", faces}};
}

/// The paper's domain with its flat hopper bottom and the slit open: plates from the side
/// walls to x = 30 and 70 mm at z = 100 mm.
inline nlohmann::json hopper(const nlohmann::json& faces = nlohmann::json::object()) {
  nlohmann::json g = box({0, 0, 0}, {0.1, 0.005, 0.25}, faces);
  g["patches"] = {{{"name", "hopper_bottom_left"}, {"min_m", {0, 0, 0.1}}, {"max_m", {0.03, 0.005, 0.1}}},
                  {{"name", "hopper_bottom_right"}, {"min_m", {0.07, 0, 0.1}}, {"max_m", {0.1, 0.005, 0.1}}}};
  return g;
}

/// The solver and the geometry it refers to, which it keeps alive.
struct AirOnGeometry {
  std::unique_ptr<Geometry> geometry;
  Communicator ranks;  ///< one rank unless given
  std::unique_ptr<projection::ProjectionSolver> solver;
  projection::ProjectionSolver* operator->() const { return solver.get(); }
  projection::ProjectionSolver& operator*() const { return *solver; }
  ModelContext context() const {
    ModelContext c;
    c.geometry = geometry.get();
    c.ranks = ranks.size();
    c.rank = ranks.rank();
    c.mpi_communicator = ranks.mpi_handle();
    return c;
  }
  /// Takes a patch away, as an event does.
  void remove(const std::string& patch) {
    geometry->removed[std::size_t(geometry->find(patch))] = true;
    solver->geometry_changed();
  }
};

inline AirOnGeometry make_solver(const nlohmann::json& parameters, const nlohmann::json& geometry,
                                 const Communicator& ranks = Communicator()) {
  static const auto schema = nlohmann::ordered_json::parse(projection::kParameterSchema);
  AirOnGeometry air;
  air.ranks = ranks;
  air.geometry = std::make_unique<Geometry>(geometry_from_json(geometry));
  air.solver = std::make_unique<projection::ProjectionSolver>(air.context(), resolve(schema, parameters));
  return air;
}

/// Grain fields at the cell centres; by default no grains (Phi = 1, no drag, no change).
struct Grains {
  std::vector<double> void_fraction, rate_per_s, beta;
  std::array<std::vector<double>, 3> velocity;

  explicit Grains(const AirGrid& grid)
      : void_fraction(cells(grid), 1.0), rate_per_s(cells(grid), 0.0), beta(cells(grid), 0.0),
        velocity{std::vector<double>(cells(grid), 0.0), std::vector<double>(cells(grid), 0.0),
                 std::vector<double>(cells(grid), 0.0)} {}

  AirCoupling coupling() const { return {void_fraction, rate_per_s, {velocity[0], velocity[1], velocity[2]}, beta}; }

  static std::size_t cells(const AirGrid& g) { return std::size_t(g.cells[0]) * g.cells[1] * g.cells[2]; }
};

inline std::size_t cell_index(const AirGrid& g, int i, int j, int k) {
  return (std::size_t(k) * g.cells[1] + std::size_t(j)) * g.cells[0] + std::size_t(i);
}

/// Centre of cell (i, j, k).
inline Eigen::Vector3d centre(const AirGrid& g, int i, int j, int k) {
  return Eigen::Vector3d(g.origin_m[0] + (i + 0.5) * g.cell_size_m, g.origin_m[1] + (j + 0.5) * g.cell_size_m,
                         g.origin_m[2] + (k + 0.5) * g.cell_size_m);
}

/// A hopper-like load on the paper's domain: grains leaving a blob near the bin floor and
/// arriving in one in the hopper (dPhi/dt of -0.5 and +0.3 per second at their centres), and
/// a packed bed (Phi = 0.4, beta = 3e4 kg/(m3 s)) for 100 mm < z < 180 mm.
inline void hopper_like_load(const AirGrid& grid, Grains& grains) {
  for (int k = 0; k < grid.cells[2]; ++k)
    for (int j = 0; j < grid.cells[1]; ++j)
      for (int i = 0; i < grid.cells[0]; ++i) {
        const std::size_t c = cell_index(grid, i, j, k);
        const Eigen::Vector3d x = centre(grid, i, j, k);
        const auto blob = [&](double cx, double cz, double r) {
          return std::exp(-((x[0] - cx) * (x[0] - cx) + (x[2] - cz) * (x[2] - cz)) / (r * r));
        };
        grains.rate_per_s[c] = -0.5 * blob(0.05, 0.02, 0.01) + 0.3 * blob(0.05, 0.15, 0.015);
        if (x[2] > 0.1 && x[2] < 0.18) {
          grains.void_fraction[c] = 0.4;
          grains.beta[c] = 3e4;
        }
      }
}

}  // namespace grainflow::air_test
