#pragma once
// A whole run: the models and the particle bed built from a validated case, settling,
// the run to the end time, and every output file.

#include "case.hpp"
#include "checkpoint.hpp"
#include "grain_air_exchange.hpp"
#include "hopper_analysis.hpp"
#include "particle_store.hpp"
#include "sph_solver.hpp"

#include <grainflow/air.hpp>
#include <grainflow/boundary.hpp>
#include <grainflow/constitutive.hpp>
#include <grainflow/drag.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace grainflow {

struct RunOptions {
  std::filesystem::path output_directory;  ///< empty: the case's output.directory
  std::optional<double> until_s;           ///< overrides run.end_time_s
  std::filesystem::path from_checkpoint;   ///< start from this saved state instead of settling
  std::vector<std::string> command_line;   ///< recorded in run.json
};

/// Exit codes of `grainflow run`.
enum ExitCode : int { exit_ok = 0, exit_failed = 1, exit_input = 2, exit_interrupted = 130 };

class Simulation {
 public:
  /// Builds the models and the bed. Checks what the schemas cannot (geometry that spans
  /// several keys, the models' own cross-checks) and throws InputError. Writes nothing.
  explicit Simulation(const ResolvedCase& resolved);
  ~Simulation();

  /// Runs the case; returns an ExitCode.
  int run(const RunOptions& options);

  /// Reads a checkpoint into the particles, the solver's clock, the walls, the events, the
  /// analysis and the air (an air case from a vacuum's checkpoint starts its air at rest);
  /// throws InputError where it was written for another bed. Returns what it read.
  CheckpointInfo restore(const std::filesystem::path& file);

  /// The chosen plugins (kind, name, version, file), as run.json and checkpoints record them.
  nlohmann::json plugins() const;

  /// One step of the grains, preceded by the air's step when one is due: the air advances
  /// on its own, longer step and the grains divide it evenly. Returns the grains' step [s].
  double step();

  SphSolver& solver() { return *solver_; }
  /// The grain-air coupling; null in a vacuum.
  GrainAirExchange* exchange() { return exchange_.get(); }
  const nlohmann::json& config() const { return resolved_.config; }

 private:
  struct Event {
    double time_s;
    std::string remove_wall;
    bool done = false;
  };
  class Run;
  /// Takes a patch away for every model (an event, or a checkpoint written after one).
  void remove_patch(std::size_t patch);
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
  std::unique_ptr<HopperAnalysis> analysis_;
  std::vector<Event> events_;
};

/// Ctrl-C asks the running simulation to stop after the current step.
void install_interrupt_handler();
bool interrupt_requested();

/// The source revision the binary was built from ("unknown" outside a git checkout).
const char* git_revision();

}  // namespace grainflow
