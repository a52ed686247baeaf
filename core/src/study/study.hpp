#pragma once
// Studies (`grainflow study STUDY.json`, docs/studies.md): a base case, an optional shared
// stage that settles once, and axes of named values (each value one or several --set
// assignments) combined as a product or zipped, times a number of replicates (run.seed).
// Every run is resolved and validated when the study is loaded, before anything runs.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace grainflow {

const nlohmann::ordered_json& study_schema();

/// One metric the study's table reports: a scalar of summary.json and, where the study gives
/// one, its reference value and band.
struct StudyMetric {
  std::string name;
  std::string summary_key;  ///< dotted path into summary.json ("hopper.mean_flow_rate_kg_per_s.value")
  std::string unit;
  std::optional<double> reference, band;
  std::string reference_source;
};

/// One `grainflow run` of the study: the shared stage, or a variant and seed.
struct StudyRun {
  std::string name;                                              ///< its folder under the study's
  std::vector<std::pair<std::string, std::string>> axis_values;  ///< (axis, value) in the axes' order
  std::uint32_t seed = 0;
  std::vector<std::string> overrides;  ///< the --set assignments, in order
  std::string stage;                   ///< the stage run it branches from ("" none, or it is one)
  nlohmann::json resolved_case;        ///< the case as the run will record it (run.json's "case")
};

struct Study {
  std::filesystem::path file;              ///< the study file
  std::string description;
  std::filesystem::path case_file;         ///< the base case, as the runs are given it
  std::filesystem::path output_directory;  ///< where every run's folder goes
  std::vector<std::string> axes;           ///< the axes' names, in order
  std::vector<StudyRun> stages;            ///< shared stages (one, or one per value of per_axes)
  std::vector<StudyRun> runs;              ///< the variants times the seeds
  std::vector<StudyMetric> metrics;
  std::string series_figure_column, series_figure_unit;  ///< series.csv's column drawn over time ("" none)
  std::string slurm_partition, slurm_time_limit;  ///< sbatch --partition, --time ("" Slurm's default)
  std::vector<std::string> slurm_arguments;       ///< further sbatch options
  int threads_per_run = 1;
  int ranks_per_run = 1;  ///< MPI ranks of each run (1: no launcher; issue 35)
  int jobs = 0;  ///< concurrent runs (0: the cores over threads_per_run times ranks_per_run)
};

/// Reads and validates a study file and resolves every run against the base case; throws
/// InputError naming the study file, the JSON path and, for a bad value, its axis and value.
/// `output_directory` (from --out) replaces the study's own, `ranks` (from --ranks) its
/// ranks_per_run; on many ranks a run that grainflow cannot divide is refused here, naming it.
Study load_study(const std::filesystem::path& file, const std::optional<std::filesystem::path>& output_directory,
                 std::optional<int> ranks = std::nullopt);

/// What a run's folder holds, against the run's resolved case.
enum class RunState {
  pending,      ///< nothing there yet
  done,         ///< finished (summary.json status "done") with the same case
  interrupted,  ///< stopped with its interrupted.chk: to be continued from it
  failed,       ///< ended without finishing (unstable, not settled, bad input)
  killed,       ///< killed before it wrote its summary, with a periodic checkpoint: to be continued from the newest
  incomplete,   ///< started and killed before it wrote its summary, with no checkpoint: to be run again
  changed,      ///< holds a run of another resolved case: to be set aside and run again
};
const char* run_state_name(RunState state);
RunState run_state(const Study& study, const StudyRun& run);
/// The newest of a run folder's periodic checkpoints (checkpoints/t_<time>.chk, by their
/// time), or an empty path if it has none. Checkpoints are written atomically, so the newest
/// is whole even in the folder of a run killed with SIGKILL.
std::filesystem::path newest_periodic_checkpoint(const std::filesystem::path& run_folder);

/// Sets a run's record's wall time from the part that just ended (`this_part_s`, seconds or
/// null). A run continued in place (`continued_from`, the checkpoint; empty: not continued)
/// records the whole run's, this part's plus `earlier_wall_time_s` (null where either is
/// unknown), beside `continued_from` and `wall_time_of_this_part_s`.
void set_wall_time(nlohmann::json& record, const nlohmann::json& this_part_s, const std::string& continued_from,
                   const nlohmann::json& earlier_wall_time_s);

/// The folder of a run.
inline std::filesystem::path run_folder(const Study& study, const StudyRun& run) {
  return study.output_directory / run.name;
}

}  // namespace grainflow
