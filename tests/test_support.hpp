#pragma once
// Helpers shared by the tests: plugin folders, temporary folders, cases built in memory,
// and running the command-line program.

#include "case.hpp"
#include "geometry_builder.hpp"
#include "input_error.hpp"
#include "json_schema.hpp"
#include "plugin_registry.hpp"
#include "run.hpp"
#include "simulation.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <stdexcept>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>

namespace grainflow::test {

inline std::filesystem::path plugin_dir() { return GRAINFLOW_TEST_PLUGIN_DIR; }
inline std::filesystem::path stale_dir() { return GRAINFLOW_TEST_STALE_DIR; }
inline std::filesystem::path source_dir() { return GRAINFLOW_SOURCE_DIR; }

/// The message with which `registry` refuses to load `folder`, named by `source` as a case
/// names its plugin folders ("" where it loads).
inline std::string load_refusal(PluginRegistry& registry, const std::filesystem::path& folder, const std::string& source) {
  try {
    registry.load_folder(folder, source);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// A fresh empty folder under the system's temporary folder, removed at destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& stem) {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / (stem + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// The build's plugins, loaded once.
inline PluginRegistry& registry() {
  static PluginRegistry* r = [] {
    auto* reg = new PluginRegistry;
    reg->load_folder(plugin_dir(), "the build's plugin folder");
    return reg;
  }();
  return *r;
}

/// A model of one of the build's plugins (or of `plugins`), its parameters validated against
/// the plugin's schema (defaults filled in), as the core builds it for a case.
template <class Interface>
ModelPtr<Interface> make_model(PluginKind kind, const std::string& name, const nlohmann::json& parameters,
                               const ModelContext& context, const PluginRegistry& plugins = registry()) {
  const LoadedPlugin* plugin = plugins.find(kind, name);
  if (!plugin) throw std::runtime_error("no plugin " + name + " in the registry's folders");
  const nlohmann::json resolved =
      validate_json(plugin->parameter_schema, parameters, "", ValidationContext{"test", nullptr});
  return ModelPtr<Interface>(static_cast<Interface*>(plugin->manifest->create(context, resolved)),
                             ModelDeleter<Interface>{plugin->manifest->destroy});
}

/// A model built on a geometry of its own, which it keeps alive; remove() takes a patch away
/// as an event does.
template <class Interface>
struct ModelOnGeometry {
  std::unique_ptr<Geometry> geometry;
  ModelPtr<Interface> model;
  Interface* operator->() const { return model.get(); }
  void remove(const std::string& patch) {
    const int k = geometry->find(patch);
    if (k < 0 || !geometry->patches[std::size_t(k)].removable)
      throw std::invalid_argument("no removable patch " + patch);
    geometry->removed[std::size_t(k)] = true;
    model->geometry_changed();
  }
};

/// The plugin `name` of `kind` on the geometry given as a case's "geometry" section.
template <class Interface>
ModelOnGeometry<Interface> make_on_geometry(PluginKind kind, const std::string& name, const nlohmann::json& geometry,
                                            const nlohmann::json& parameters = nlohmann::json::object(),
                                            int dimensions = 3) {
  ModelOnGeometry<Interface> m;
  m.geometry = std::make_unique<Geometry>(geometry_from_json(geometry, dimensions));
  ModelContext context;
  context.dimensions = dimensions;
  context.geometry = m.geometry.get();
  m.model = make_model<Interface>(kind, name, parameters, context);
  return m;
}

/// A case resolved from a JSON document (as if read from `name`).
inline ResolvedCase resolve(const nlohmann::json& document, const std::string& name = "test-case.json") {
  CaseDocument input;
  input.file = name;
  input.document = document;
  return resolve_case(input, registry());
}

/// Runs the case file `case_file` with `overrides` into the folder `out` and returns its
/// summary.json; throws where the run does not end with exit 0.
inline nlohmann::json run_to_summary(const std::filesystem::path& case_file, const std::vector<std::string>& overrides,
                                     const std::filesystem::path& out) {
  Simulation simulation(resolve_case(read_case(case_file, overrides), registry()));
  RunOptions options;
  options.output_directory = out;
  if (const int code = run(simulation, options); code != exit_ok)
    throw std::runtime_error(case_file.string() + " ended with exit code " + std::to_string(code));
  nlohmann::json summary;
  std::ifstream(out / "summary.json") >> summary;
  return summary;
}

struct CommandResult {
  int exit_code;
  std::string output;  ///< stdout and stderr together
};

/// Runs `program` with `arguments` (shell-quoted by the caller).
inline CommandResult run_program(const std::string& program, const std::string& arguments) {
  const std::string command = "'" + program + "' " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

/// Runs the grainflow program with `arguments` (shell-quoted by the caller).
inline CommandResult run_cli(const std::string& arguments) { return run_program(GRAINFLOW_TEST_CLI, arguments); }

}  // namespace grainflow::test
