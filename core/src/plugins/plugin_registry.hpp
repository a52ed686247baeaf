#pragma once
// Finding, checking and opening plugin libraries.

#include <grainflow/plugin.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace grainflow {

struct LoadedPlugin {
  std::filesystem::path file;
  const PluginManifest* manifest = nullptr;
  nlohmann::ordered_json parameter_schema;
};

/// Owns the opened plugin libraries for the life of the program.
class PluginRegistry {
 public:
  PluginRegistry() = default;
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;
  ~PluginRegistry();

  /// Opens every shared library in `folder` that exports the grainflow entry point.
  /// Throws InputError for a library built for another ABI version or with another build
  /// fingerprint (naming the file and both values), for a malformed schema, and for two
  /// plugins of the same kind and name (naming both files). A missing folder is skipped.
  void load_folder(const std::filesystem::path& folder);
  /// Opens one library; same checks as load_folder(). Returns false if it is not a
  /// grainflow plugin at all (no entry point).
  bool load_file(const std::filesystem::path& file);

  const LoadedPlugin* find(PluginKind kind, const std::string& name) const;
  std::vector<std::string> names(PluginKind kind) const;
  const std::vector<LoadedPlugin>& plugins() const { return plugins_; }
  const std::vector<std::filesystem::path>& folders() const { return folders_; }

  /// The build's (or installation's) plugin folder next to the running executable, then
  /// the folders of GRAINFLOW_PLUGIN_PATH (separated by ':').
  static std::vector<std::filesystem::path> default_folders();

 private:
  std::vector<LoadedPlugin> plugins_;
  std::vector<void*> handles_;
  std::vector<std::filesystem::path> folders_;
};

/// Typed ownership of a model built by a plugin's factory.
template <class Interface>
struct ModelDeleter {
  void (*destroy)(void*) = nullptr;
  void operator()(Interface* model) const {
    if (model) destroy(static_cast<void*>(model));
  }
};
template <class Interface>
using ModelPtr = std::unique_ptr<Interface, ModelDeleter<Interface>>;

}  // namespace grainflow
