#pragma once
// A simulation set up from a validated case: the geometry, the models, the observers and
// the particle bed, and one step of the grains (with the air's when one is due). The run
// that drives it to the end time, with its outputs, is run.hpp.

#include "case.hpp"
#include "checkpoint.hpp"
#include "grain_air_exchange.hpp"
#include "observer_set.hpp"
#include "particle_store.hpp"
#include "sampler.hpp"
#include "sph_solver.hpp"
#include "viscosity_estimate.hpp"

#include <grainflow/air.hpp>
#include <grainflow/boundary.hpp>
#include <grainflow/constitutive.hpp>
#include <grainflow/drag.hpp>
#include <grainflow/geometry.hpp>
#include <grainflow/observer.hpp>

#include <cstddef>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace grainflow {

class Simulation {
 public:
  /// Builds the geometry, the models, the observers and the bed. Checks what the schemas
  /// cannot (geometry that spans several keys, the models' own cross-checks) and throws
  /// InputError. Writes nothing. `bed_particles_at_most` keeps only the bed's first
  /// particles (x fastest, so the floor's rows): `check` evaluates the first step on such a
  /// sample instead of allocating the whole bed. On the many ranks of `ranks` each rank
  /// holds its share of the bed (issue 35), which the first step sorts into the ranks' boxes.
  explicit Simulation(const ResolvedCase& resolved,
                      std::size_t bed_particles_at_most = std::numeric_limits<std::size_t>::max(),
                      const Communicator& ranks = Communicator());
  ~Simulation();

  /// Reads a checkpoint into the particles, the solver's clock, the geometry (removed
  /// patches), the events, the observers and the air (an air case from a vacuum's
  /// checkpoint starts its air at rest); throws InputError where it was written for another
  /// bed. Returns what it read.
  CheckpointInfo restore(const std::filesystem::path& file);
  /// Refuses (InputError) a case that cannot give a meaningful run: its first time step,
  /// with the rates evaluated on the initial state, is not finite or is below
  /// sph.min_time_step_s (a spacing of 1e-300 m, a particle density of 1e308 kg/m^3, a
  /// gravity of 1e308 m/s^2). Called before anything is written.
  void refuse_unrunnable_start();
  /// How much of a dense flow's shear stress the artificial viscosity would carry in this
  /// case, from the wave speeds of the last evaluation of the rates (after
  /// refuse_unrunnable_start(), the bed at rest).
  ArtificialViscosityEstimate artificial_viscosity_estimate() const;
  /// What a checkpoint of the present state holds besides the particles.
  CheckpointInfo checkpoint_info() const;

  /// The chosen plugins (kind, name, version, file), as run.json and checkpoints record them.
  nlohmann::json plugins() const;
  /// Logs a warning, once per library, for each chosen plugin built without optimisation.
  void warn_unoptimised_plugins() const;

  /// One step of the grains, preceded by the air's step when one is due: the air advances
  /// on its own, longer step and the grains divide it evenly. Returns the grains' step [s].
  double step();
  /// Removes the patches whose events are due at the present time; returns their names.
  std::vector<std::string> apply_due_events();
  /// t = 0 from now on (the end of settling): the solver's clock and the air's exchanges.
  void restart_clock();
  /// The observers measure from here (t = 0, after settling or without it).
  void start_measurements();

  /// The read-only view the observers see now (valid until the next call: its samples,
  /// grid and patch forces are computed on first use after each call).
  const ObserverView& observer_view();
  /// The output grid (output.grid over the domain), for grid files and ObserverView::grid.
  const GridSpec& output_grid() const { return output_grid_; }
  ObserverSet& observers() { return *observers_; }

  SphSolver& solver() { return *solver_; }
  /// The grain-air coupling; null in a vacuum.
  GrainAirExchange* exchange() { return exchange_.get(); }
  const ResolvedCase& resolved() const { return resolved_; }
  const nlohmann::json& config() const { return resolved_.config; }
  const Geometry& geometry() const { return geometry_; }
  /// The particles of the whole bed (more than the store holds when built with a sample).
  std::size_t bed_particle_count() const { return bed_particle_count_; }
  const ModelContext& context() const { return context_; }

 private:
  struct Event {
    double time_s;
    std::string remove_wall;
    bool done = false;
  };
  void check_plane_case() const;
  void create_models(const Communicator& ranks);
  void check_law_accepts_solver() const;
  void read_events();
  /// Takes a patch away for every model (an event, or a checkpoint written after one).
  void remove_patch(std::size_t patch);
  /// The grains' force on each patch (ObserverView::patch_force_N).
  void compute_patch_forces(std::vector<Eigen::Vector3d>& force_N) const;
  void build_observer_view();

  ResolvedCase resolved_;
  Geometry geometry_;  ///< before the models, which keep a pointer to it
  ModelContext context_;
  ModelPtr<ConstitutiveLaw> law_;
  ModelPtr<Boundary> boundary_;
  ModelPtr<DragLaw> drag_;
  ModelPtr<AirSolver> air_;
  ParticleStore store_;
  std::unique_ptr<SphSolver> solver_;
  std::unique_ptr<GrainAirExchange> exchange_;  ///< null in a vacuum
  std::unique_ptr<ObserverSet> observers_;
  std::vector<Event> events_;
  std::vector<std::string> removed_patches_;
  std::size_t bed_particle_count_ = 0;
  std::optional<AirView> air_view_;  ///< what observer_view() points the observers to, in air
  GridSpec output_grid_;
  ObserverView view_;
  /// What view_ computes on first use, cleared by every observer_view().
  struct ViewCache {
    std::vector<SphSolver::PairPoint> own_points;  ///< on many ranks, what the sampler reads
    std::unique_ptr<ParticleSampler> sampler;
    std::optional<FieldGrid> grid;
    std::optional<std::vector<Eigen::Vector3d>> patch_force_N;
  } view_cache_;
};

/// The source revision the binary was built from ("unknown" outside a git checkout).
const char* git_revision();

}  // namespace grainflow
