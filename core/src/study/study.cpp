#include "study.hpp"

#include "case.hpp"
#include "input_error.hpp"
#include "json_schema.hpp"
#include "bed.hpp"
#include "geometry_builder.hpp"
#include "communicator.hpp"
#include "run.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <set>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

const nlohmann::ordered_json& study_schema() {
  static const nlohmann::ordered_json schema = nlohmann::ordered_json::parse(R"json(
{
  "type": "object",
  "description": "A grainflow study.",
  "required": ["case"],
  "properties": {
    "description": {"type": "string", "default": "", "description": "Free text."},
    "case": {"type": "string", "description": "The base case file, relative to the study file."},
    "set": {"type": "array", "items": {"type": "string"}, "default": [],
      "description": "--set assignments (PATH=VALUE) of every run, the stage's too."},
    "output_directory": {"type": "string", "default": "",
      "description": "The folder of the runs' folders, relative to the working folder; empty: output/studies/<the study file's name without .json>. --out replaces it."},
    "stage": {"type": "object", "description": "A shared stage: the base case settled once (run.end_time_s = 0), every run branching from its settled.chk.", "properties": {
      "enabled": {"type": "boolean", "default": false, "description": "Settle once and branch every run from it."},
      "per_axes": {"type": "array", "items": {"type": "string"}, "default": [],
        "description": "Axes whose values change the settled bed (a law that settles a bed of its own, a resolution): one stage per combination of their values."},
      "set": {"type": "array", "items": {"type": "string"}, "default": [], "description": "--set assignments of the stage alone."}
    }},
    "axes": {"type": "array", "default": [], "description": "The variants' axes, in the order of the runs' folder names.",
      "items": {"type": "object", "required": ["name", "values"], "properties": {
        "name": {"type": "string", "description": "The axis (letters, digits, '.', '-', '_'; a column of study.csv)."},
        "values": {"type": "array", "minItems": 1, "description": "Its values.",
          "items": {"type": "object", "required": ["name", "set"], "properties": {
            "name": {"type": "string", "description": "The value's name (letters, digits, '.', '-', '_'; part of the folder names)."},
            "set": {"type": "array", "items": {"type": "string"}, "description": "Its --set assignments."}
          }}}
      }}},
    "combine": {"type": "string", "enum": ["product", "zip"], "default": "product",
      "description": "Every combination of the axes' values, or their first values together, their second, ... (axes of one length)."},
    "replicates": {"type": "integer", "unit": "1", "default": 1, "minimum": 1, "maximum": 10000,
      "description": "Runs of each variant, with run.seed = first_seed, first_seed + 1, ..."},
    "first_seed": {"type": "integer", "unit": "1", "default": 1, "minimum": 0, "maximum": 4294957295,
      "description": "The first replicate's run.seed (0: the unperturbed state)."},
    "threads_per_run": {"type": "integer", "unit": "1", "default": 1, "minimum": 1, "maximum": 4096,
      "description": "OpenMP threads of each run (run.threads); --threads replaces it."},
    "ranks_per_run": {"type": "integer", "unit": "1", "default": 1, "minimum": 1, "maximum": 1048576,
      "description": "MPI ranks of each run (issue 35): above 1 each run starts under mpirun -np N (sbatch --ntasks=N with --executor slurm); --ranks replaces it."},
    "jobs": {"type": "integer", "unit": "1", "default": 0, "minimum": 0, "maximum": 4096,
      "description": "Runs at once; 0: the cores over threads_per_run times ranks_per_run. --jobs replaces it."},
    "series_figure": {"type": "object", "description": "One column of the runs' series.csv drawn against time, a band per variant (figures/series_<column>.svg).", "properties": {
      "column": {"type": "string", "default": "", "description": "The column (flow_rate_kg_per_s, ...); empty: no such figure."},
      "unit": {"type": "string", "default": "", "description": "Its unit, for the axis."}
    }},
    "slurm": {"type": "object", "description": "The resources of each array task with --executor slurm (one run: ranks_per_run tasks of threads_per_run cores).", "properties": {
      "partition": {"type": "string", "default": "", "description": "sbatch --partition; empty: the cluster's default."},
      "time_limit": {"type": "string", "default": "", "description": "sbatch --time per run (e.g. 02:00:00); a run past it stops with its interrupted.chk, and the study submitted again continues it."},
      "arguments": {"type": "array", "items": {"type": "string"}, "default": [], "description": "Further sbatch options, e.g. --mem=4G or --account=NAME."}
    }},
    "metrics": {"type": "array", "default": [], "description": "The scalars of summary.json that study.md tabulates per variant, each with a figure (figures/metric_<k>_<name>.svg).",
      "items": {"type": "object", "required": ["name", "summary_key"], "properties": {
        "name": {"type": "string", "description": "The metric's name in study.md."},
        "summary_key": {"type": "string", "description": "Its dotted path in summary.json (a column of study.csv), e.g. hopper.mean_flow_rate_kg_per_s.value."},
        "unit": {"type": "string", "default": "", "description": "Its unit, for the table."},
        "reference": {"type": "number", "description": "A reference value (a paper's), for the table."},
        "band": {"type": "number", "minimum": 0, "description": "The reference's band: within reference +- band counts as a match."},
        "reference_source": {"type": "string", "default": "", "description": "Where the reference comes from."}
      }}}
  }
}
)json");
  return schema;
}

namespace {

/// Letters, digits, '.', '-', '_': safe in a folder name and a CSV header.
bool plain_name(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '.' || c == '-' || c == '_';
  });
}

/// One value of one axis, as the study gives it.
struct AxisValue {
  std::size_t axis = 0, index = 0;
  std::string name;
  std::vector<std::string> set;
};

/// The parts of a case that a settled bed's checkpoint carries: a run branching from a stage
/// must agree with it there. (The geometry may differ: a wider slit behind the closed gate
/// leaves the settled bed as it is; that a change does not is the study's to say.)
constexpr const char* kSettledKeys[] = {"/dimensions", "/material", "/bed"};

std::string joined(const std::vector<std::pair<std::string, std::string>>& values, const std::string& prefix) {
  std::string name = prefix;
  for (const auto& [axis, value] : values) name += (name.empty() ? "" : "_") + axis + "-" + value;
  return name;
}

/// Reads a validated study document into a Study, one part at a time; an error names the
/// study file and the JSON path (or the axes' values) at fault.
class StudyLoader {
 public:
  StudyLoader(const fs::path& file, const std::optional<fs::path>& output_directory, std::optional<int> ranks)
      : source_(file.string()),
        document_(validate_json(study_schema(), read_json_file(file), "", ValidationContext{source_, nullptr})),
        common_(document_["set"].get<std::vector<std::string>>()) {
    load_default_plugins(registry_);
    read_settings(file, output_directory, ranks);
    read_axes();
    for (const auto& axis : axes_)  // each value alone first, so that a bad one is named by itself
      for (const AxisValue& value : axis) resolve({value}, overrides_of({value}));
    read_stage_axes();
    make_runs();
    read_metrics();
  }

  Study take() { return std::move(study_); }

 private:
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw InputError(fmt::format("{}: {}: {}", source_, path, what));
  }

  void read_settings(const fs::path& file, const std::optional<fs::path>& output_directory, std::optional<int> ranks) {
    study_.file = file;
    study_.description = document_["description"];
    study_.case_file = fs::path(document_["case"].get<std::string>());
    if (study_.case_file.is_relative())
      study_.case_file = (fs::absolute(file).parent_path() / study_.case_file).lexically_normal();
    if (!fs::is_regular_file(study_.case_file))
      fail("/case", fmt::format("expected a case file, found \"{}\" missing", study_.case_file.string()));
    const std::string own = document_["output_directory"];
    // Absolute, so that the runs (and Slurm's tasks, wherever they start) find it.
    study_.output_directory = fs::absolute(output_directory ? *output_directory
                                           : own.empty()    ? fs::path("output") / "studies" / file.stem()
                                                            : fs::path(own))
                                  .lexically_normal();
    study_.series_figure_column = document_["series_figure"]["column"];
    study_.series_figure_unit = document_["series_figure"]["unit"];
    study_.slurm_partition = document_["slurm"]["partition"];
    study_.slurm_time_limit = document_["slurm"]["time_limit"];
    study_.slurm_arguments = document_["slurm"]["arguments"].get<std::vector<std::string>>();
    study_.threads_per_run = document_["threads_per_run"];
    study_.ranks_per_run = ranks.value_or(document_["ranks_per_run"].get<int>());
    if (study_.ranks_per_run > 1 && !MpiSession::built_with_mpi())
      fail(ranks ? "--ranks" : "/ranks_per_run",
           fmt::format("expected 1 in a grainflow built without MPI (GRAINFLOW_MPI=OFF), found {}", study_.ranks_per_run));
    study_.jobs = document_["jobs"];
  }

  void read_axes() {
    for (std::size_t a = 0; a < document_["axes"].size(); ++a) {
      const json& axis = document_["axes"][a];
      const std::string name = axis["name"];
      const std::string path = fmt::format("/axes/{}", a);
      if (!plain_name(name))
        fail(path + "/name", fmt::format("expected letters, digits, '.', '-' or '_', found \"{}\"", name));
      if (std::find(study_.axes.begin(), study_.axes.end(), name) != study_.axes.end())
        fail(path + "/name", fmt::format("expected a name no other axis has, found \"{}\" again", name));
      study_.axes.push_back(name);
      std::vector<AxisValue> values;
      std::set<std::string> seen;
      for (std::size_t v = 0; v < axis["values"].size(); ++v) {
        const json& value = axis["values"][v];
        const std::string value_name = value["name"];
        const std::string value_path = fmt::format("{}/values/{}/name", path, v);
        if (!plain_name(value_name))
          fail(value_path, fmt::format("expected letters, digits, '.', '-' or '_', found \"{}\"", value_name));
        if (!seen.insert(value_name).second)
          fail(value_path, fmt::format("expected a name no other value of axis \"{}\" has, found \"{}\" again", name,
                                       value_name));
        values.push_back(AxisValue{a, v, value_name, value["set"].get<std::vector<std::string>>()});
      }
      axes_.push_back(values);
    }
    if (document_["combine"] == "zip")
      for (std::size_t a = 1; a < axes_.size(); ++a)
        if (axes_[a].size() != axes_[0].size())
          fail(fmt::format("/axes/{}/values", a),
               fmt::format("expected {} values to zip with axis \"{}\", found {}", axes_[0].size(), study_.axes[0],
                           axes_[a].size()));
  }

  /// The variants: each a list of one value per axis, zipped or every combination.
  std::vector<std::vector<AxisValue>> variants() const {
    std::vector<std::vector<AxisValue>> variants;
    if (axes_.empty()) {
      variants.push_back({});
    } else if (document_["combine"] == "zip") {
      for (std::size_t k = 0; k < axes_[0].size(); ++k) {
        std::vector<AxisValue> variant;
        for (const auto& axis : axes_) variant.push_back(axis[k]);
        variants.push_back(variant);
      }
    } else {
      variants.push_back({});
      for (const auto& axis : axes_) {
        std::vector<std::vector<AxisValue>> longer;
        for (const auto& partial : variants)
          for (const AxisValue& value : axis) {
            longer.push_back(partial);
            longer.back().push_back(value);
          }
        variants = longer;
      }
    }
    return variants;
  }

  /// The study's own settings, then each value's.
  std::vector<std::string> overrides_of(const std::vector<AxisValue>& variant) const {
    std::vector<std::string> overrides = common_;
    for (const AxisValue& v : variant) overrides.insert(overrides.end(), v.set.begin(), v.set.end());
    return overrides;
  }

  std::vector<std::pair<std::string, std::string>> named(const std::vector<AxisValue>& variant) const {
    std::vector<std::pair<std::string, std::string>> values;
    for (const AxisValue& v : variant) values.emplace_back(study_.axes[v.axis], v.name);
    return values;
  }

  std::string described(const std::vector<AxisValue>& variant) const {
    std::string text;
    for (const AxisValue& v : variant)
      text += fmt::format("{}axis \"{}\" value \"{}\" (/axes/{}/values/{})", text.empty() ? "" : ", ",
                          study_.axes[v.axis], v.name, v.axis, v.index);
    return text.empty() ? std::string("the base case") : text;
  }

  /// A run's case as its run.json will record it; an error names the study, the axes' values
  /// and the case's message.
  json resolve(const std::vector<AxisValue>& variant, const std::vector<std::string>& overrides) {
    try {
      const ResolvedCase resolved = resolve_case(read_case(study_.case_file, overrides), registry_);
      // The geometry's and the bed's checks too (its lattice in the domain and off the walls
      // inside it), which a run meets only as it starts: none of the positions is kept.
      const json& c = resolved.config;
      bed_lattice(c["bed"], build_geometry(c["geometry"], c["dimensions"].get<int>(), resolved.source), resolved.source,
                  [](std::size_t) { return BedShare{0, 0}; });
      return resolved.config;
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}: {}", source_, described(variant), e.what()));
    }
  }

  void read_stage_axes() {
    const json& per_axes = document_["stage"]["per_axes"];
    for (std::size_t k = 0; k < per_axes.size(); ++k) {
      const std::string name = per_axes[k];
      const auto at = std::find(study_.axes.begin(), study_.axes.end(), name);
      if (at == study_.axes.end())
        fail(fmt::format("/stage/per_axes/{}", k), fmt::format("expected the name of an axis, found \"{}\"", name));
      stage_axes_.push_back(std::size_t(at - study_.axes.begin()));
    }
  }

  /// The name of the stage a variant branches from ("" for none), the stage made on first use.
  std::string stage_for(const std::vector<AxisValue>& variant) {
    const json& stage = document_["stage"];
    if (!stage["enabled"].get<bool>()) return "";
    std::vector<AxisValue> chosen;
    for (const AxisValue& v : variant)
      if (std::find(stage_axes_.begin(), stage_axes_.end(), v.axis) != stage_axes_.end()) chosen.push_back(v);
    const std::string name = joined(named(chosen), "stage");
    if (stage_of_name_.count(name)) return name;
    StudyRun run;
    run.name = name;
    run.axis_values = named(chosen);
    run.overrides = overrides_of(chosen);
    for (const auto& s : stage["set"]) run.overrides.push_back(s);
    run.overrides.push_back("run.end_time_s=0");
    run.resolved_case = resolve(chosen, run.overrides);
    stage_of_name_[name] = study_.stages.size();
    study_.stages.push_back(run);
    return name;
  }

  /// A run branching from a stage must agree with the stage's settled bed.
  void check_against_stage(const StudyRun& run, const std::vector<AxisValue>& variant) const {
    const json& settled = study_.stages[stage_of_name_.at(run.stage)].resolved_case;
    for (const char* key : kSettledKeys) {
      const json::json_pointer pointer(key);
      if (run.resolved_case[pointer] != settled[pointer])
        throw InputError(fmt::format(
            "{}: {}: expected {} as the shared stage \"{}\" settles it, found it changed: add the axis that "
            "changes it to /stage/per_axes",
            source_, described(variant), key, run.stage));
    }
  }

  /// Every variant times the seeds, listed (and so launched) seed by seed, so that a study
  /// stopped partway has as many replicates of every variant as it got to, not all of some
  /// variants and none of the others.
  void make_runs() {
    const std::uint32_t first_seed = document_["first_seed"], replicates = document_["replicates"];
    std::vector<std::vector<StudyRun>> runs_of_variant;
    for (const auto& variant : variants()) {
      std::vector<StudyRun>& runs = runs_of_variant.emplace_back();
      const auto values = named(variant);
      const std::string stage_name = stage_for(variant);
      for (std::uint32_t k = 0; k < replicates; ++k) {
        StudyRun run;
        run.seed = first_seed + k;
        run.name = joined(values, "") + (values.empty() ? "" : "_") + fmt::format("seed{}", run.seed);
        run.axis_values = values;
        run.overrides = overrides_of(variant);
        run.overrides.push_back(fmt::format("run.seed={}", run.seed));
        run.stage = stage_name;
        run.resolved_case = resolve(variant, run.overrides);
        if (!stage_name.empty()) check_against_stage(run, variant);
        runs.push_back(run);
      }
    }
    for (std::uint32_t k = 0; k < replicates; ++k)
      for (auto& runs : runs_of_variant) study_.runs.push_back(std::move(runs[k]));
  }

  void read_metrics() {
    for (std::size_t m = 0; m < document_["metrics"].size(); ++m) {
      const json& metric = document_["metrics"][m];
      StudyMetric parsed{metric["name"], metric["summary_key"], metric["unit"], std::nullopt, std::nullopt,
                         metric["reference_source"]};
      if (metric.contains("reference")) parsed.reference = metric["reference"].get<double>();
      if (metric.contains("band")) parsed.band = metric["band"].get<double>();
      if (parsed.band && !parsed.reference)
        fail(fmt::format("/metrics/{}/band", m), "expected a reference beside the band, found none");
      study_.metrics.push_back(parsed);
    }
  }

  std::string source_;
  json document_;
  std::vector<std::string> common_;  ///< the study's "set", applied to every run
  PluginRegistry registry_;
  Study study_;
  std::vector<std::vector<AxisValue>> axes_;
  std::vector<std::size_t> stage_axes_;
  std::map<std::string, std::size_t> stage_of_name_;
};

}  // namespace

Study load_study(const fs::path& file, const std::optional<fs::path>& output_directory, std::optional<int> ranks) {
  return StudyLoader(file, output_directory, ranks).take();
}

const char* run_state_name(RunState state) {
  switch (state) {
    case RunState::pending: return "pending";
    case RunState::done: return "done";
    case RunState::interrupted: return "interrupted";
    case RunState::failed: return "failed";
    case RunState::killed: return "killed";
    case RunState::incomplete: return "incomplete";
    case RunState::changed: return "changed";
  }
  return "?";
}

fs::path newest_periodic_checkpoint(const fs::path& run_folder) {
  fs::path newest;
  double newest_time_s = -1;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_folder / "checkpoints", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() < 7 || name.rfind("t_", 0) != 0 || name.substr(name.size() - 4) != ".chk") continue;
    char* end = nullptr;
    const std::string time_text = name.substr(2, name.size() - 6);
    const double time_s = std::strtod(time_text.c_str(), &end);
    if (end != time_text.c_str() + time_text.size() || time_s <= newest_time_s) continue;
    newest_time_s = time_s;
    newest = entry.path();
  }
  return newest;
}

void set_wall_time(json& record, const json& this_part_s, const std::string& continued_from, const json& earlier_wall_time_s) {
  if (continued_from.empty()) {
    record["wall_time_s"] = this_part_s;
    return;
  }
  record["continued_from"] = continued_from;
  record["wall_time_of_this_part_s"] = this_part_s;
  record["wall_time_s"] = this_part_s.is_number() && earlier_wall_time_s.is_number()
                              ? json(this_part_s.get<double>() + earlier_wall_time_s.get<double>())
                              : json();
}

RunState run_state(const Study& study, const StudyRun& run) {
  const fs::path folder = run_folder(study, run);
  if (!fs::exists(folder / "run.json")) return fs::exists(folder) && !fs::is_empty(folder) ? RunState::incomplete
                                                                                         : RunState::pending;
  json recorded;
  try {
    recorded = read_json_file(folder / "run.json").at("case");
  } catch (const std::exception&) {
    return RunState::incomplete;
  }
  // What does not change the results is left out (a run of a refused law got past the refusal).
  if (results_relevant_case(recorded) != results_relevant_case(run.resolved_case)) return RunState::changed;
  // The same case, stopped without a summary that says how: continued from its newest
  // periodic checkpoint if it has one (a restart is exact, tests/test_hopper.cpp).
  const auto killed_or_incomplete = [&] {
    return newest_periodic_checkpoint(folder).empty() ? RunState::incomplete : RunState::killed;
  };
  if (!fs::exists(folder / "summary.json")) return killed_or_incomplete();
  std::string status;
  try {
    status = read_json_file(folder / "summary.json").value("status", "");
  } catch (const std::exception&) {
    return killed_or_incomplete();
  }
  if (status == "done") return RunState::done;
  if (status.rfind("interrupted", 0) == 0)  // "interrupted" or "interrupted while settling"
    return fs::exists(folder / "interrupted.chk") ? RunState::interrupted : killed_or_incomplete();
  return RunState::failed;
}

}  // namespace grainflow
