// study.csv (one row per run: its axes, seed, status, wall time and every scalar of its
// summary.json) and study.md (per variant: mean, standard error and n of the study's
// metrics over the replicates, beside the reference and its band).
#include "study_runner.hpp"

#include "case.hpp"
#include "output_file.hpp"
#include "study_figures.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Every scalar of `value` under a dotted name ("hopper.mean_flow_rate_kg_per_s.value",
/// "force_balance.wall_force_N.2"), in the order met.
void flatten(const json& value, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  if (value.is_object()) {
    for (const auto& [key, item] : value.items()) flatten(item, prefix.empty() ? key : prefix + "." + key, out);
  } else if (value.is_array()) {
    for (std::size_t k = 0; k < value.size(); ++k) flatten(value[k], prefix + "." + std::to_string(k), out);
  } else {
    out.emplace_back(prefix, value);
  }
}

std::string csv_cell(const json& value) {
  if (value.is_null()) return "";
  if (value.is_number_float()) return fmt::format("{:.10g}", value.get<double>());
  if (!value.is_string()) return value.dump();
  const std::string text = value.get<std::string>();
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

/// What study.csv and study.md know of one run.
struct RunResult {
  std::string status;
  json exit_code, wall_time_s;
  std::map<std::string, json> scalars;
  std::vector<std::string> keys;  ///< the scalars' names in summary.json's order
};

RunResult result_of(const Study& study, const StudyRun& run, const json& record) {
  RunResult r;
  const RunState state = run_state(study, run);
  r.status = run_state_name(state);
  const fs::path summary_file = run_folder(study, run) / "summary.json";
  if (state != RunState::pending && state != RunState::changed && state != RunState::incomplete &&
      state != RunState::killed && fs::exists(summary_file)) {
    const json summary = read_json_file(summary_file);
    r.status = summary.value("status", r.status);
    std::vector<std::pair<std::string, json>> scalars;
    flatten(summary, "", scalars);
    for (auto& [k, v] : scalars) {
      r.keys.push_back(k);
      r.scalars[k] = v;
    }
  }
  // A run under way: its folder has no summary yet, the study's record says so.
  if ((state == RunState::incomplete || state == RunState::killed) && record.value("status", "") == "running")
    r.status = "running";
  r.exit_code = record.value("exit_code", json());
  r.wall_time_s = record.value("wall_time_s", json());
  return r;
}

std::string number_text(double v) { return fmt::format("{:.4g}", v); }

/// A file name from a metric's name: lower case, other characters as '_'.
std::string slug(const std::string& name) {
  std::string out;
  for (unsigned char c : name) out += std::isalnum(c) ? char(std::tolower(c)) : '_';
  return out;
}

/// (t [s], value) of one column of a run's series.csv; empty if it has no such column.
std::vector<std::pair<double, double>> series_column(const fs::path& file, const std::string& column) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) return {};
  const auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::stringstream s(text);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
    return cells;
  };
  const std::vector<std::string> names = split(line);
  const auto at = std::find(names.begin(), names.end(), column);
  if (names.empty() || names[0] != "t_s" || at == names.end()) return {};
  const std::size_t index = std::size_t(at - names.begin());
  std::vector<std::pair<double, double>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    if (cells.size() <= index) continue;
    try {
      rows.emplace_back(std::stod(cells[0]), std::stod(cells[index]));
    } catch (const std::exception&) {
      // a row cut off mid-write (a run killed) is skipped
    }
  }
  return rows;
}

/// Every run's result in the study's order, and the summary scalars' names in the order first met.
std::vector<RunResult> collect_results(const Study& study, std::vector<std::string>& columns) {
  json records = json::object();
  if (fs::exists(study.output_directory / "study_runs.json"))
    records = read_json_file(study.output_directory / "study_runs.json").value("runs", json::object());
  std::vector<RunResult> results;
  std::map<std::string, bool> known;
  for (const StudyRun& run : study.runs) {
    // A run submitted to Slurm: its array task's record, once the task has ended.
    json record = records.value(run.name, json::object());
    const fs::path slurm_record = study.output_directory / "slurm" / "records" / (run.name + ".json");
    if (record.value("status", "") == "submitted" && fs::exists(slurm_record)) {
      json ended = read_json_file(slurm_record);
      // A continued run: the whole run's wall time, or none where its earlier parts' are unknown.
      if (record.contains("continued_from") && record["continued_from"].is_string())
        set_wall_time(ended, ended.value("wall_time_s", json()), record["continued_from"].get<std::string>(),
                      record.value("earlier_wall_time_s", json()));
      record = ended;
    }
    results.push_back(result_of(study, run, record));
    for (const std::string& k : results.back().keys)
      if (!known[k]) {
        known[k] = true;
        columns.push_back(k);
      }
  }
  return results;
}

void write_study_csv(const Study& study, const std::vector<RunResult>& results, const std::vector<std::string>& columns) {
  std::ostringstream csv;
  csv << "run";
  for (const auto& axis : study.axes) csv << "," << axis;
  csv << ",seed,status,exit_code,wall_time_s";
  for (const auto& c : columns) csv << "," << c;
  csv << "\n";
  for (std::size_t k = 0; k < study.runs.size(); ++k) {
    const StudyRun& run = study.runs[k];
    const RunResult& r = results[k];
    csv << run.name;
    for (const auto& [axis, value] : run.axis_values) csv << "," << value;
    csv << "," << run.seed << "," << csv_cell(r.status) << "," << csv_cell(r.exit_code) << ","
        << csv_cell(r.wall_time_s);
    for (const auto& c : columns) csv << "," << (r.scalars.count(c) ? csv_cell(r.scalars.at(c)) : "");
    csv << "\n";
  }
  write_file_atomically(study.output_directory / "study.csv", csv.str());
}

using AxisValues = std::vector<std::pair<std::string, std::string>>;

/// The variants in the order of their first runs, each with its runs' indices.
struct Variants {
  std::vector<AxisValues> list;
  std::map<AxisValues, std::vector<std::size_t>> runs_of;

  explicit Variants(const Study& study) {
    for (std::size_t k = 0; k < study.runs.size(); ++k) {
      auto& runs = runs_of[study.runs[k].axis_values];
      if (runs.empty()) list.push_back(study.runs[k].axis_values);
      runs.push_back(k);
    }
  }
};

/// study.md's title and the line that counts the runs by status.
std::string report_header(const Study& study, const std::vector<RunResult>& results) {
  std::ostringstream md;
  md << "# Study " << study.file.filename().string() << "\n\n";
  if (!study.description.empty()) md << study.description << "\n\n";
  std::map<std::string, int> by_status;
  for (const RunResult& r : results) ++by_status[r.status];
  std::string counts;
  for (const auto& [status, n] : by_status) counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", n, status);
  md << fmt::format("Base case `{}`, {} run(s): {}.", study.case_file.string(), results.size(), counts);
  md << " Means over the finished replicates (status done), with the standard error of the mean "
        "(sample standard deviation over sqrt(n)); rebuilt by `grainflow study "
     << study.file.filename().string() << " --report`.\n";
  return md.str();
}

/// One variant's row of a metric's table: n, mean, standard error, min, max (and the band).
std::string metric_row(const StudyMetric& metric, const AxisValues& variant, std::size_t runs,
                       const std::vector<double>& values) {
  std::string row;
  for (const auto& [axis, value] : variant) row += "| " + value + " ";
  row += fmt::format("| {} ({}) ", values.size(), runs);
  if (values.empty()) return row + "| | | | |" + (metric.band ? " |" : "") + "\n";
  double mean = 0, lo = values[0], hi = values[0];
  for (double v : values) {
    mean += v / double(values.size());
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  double square_sum = 0;
  for (double v : values) square_sum += (v - mean) * (v - mean);
  const std::string error =
      values.size() > 1 ? number_text(std::sqrt(square_sum / double(values.size() - 1) / double(values.size()))) : "";
  row += fmt::format("| {} | {} | {} | {} |", number_text(mean), error, number_text(lo), number_text(hi));
  if (metric.band) row += std::abs(mean - *metric.reference) <= *metric.band ? " yes |" : " no |";
  return row + "\n";
}

/// A metric's section of study.md: its reference, its table over the variants, its figure.
std::string metric_section(const Study& study, std::size_t m, const Variants& variants,
                           const std::vector<RunResult>& results, const FigureVariants& names,
                           const fs::path& figures) {
  const StudyMetric& metric = study.metrics[m];
  std::ostringstream md;
  md << fmt::format("\n## {}{}\n\n`{}`", metric.name, metric.unit.empty() ? "" : " [" + metric.unit + "]",
                    metric.summary_key);
  if (metric.reference)
    md << fmt::format("; reference {}{}{}", number_text(*metric.reference),
                      metric.band ? " +- " + number_text(*metric.band) : "",
                      metric.reference_source.empty() ? "" : " (" + metric.reference_source + ")");
  md << "\n\n";
  for (const auto& axis : study.axes) md << "| " << axis << " ";
  md << "| n (of runs) | mean | standard error | min | max |" << (metric.band ? " within the band |" : "") << "\n";
  for (std::size_t a = 0; a < study.axes.size(); ++a) md << "|---";
  md << "|---|---|---|---|---|" << (metric.band ? "---|" : "") << "\n";
  std::vector<std::vector<double>> figure_values;
  for (const auto& variant : variants.list) {
    std::vector<double> values;
    for (std::size_t k : variants.runs_of.at(variant)) {
      const RunResult& r = results[k];
      if (r.status == "done" && r.scalars.count(metric.summary_key) && r.scalars.at(metric.summary_key).is_number())
        values.push_back(r.scalars.at(metric.summary_key).get<double>());
    }
    md << metric_row(metric, variant, variants.runs_of.at(variant).size(), values);
    figure_values.push_back(std::move(values));
  }
  const std::string figure = fmt::format("metric_{}_{}.svg", m + 1, slug(metric.name));
  write_metric_figure(figures / figure, metric, names, figure_values);
  md << fmt::format("\n![{}](figures/{})\n", metric.name, figure);
  return md.str();
}

/// One column of series.csv over time, a band per variant.
std::string series_section(const Study& study, const Variants& variants, const std::vector<RunResult>& results,
                           const FigureVariants& names, const fs::path& figures) {
  std::vector<std::vector<std::vector<std::pair<double, double>>>> series;
  for (const auto& variant : variants.list) {
    series.emplace_back();
    for (std::size_t k : variants.runs_of.at(variant))
      if (results[k].status == "done") {
        auto rows = series_column(run_folder(study, study.runs[k]) / "series.csv", study.series_figure_column);
        if (!rows.empty()) series.back().push_back(std::move(rows));
      }
  }
  const std::string figure = "series_" + slug(study.series_figure_column) + ".svg";
  write_series_band_figure(figures / figure, study.series_figure_column, study.series_figure_unit, names, series);
  return fmt::format("\n## {} against time\n\n![{}](figures/{})\n", study.series_figure_column,
                     study.series_figure_column, figure);
}

}  // namespace

void write_study_report(const Study& study) {
  std::vector<std::string> columns;
  const std::vector<RunResult> results = collect_results(study, columns);
  fs::create_directories(study.output_directory);
  write_study_csv(study, results, columns);

  const Variants variants(study);
  const fs::path figures = study.output_directory / "figures";
  fs::create_directories(figures);
  FigureVariants names;
  for (const std::string& axis : study.axes) names.axes += (names.axes.empty() ? "" : ", ") + axis;
  for (const auto& variant : variants.list) {
    std::string name;
    for (const auto& [axis, value] : variant) name += (name.empty() ? "" : ", ") + value;
    names.names.push_back(name.empty() ? "all" : name);
  }
  std::string md = report_header(study, results);
  for (std::size_t m = 0; m < study.metrics.size(); ++m) md += metric_section(study, m, variants, results, names, figures);
  if (!study.series_figure_column.empty()) md += series_section(study, variants, results, names, figures);
  write_file_atomically(study.output_directory / "study.md", md);
}

}  // namespace grainflow
