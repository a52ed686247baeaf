#pragma once
// Reading a case file, applying command-line overrides, and validating the whole of it
// (core schema and every chosen plugin's schema) before anything runs.

#include "json_reader.hpp"
#include "plugin_registry.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace grainflow {

const nlohmann::ordered_json& case_schema();

struct CaseDocument {
  std::filesystem::path file;
  nlohmann::json document;             ///< as read, overrides applied
  std::vector<std::string> overrides;  ///< the --set arguments, as given
};

/// Reads a case file (or a run.json, whose "case" it takes) and applies `--set path=value`
/// overrides: path is dotted ("sph.courant_number", "domain.max_m.2") or a JSON pointer;
/// value is JSON, or else a string. Throws InputError naming the file or the override.
CaseDocument read_case(const std::filesystem::path& file, const std::vector<std::string>& overrides);

/// One model chosen by the case, with its validated parameters.
struct ModelChoice {
  const LoadedPlugin* plugin = nullptr;
  nlohmann::json parameters;
  std::string json_path;  ///< where the selection sits in the case, e.g. "/constitutive"
  std::string name;       ///< its name in the outputs: an observer's "name" (default its model), else the kind
};

struct ResolvedCase {
  std::filesystem::path file;
  nlohmann::json config;  ///< the whole case, validated, every default filled in
  ModelChoice constitutive, boundary;
  std::optional<ModelChoice> drag, air;
  std::vector<ModelChoice> observers;  ///< in the case's order
  std::string source;     ///< how messages name the case ("cases/x.json", with --set noted)
  nlohmann::json opened_libraries = nlohmann::json::array();  ///< every library opened: [{file, sha256}]

  /// Every model chosen: constitutive, boundary, drag and air where present, the observers.
  std::vector<const ModelChoice*> models() const;
};

/// Validates the case against the core schema and the chosen plugins' schemas, loading
/// the case's plugin_path folders into `registry` first. Throws InputError.
ResolvedCase resolve_case(const CaseDocument& input, PluginRegistry& registry);

/// A resolved case without what does not change its results (run.threads: the results are
/// the same on any thread count; the description; the laws it refuses), for telling whether
/// two runs are runs of one case.
nlohmann::json results_relevant_case(nlohmann::json config);

/// The registry for a case: the default folders plus the case's plugin_path.
void load_default_plugins(PluginRegistry& registry);

}  // namespace grainflow
