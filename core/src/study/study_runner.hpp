#pragma once
// Running a study (study.hpp) on this machine, and its results (study.csv, study.md).

#include "study.hpp"

#include <filesystem>
#include <optional>
#include <vector>

namespace grainflow {

struct StudyOptions {
  std::optional<int> jobs;           ///< --jobs: runs at once (else the study's, else the cores over threads)
  std::optional<int> threads;        ///< --threads: OpenMP threads per run (else the study's)
  bool dry_run = false;              ///< list the runs, their state and command; run nothing
  bool report_only = false;          ///< rebuild study.csv and study.md from the folders
  bool rerun_failed = false;         ///< run failed runs again (their folders set aside first)
  /// --reuse-from: other studies' folders whose finished runs of the same resolved case (and,
  /// for a run that branches from a stage, the same settled bed) are copied in before planning.
  std::vector<std::filesystem::path> reuse_from;
  /// Where the runs run: here, as child processes, or as Slurm array jobs (sbatch).
  enum class Executor { local, slurm } executor = Executor::local;
  std::filesystem::path executable;  ///< the grainflow program the runs use
};

/// Runs what the study's folders do not hold yet (stages first), then writes study.csv and
/// study.md. Local: concurrently, never more threads than cores unless told; returns 0 when
/// every run is done, 1 when one failed, 130 when interrupted (every run then stopped with
/// its interrupted.chk, and the next call continues them). Slurm: submits the stages as one
/// array job and the runs as another that depends on it, and returns 0 once submitted.
int run_study(const Study& study, const StudyOptions& options);

/// study.csv and study.md from the runs' folders and the study's record of them.
void write_study_report(const Study& study);

}  // namespace grainflow
