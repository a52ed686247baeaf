#include "plugin_registry.hpp"

#include "input_error.hpp"

#include <fmt/format.h>

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

namespace grainflow {

namespace fs = std::filesystem;

PluginRegistry::~PluginRegistry() = default;  // libraries stay open until the process ends

namespace {

std::string dl_error() {
  const char* e = dlerror();
  return e ? e : "unknown error";
}

fs::path executable_path() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p;
}

}  // namespace

std::vector<fs::path> PluginRegistry::default_folders() {
  std::vector<fs::path> folders;
  const fs::path exe = executable_path();
  if (!exe.empty()) folders.push_back(exe.parent_path().parent_path() / "lib" / "grainflow" / "plugins");
  if (const char* env = std::getenv("GRAINFLOW_PLUGIN_PATH")) {
    std::stringstream in(env);
    std::string item;
    while (std::getline(in, item, ':'))
      if (!item.empty()) folders.emplace_back(item);
  }
  return folders;
}

void PluginRegistry::load_folder(const fs::path& folder) {
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(folder, ec);
  const fs::path key = ec ? folder : canonical;
  if (std::find(folders_.begin(), folders_.end(), key) != folders_.end()) return;
  folders_.push_back(key);
  if (!fs::is_directory(key, ec)) return;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(key, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".so") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) load_file(f);
}

bool PluginRegistry::load_file(const fs::path& file) {
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw InputError(fmt::format("plugin library {}: cannot be opened: {}", file.string(), dl_error()));

  const auto* abi = static_cast<const std::uint32_t*>(dlsym(handle, "grainflow_plugin_abi_version"));
  if (!abi) {
    dlclose(handle);
    return false;
  }
  if (*abi != GRAINFLOW_PLUGIN_ABI_VERSION) {
    const std::uint32_t theirs = *abi;
    dlclose(handle);
    throw InputError(fmt::format(
        "plugin library {}: built for plugin ABI version {}, this grainflow uses ABI version {}; "
        "rebuild the plugin against this grainflow's SDK",
        file.string(), theirs, GRAINFLOW_PLUGIN_ABI_VERSION));
  }
  // The build fingerprint, a data symbol too: no function of the plugin runs before it matches.
  const auto* fingerprint = static_cast<const char*>(dlsym(handle, "grainflow_plugin_build_fingerprint"));
  if (!fingerprint) {
    dlclose(handle);
    throw InputError(fmt::format("plugin library {}: declares ABI version {} but no build fingerprint "
                                 "(grainflow_plugin_build_fingerprint); rebuild the plugin against this grainflow's SDK",
                                 file.string(), GRAINFLOW_PLUGIN_ABI_VERSION));
  }
  if (std::string(fingerprint) != GRAINFLOW_BUILD_FINGERPRINT) {
    const std::string theirs = fingerprint;
    dlclose(handle);
    throw InputError(fmt::format(
        "plugin library {}: build fingerprint \"{}\" differs from this grainflow's \"{}\"; "
        "rebuild the plugin with the same grainflow version, compiler and libraries",
        file.string(), theirs, GRAINFLOW_BUILD_FINGERPRINT));
  }
  using EntryPoint = const PluginManifest* (*)();
  auto entry = reinterpret_cast<EntryPoint>(dlsym(handle, GRAINFLOW_STRINGIFY(GRAINFLOW_ENTRY_POINT)));
  if (!entry) {
    dlclose(handle);
    throw InputError(fmt::format("plugin library {}: declares ABI version {} but has no entry point {}",
                                 file.string(), GRAINFLOW_PLUGIN_ABI_VERSION,
                                 GRAINFLOW_STRINGIFY(GRAINFLOW_ENTRY_POINT)));
  }
  const PluginManifest* manifest = entry();
  if (manifest->abi_version != GRAINFLOW_PLUGIN_ABI_VERSION || manifest->manifest_size != sizeof(PluginManifest)) {
    const auto v = manifest->abi_version;
    const auto s = manifest->manifest_size;
    dlclose(handle);
    throw InputError(fmt::format(
        "plugin library {}: manifest of ABI version {} and size {}, this grainflow expects ABI version {} "
        "and size {}; rebuild the plugin against this grainflow's SDK",
        file.string(), v, s, GRAINFLOW_PLUGIN_ABI_VERSION, sizeof(PluginManifest)));
  }

  LoadedPlugin plugin;
  plugin.file = file;
  plugin.manifest = manifest;
  try {
    plugin.parameter_schema = nlohmann::ordered_json::parse(manifest->parameter_schema_json);
  } catch (const std::exception& e) {
    dlclose(handle);
    throw InputError(fmt::format("plugin library {}: parameter schema is not valid JSON: {}", file.string(), e.what()));
  }
  if (plugin.parameter_schema.value("type", "") != "object") {
    dlclose(handle);
    throw InputError(fmt::format("plugin library {}: parameter schema must be an object schema", file.string()));
  }
  for (const auto& other : plugins_) {
    if (other.manifest->kind == manifest->kind && std::string(other.manifest->name) == manifest->name) {
      if (fs::equivalent(other.file, file)) {
        dlclose(handle);
        return true;
      }
      const std::string name = manifest->name;
      dlclose(handle);
      throw InputError(fmt::format("two {} plugins are named \"{}\": {} and {}; remove one of them",
                                   kind_name(other.manifest->kind), name, other.file.string(), file.string()));
    }
  }
  handles_.push_back(handle);
  plugins_.push_back(std::move(plugin));
  return true;
}

const LoadedPlugin* PluginRegistry::find(PluginKind kind, const std::string& name) const {
  for (const auto& p : plugins_)
    if (p.manifest->kind == kind && name == p.manifest->name) return &p;
  return nullptr;
}

std::vector<std::string> PluginRegistry::names(PluginKind kind) const {
  std::vector<std::string> result;
  for (const auto& p : plugins_)
    if (p.manifest->kind == kind) result.emplace_back(p.manifest->name);
  std::sort(result.begin(), result.end());
  return result;
}

}  // namespace grainflow
