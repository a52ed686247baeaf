#pragma once
// A run: a simulation driven from its start (the lattice, or a checkpoint) through settling
// and the time loop to the end time, with every output file in its folder.
//
//   set-up      Simulation (simulation.hpp): geometry, models, observers, bed
//   output      the folder, run.json, the log (Run::prepare_output)
//   settling    from the lattice at rest until the bed is still; t = 0 there (Run::settle)
//   time loop   steps, events, rows, snapshots, grids, checkpoints (Run::run_to_end, on the
//               OutputSchedule)
//   summary     summary.json: the core's entries and each observer's (Run::finish)

#include "simulation.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace grainflow {

struct RunOptions {
  std::filesystem::path output_directory;  ///< empty: the case's output.directory
  std::optional<double> until_s;           ///< overrides run.end_time_s
  std::filesystem::path from_checkpoint;   ///< start from this saved state instead of settling
  std::vector<std::string> command_line;   ///< recorded in run.json
  /// A folder holding another run's outputs is refused unless this is set (they are cleared
  /// first) or the run continues that run (the same resolved case, from its own checkpoint).
  bool overwrite = false;
};

/// Exit codes of `grainflow run`.
/// exit_output: an output file could not be written (a full disk; the message names the file
/// and the system's reason; the last good checkpoint is kept).
/// exit_memory: the system would not give the memory the case needs (AllocationError: how
/// much and what for; before anything is written where the probe of the estimate or the
/// building of the bed and models meets it).
enum ExitCode : int {
  exit_ok = 0,
  exit_failed = 1,
  exit_input = 2,
  exit_output = 3,
  exit_memory = 4,
  exit_interrupted = 130
};

/// The folder the run writes into: --out, else the case's output.directory.
std::filesystem::path run_output_folder(const ResolvedCase& resolved, const RunOptions& options);

/// Whether `checkpoint` is one of `run_folder`'s own: in the folder (interrupted.chk,
/// settled.chk) or its checkpoints/ (t_<time>.chk). Compares the folders themselves, so a
/// folder named seed1 does not claim seed10's checkpoints.
bool checkpoint_of_run_folder(const std::filesystem::path& checkpoint, const std::filesystem::path& run_folder);

/// Throws InputError when the run's folder holds another run's outputs, unless --overwrite
/// is given (run() clears them, once the checkpoint has been read) or the run continues
/// that run (the same resolved case, from a checkpoint in that folder). Needs no particles:
/// `grainflow run` calls it before the bed is built, and run() again before writing.
void refuse_another_runs_folder(const ResolvedCase& resolved, const RunOptions& options);

/// Runs the case the simulation was built from (with the case's run.threads); returns an
/// ExitCode. Throws InputError for a checkpoint that does not fit, before writing anything.
int run(Simulation& simulation, const RunOptions& options);

/// Ctrl-C (or SIGTERM) asks the running simulation to stop after the current step.
void install_interrupt_handler();
bool interrupt_requested();

}  // namespace grainflow
