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
  std::string sha256;  ///< of the library file, as opened
  const PluginManifest* manifest = nullptr;
  nlohmann::ordered_json parameter_schema;
  bool optimised = true;  ///< compiled with optimisation (__OPTIMIZE__); a run warns where not
};

/// A shared library the registry opened (its initialisers ran), plugin or not.
struct OpenedLibrary {
  std::filesystem::path file;
  std::string sha256;
};

/// Owns the opened plugin libraries for the life of the program.
///
/// Trust (docs/plugin-guide.md, "Trust"): opening a library runs its code. A library, or the
/// folder it is in, that anyone but its owner may write, or that belongs to neither the user
/// nor root, is refused before it is opened, as ssh refuses such keys; every library opened
/// is listed with its SHA-256 (run.json records them).
class PluginRegistry {
 public:
  PluginRegistry() = default;
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;
  ~PluginRegistry();

  /// Opens every shared library in `folder` that exports the grainflow entry point;
  /// `named_by` says where the folder was named ("GRAINFLOW_PLUGIN_PATH", "case.json:
  /// /plugin_path/0"), for the messages. Throws InputError for a folder that does not exist,
  /// is not a folder or is not trusted, for a library built for another ABI version, with
  /// another build fingerprint or library settings, or against SDK headers that lay out a type
  /// otherwise (naming the file and what differs), for a malformed schema,
  /// and for two plugins of the same kind and name (naming both files).
  void load_folder(const std::filesystem::path& folder, const std::string& named_by);
  /// Opens one library; same checks as load_folder(). Returns false if it is not a
  /// grainflow plugin at all (no entry point).
  bool load_file(const std::filesystem::path& file);

  const LoadedPlugin* find(PluginKind kind, const std::string& name) const;
  std::vector<std::string> names(PluginKind kind) const;
  const std::vector<LoadedPlugin>& plugins() const { return plugins_; }
  const std::vector<std::filesystem::path>& folders() const { return folders_; }
  const std::vector<OpenedLibrary>& opened_libraries() const { return opened_; }

  /// A plugin folder and where it was named.
  struct Folder {
    std::filesystem::path path;
    std::string named_by;
  };
  /// The build's (or installation's) plugin folder next to the running executable, then
  /// the folders of GRAINFLOW_PLUGIN_PATH (separated by ':').
  static std::vector<Folder> default_folders();

 private:
  /// load_file() once the library's folder is known to be trusted.
  bool load_file_in_trusted_folder(const std::filesystem::path& file);

  std::vector<LoadedPlugin> plugins_;
  std::vector<OpenedLibrary> opened_;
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
