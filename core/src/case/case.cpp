#include "case.hpp"

#include "input_error.hpp"
#include "json_reader.hpp"
#include "json_schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string_view>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json::json_pointer override_pointer(const std::string& path, const std::string& argument) {
  std::string pointer = path;
  if (pointer.empty())
    throw InputError(fmt::format("--set {}: expected path=value, found an empty path", bounded_excerpt(argument)));
  if (pointer.front() != '/') {
    std::string converted;
    for (char c : pointer) converted += c == '.' ? '/' : c;
    pointer = "/" + converted;
  }
  try {
    return json::json_pointer(pointer);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("--set {}: expected a dotted path or JSON pointer, found \"{}\" ({})",
                                 bounded_excerpt(argument), bounded_excerpt(path), json_error_reason(e)));
  }
}

void apply_override(json& document, const std::string& argument) {
  const auto eq = argument.find('=');
  if (eq == std::string::npos)
    throw InputError(fmt::format("--set {}: expected path=value, found no '='", bounded_excerpt(argument)));
  const auto pointer = override_pointer(argument.substr(0, eq), argument);
  const std::string text = argument.substr(eq + 1);
  // JSON, read as strictly as a file; anything else is a bare string.
  const json value = json::accept(text) ? parse_json_text(text, "--set " + bounded_excerpt(argument)) : json(text);
  // null, which a case never holds, takes the key out: its default, or none (--set air=null).
  if (value.is_null()) {
    if (document.contains(pointer) && document[pointer.parent_pointer()].is_object())
      document[pointer.parent_pointer()].erase(pointer.back());
    if (!document.contains(pointer)) return;
  }
  // Array elements are addressed by index; a missing parent object is created.
  try {
    document[pointer] = value;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("--set {}: cannot set {} in this case ({})", bounded_excerpt(argument),
                                 bounded_excerpt(pointer.to_string()), json_error_reason(e)));
  }
}

}  // namespace

CaseDocument read_case(const fs::path& file, const std::vector<std::string>& overrides) {
  CaseDocument result;
  result.file = file;
  result.overrides = overrides;
  result.document = read_json_file(file);
  // A run.json repeats its run: take the resolved case it holds.
  if (result.document.is_object() && result.document.contains("grainflow") && result.document.contains("case"))
    result.document = json(result.document["case"]);
  for (const auto& o : overrides) apply_override(result.document, o);
  return result;
}

namespace {

/// Keys of the case layout before the one geometry and the observers (grainflow 0.2), each
/// with where it went.
struct MovedKey {
  const char* old_pointer;
  const char* now;
};
constexpr MovedKey kMovedKeys[] = {
    {"/domain", "/geometry/domain"},
    {"/boundary/parameters/faces",
     "/geometry/faces, one for every model (\"solid\" is now \"wall\", \"free\" is now \"symmetry\")"},
    {"/boundary/parameters/hopper_bottom", "/geometry/hopper_bottom, one for every model"},
    {"/boundary/parameters/plates",
     "/geometry/patches (each {\"name\", \"min_m\", \"max_m\", \"removable\"}); a treatment other than the "
     "type's goes in /boundary/parameters/patches/<name>"},
    {"/air/parameters/faces",
     "/geometry/faces, one for every model (\"wall\" stays, \"free\" is now \"symmetry\"); a treatment other "
     "than the type's goes in /air/parameters/patches/<face>/treatment"},
    {"/air/parameters/hopper_bottom", "/geometry/hopper_bottom, one for grains and air"},
    {"/air/parameters/plates", "/geometry/patches, named, one for grains and air"},
    {"/air/parameters/wall_velocity_m_per_s", "/air/parameters/patches/<face>/wall_velocity_m_per_s"},
    {"/analysis",
     "/observers as [{\"model\": \"hopper\", \"parameters\": {...}}] (outlet_wall is now outlet_patch, "
     "interaction_region_x_m is now interaction_region_m)"},
};

/// Refuses a case written for the layout before the one geometry, naming every key that
/// moved and where.
void refuse_moved_keys(const json& document, const std::string& source) {
  if (!document.is_object()) return;
  std::string moved;
  for (const MovedKey& key : kMovedKeys)
    if (document.contains(json::json_pointer(key.old_pointer)))
      moved += fmt::format("\n  {} moved to {}", key.old_pointer, key.now);
  if (!moved.empty())
    throw InputError(fmt::format("{}: expected the case layout of grainflow {} (docs/cases.md), found keys of an "
                                 "older layout:{}",
                                 source, GRAINFLOW_VERSION, moved));
}

}  // namespace

json results_relevant_case(json config) {
  if (config.contains("run")) config["run"].erase("threads");
  config.erase("description");
  config.erase("refused_constitutive_laws");
  return config;
}

void load_default_plugins(PluginRegistry& registry) {
  for (const auto& folder : PluginRegistry::default_folders()) registry.load_folder(folder.path, folder.named_by);
}

namespace {

/// A case may name constitutive laws it cannot give a sound run with, each with its reason
/// ("refused_constitutive_laws"); choosing one stops here, before anything runs.
void refuse_law_the_case_refuses(const ResolvedCase& result, const PluginRegistry& registry) {
  const std::vector<std::string> laws = registry.names(PluginKind::constitutive);
  const json& refused = result.config["refused_constitutive_laws"];
  for (const auto& item : refused.items()) {
    const std::string& law = item.key();
    if (std::find(laws.begin(), laws.end(), law) != laws.end()) continue;
    std::string available;
    for (const auto& n : laws) available += (available.empty() ? "" : ", ") + n;
    throw InputError(fmt::format("{}: /refused_constitutive_laws/{}: expected the name of a constitutive plugin ({}), "
                                 "found \"{}\"",
                                 result.source, law, available, law));
  }
  const std::string chosen = result.config["constitutive"]["model"];
  if (refused.contains(chosen))
    throw InputError(fmt::format("{}: /constitutive/model: expected a law this case does not refuse "
                                 "(/refused_constitutive_laws), found \"{}\": {} (--set refused_constitutive_laws={{}} "
                                 "runs it anyway)",
                                 result.source, chosen, refused[chosen].get<std::string>()));
}

}  // namespace

std::vector<const ModelChoice*> ResolvedCase::models() const {
  std::vector<const ModelChoice*> chosen = {&constitutive, &boundary};
  if (drag) chosen.push_back(&*drag);
  if (air) chosen.push_back(&*air);
  for (const ModelChoice& o : observers) chosen.push_back(&o);
  return chosen;
}

ResolvedCase resolve_case(const CaseDocument& input, PluginRegistry& registry) {
  ResolvedCase result;
  result.file = input.file;
  result.source = input.file.string();
  if (!input.overrides.empty()) {
    result.source += " (with";
    for (const auto& o : input.overrides) result.source += " --set " + bounded_excerpt(o, 120);
    result.source += ")";
  }

  refuse_moved_keys(input.document, result.source);

  // The plugin folders a case names must be open before its models are resolved.
  if (input.document.is_object() && input.document.contains("plugin_path")) {
    ValidationContext plain{result.source, nullptr};
    const json paths = validate_json(case_schema()["properties"]["plugin_path"], input.document["plugin_path"],
                                     "/plugin_path", plain);
    for (std::size_t k = 0; k < paths.size(); ++k) {
      fs::path folder = paths[k].get<std::string>();
      if (folder.is_relative()) folder = fs::absolute(input.file).parent_path() / folder;
      registry.load_folder(folder, fmt::format("{}: /plugin_path/{}", result.source, k));
    }
  }

  std::map<std::string, ModelChoice> chosen;
  ValidationContext context;
  context.source = result.source;
  context.resolve_model = [&](const std::string& kind, const json& selection, const std::string& path) -> json {
    PluginKind k = PluginKind::constitutive;
    for (PluginKind candidate : kPluginKinds)
      if (kind == kind_name(candidate)) k = candidate;
    const std::string name = selection["model"].get<std::string>();
    const LoadedPlugin* plugin = registry.find(k, name);
    if (!plugin) {
      std::string available;
      for (const auto& n : registry.names(k)) available += (available.empty() ? "" : ", ") + n;
      const bool vowel = std::string_view("aeiou").find(kind.front()) != std::string_view::npos;
      throw InputError(fmt::format("{}: {}/model: expected the name of {} {} plugin ({}), found \"{}\"", result.source,
                                   path, vowel ? "an" : "a", kind,
                                   available.empty() ? "none is installed" : "one of " + available, name));
    }
    ValidationContext sub{result.source, nullptr};
    const json parameters = validate_json(plugin->parameter_schema, selection.value("parameters", json::object()),
                                          path + "/parameters", sub);
    const std::string instance = k == PluginKind::observer ? selection.value("name", name) : kind;
    chosen[path] = ModelChoice{plugin, parameters, path, instance};
    json resolved{{"model", name}, {"parameters", parameters}};
    if (k == PluginKind::observer) resolved["name"] = instance;
    return resolved;
  };
  result.config = validate_json(case_schema(), input.document, "", context);

  // Folders in the resolved case are absolute, so that run.json repeats from anywhere.
  json absolute_paths = json::array();
  for (const auto& p : result.config["plugin_path"]) {
    fs::path folder = p.get<std::string>();
    if (folder.is_relative()) folder = fs::absolute(input.file).parent_path() / folder;
    absolute_paths.push_back(folder.lexically_normal().string());
  }
  result.config["plugin_path"] = absolute_paths;

  for (const OpenedLibrary& library : registry.opened_libraries())
    result.opened_libraries.push_back({{"file", library.file.string()}, {"sha256", library.sha256}});

  result.constitutive = chosen.at("/constitutive");
  refuse_law_the_case_refuses(result, registry);
  result.boundary = chosen.at("/boundary");
  if (chosen.count("/drag")) result.drag = chosen.at("/drag");
  if (chosen.count("/air")) result.air = chosen.at("/air");
  for (std::size_t k = 0; k < result.config["observers"].size(); ++k)
    result.observers.push_back(chosen.at("/observers/" + std::to_string(k)));
  return result;
}

}  // namespace grainflow
