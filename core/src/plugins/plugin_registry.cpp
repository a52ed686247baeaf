#include "plugin_registry.hpp"

#include "input_error.hpp"
#include "input_file.hpp"
#include "plugin_compatibility.hpp"

#include <fmt/format.h>

#include <dlfcn.h>
#include <openssl/evp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <set>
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

std::vector<PluginRegistry::Folder> PluginRegistry::default_folders() {
  std::vector<Folder> folders;
  const fs::path exe = executable_path();
  if (!exe.empty())
    folders.push_back({exe.parent_path().parent_path() / "lib" / "grainflow" / "plugins",
                       "the plugin folder of " + exe.string()});
  if (const char* env = std::getenv("GRAINFLOW_PLUGIN_PATH")) {
    std::stringstream in(env);
    std::string item;
    while (std::getline(in, item, ':'))
      if (!item.empty()) folders.push_back({item, "GRAINFLOW_PLUGIN_PATH"});
  }
  return folders;
}

namespace {

/// Refuses, before anything in it is opened, a library or folder that others than its
/// owner may change (its mode lets the group or others write, or it belongs to someone who
/// is neither this user nor root): whoever can change it can run code as this user.
void refuse_untrusted(const fs::path& path, const std::string& what) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0)
    throw InputError(fmt::format("{}: {} cannot be examined: {}", what, path.string(), std::strerror(errno)));
  const bool others_write = (info.st_mode & (S_IWGRP | S_IWOTH)) != 0;
  const bool foreign_owner = info.st_uid != ::geteuid() && info.st_uid != 0;
  if (others_write || foreign_owner)
    throw InputError(fmt::format(
        "{}: expected a {} only its owner (this user or root) can write, found {} {:o} owned by user {}; a library "
        "there runs as you when it is opened (docs/plugin-guide.md, \"Trust\"): chmod go-w it if you trust it",
        what, fs::is_directory(path) ? "folder" : "library", path.string(), info.st_mode & 07777, info.st_uid));
}

/// The SHA-256 of a file, in hexadecimal (OpenSSL's EVP digest).
std::string sha256_of_file(const fs::path& file) {
  const std::string bytes = read_input_file(file);  // a library: a few MB
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> context(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr);
  EVP_DigestUpdate(context.get(), bytes.data(), bytes.size());
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(context.get(), digest, &length);
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) hex += fmt::format("{:02x}", digest[i]);
  return hex;
}

}  // namespace

void PluginRegistry::load_folder(const fs::path& folder, const std::string& named_by) {
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(folder, ec);
  const fs::path key = ec ? folder : canonical;
  if (std::find(folders_.begin(), folders_.end(), key) != folders_.end()) return;
  if (!fs::is_directory(key, ec))
    throw InputError(fmt::format("{}: expected a folder of plugin libraries, found {} at {}", named_by,
                                 fs::exists(key, ec) ? "a file" : "nothing", folder.string()));
  refuse_untrusted(key, named_by);
  folders_.push_back(key);
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(key, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".so") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  // A refused library is named with the folder's origin (the case file and its
  // /plugin_path/k, or GRAINFLOW_PLUGIN_PATH), which is what the user can change.
  for (const auto& f : files) {
    try {
      load_file_in_trusted_folder(f);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}", named_by, e.what()));
    }
  }
}

namespace {

/// A library opened with dlopen, closed when it goes out of scope unless released.
struct LibraryCloser {
  void operator()(void* handle) const { dlclose(handle); }
};
using Library = std::unique_ptr<void, LibraryCloser>;

/// The library's build record, or null where it is not a grainflow plugin at all (it exports
/// no ABI version); throws where its ABI version, build fingerprint, library settings or SDK
/// layout differ from the core's. Reads data symbols only: no function of the plugin runs
/// before all match.
const PluginBuild* check_data_symbols(void* library, const fs::path& file) {
  const auto* abi = static_cast<const std::uint32_t*>(dlsym(library, "grainflow_plugin_abi_version"));
  if (!abi) return nullptr;
  if (*abi != GRAINFLOW_PLUGIN_ABI_VERSION)
    throw InputError(fmt::format(
        "plugin library {}: built for plugin ABI version {}, this grainflow uses ABI version {}; "
        "rebuild the plugin against this grainflow's SDK; {}",
        file.string(), *abi, GRAINFLOW_PLUGIN_ABI_VERSION, every_library_is_checked()));
  const auto missing = [&](const char* what) {
    return InputError(fmt::format("plugin library {}: declares ABI version {} but no {}; rebuild the plugin against "
                                  "this grainflow's SDK; {}",
                                  file.string(), GRAINFLOW_PLUGIN_ABI_VERSION, what, every_library_is_checked()));
  };
  const auto* fingerprint = static_cast<const char*>(dlsym(library, "grainflow_plugin_build_fingerprint"));
  if (!fingerprint) throw missing("build fingerprint (grainflow_plugin_build_fingerprint)");
  if (std::string(fingerprint) != GRAINFLOW_BUILD_FINGERPRINT)
    throw InputError(fmt::format(
        "plugin library {}: build fingerprint \"{}\" differs from this grainflow's \"{}\"; "
        "rebuild the plugin with the same grainflow version, compiler and libraries; {}",
        file.string(), fingerprint, GRAINFLOW_BUILD_FINGERPRINT, every_library_is_checked()));
  const auto* build = static_cast<const PluginBuild*>(dlsym(library, "grainflow_plugin_build"));
  if (!build) throw missing("build record (grainflow_plugin_build)");
  refuse_incompatible_build(*build, file);
  return build;
}

/// The plugin's manifest from its entry point, checked, and its parameter schema parsed.
LoadedPlugin read_manifest(void* library, const fs::path& file) {
  using EntryPoint = const PluginManifest* (*)();
  auto entry = reinterpret_cast<EntryPoint>(dlsym(library, GRAINFLOW_STRINGIFY(GRAINFLOW_ENTRY_POINT)));
  if (!entry)
    throw InputError(fmt::format("plugin library {}: declares ABI version {} but has no entry point {}",
                                 file.string(), GRAINFLOW_PLUGIN_ABI_VERSION,
                                 GRAINFLOW_STRINGIFY(GRAINFLOW_ENTRY_POINT)));
  const PluginManifest* manifest = entry();
  if (manifest->abi_version != GRAINFLOW_PLUGIN_ABI_VERSION || manifest->manifest_size != sizeof(PluginManifest))
    throw InputError(fmt::format(
        "plugin library {}: manifest of ABI version {} and size {}, this grainflow expects ABI version {} "
        "and size {}; rebuild the plugin against this grainflow's SDK",
        file.string(), manifest->abi_version, manifest->manifest_size, GRAINFLOW_PLUGIN_ABI_VERSION,
        sizeof(PluginManifest)));
  LoadedPlugin plugin;
  plugin.file = file;
  plugin.manifest = manifest;
  try {
    plugin.parameter_schema = nlohmann::ordered_json::parse(manifest->parameter_schema_json);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("plugin library {}: parameter schema is not valid JSON: {}", file.string(), e.what()));
  }
  if (plugin.parameter_schema.value("type", "") != "object")
    throw InputError(fmt::format("plugin library {}: parameter schema must be an object schema", file.string()));
  return plugin;
}

}  // namespace

namespace {

// The guide's rule for a plugin's parameter schema (docs/plugin-guide.md, "The parameter
// schema"), checked when the plugin is loaded, so that a slip in it meets its author and not,
// as a raw exception in create(), a user whose case leaves the parameter out (issue 37).

using Pointer = nlohmann::ordered_json::json_pointer;

[[noreturn]] void refuse_schema(const fs::path& file, const Pointer& at, const std::string& expected,
                                const std::string& found) {
  throw InputError(fmt::format("plugin library {}: parameter schema {}: expected {}, found {} (docs/plugin-guide.md, "
                               "\"The parameter schema\"); the plugin's author must mend its schema",
                               file.string(), at.to_string(), expected, found));
}

/// A number, an integer, or an array of them (at any depth): what has a unit.
bool is_numeric(const nlohmann::ordered_json& node) {
  const std::string type = node.value("type", "");
  if (type == "number" || type == "integer") return true;
  return type == "array" && node.contains("items") && node["items"].is_object() && is_numeric(node["items"]);
}

void check_schema_object(const nlohmann::ordered_json& node, const Pointer& at, const fs::path& file);

/// One parameter (or a member of an object parameter, or the items of an array): a "type" of
/// the dialect; a "unit" where it is numeric ("1" when dimensionless; strings and booleans
/// have none); and, where the validation cannot fill it in, a "default", a place in
/// "required" or an "absent" that says what the model does without it. An object is filled in
/// from its members, which are held to the same rule, as are a map's entries and the members
/// of an array's items.
void check_schema_value(const nlohmann::ordered_json& node, const Pointer& at, bool needs_default,
                        const fs::path& file) {
  static const std::set<std::string> types{"object", "number", "integer", "string", "boolean", "array"};
  if (!node.is_object()) refuse_schema(file, at, "a schema object", node.dump());
  if (!node.contains("type")) refuse_schema(file, at, "a \"type\"", "none");
  if (!node["type"].is_string() || !types.count(node["type"].get<std::string>()))
    refuse_schema(file, at / "type", "one of object, number, integer, string, boolean, array", node["type"].dump());
  if (is_numeric(node) && !(node.contains("unit") && node["unit"].is_string()))
    refuse_schema(file, at, "a \"unit\" (\"1\" when dimensionless)", "none");
  const std::string type = node["type"].get<std::string>();
  if (type == "object") {
    if (node.contains("properties")) check_schema_object(node, at, file);
    if (node.contains("additionalProperties") && node["additionalProperties"].is_object())
      check_schema_value(node["additionalProperties"], at / "additionalProperties", false, file);
    return;
  }
  if (type == "array" && node.contains("items") && node["items"].is_object() && node["items"].contains("properties"))
    check_schema_value(node["items"], at / "items", false, file);
  const bool says_absent = node.contains("absent") && node["absent"].is_string();
  if (needs_default && !node.contains("default") && !says_absent)
    refuse_schema(file, at, "a \"default\", a place in \"required\" or an \"absent\" (what the model does without it)",
                  "none of them");
}

/// An object schema's "properties" and "required", each member checked.
void check_schema_object(const nlohmann::ordered_json& node, const Pointer& at, const fs::path& file) {
  if (!node.contains("properties") || !node["properties"].is_object())
    refuse_schema(file, at / "properties", "an object of parameters",
                  node.contains("properties") ? node["properties"].dump() : "none");
  std::set<std::string> required;
  for (const auto& name : node.value("required", nlohmann::ordered_json::array())) {
    if (!name.is_string() || !node["properties"].contains(name.get<std::string>()))
      refuse_schema(file, at / "required", "names of its properties", name.dump());
    required.insert(name.get<std::string>());
  }
  for (const auto& [key, member] : node["properties"].items())
    check_schema_value(member, at / "properties" / key, !required.count(key), file);
}

}  // namespace

bool PluginRegistry::load_file(const fs::path& file) {
  refuse_untrusted(file.parent_path().empty() ? fs::path(".") : file.parent_path(),
                   "the folder of plugin library " + file.string());
  return load_file_in_trusted_folder(file);
}

bool PluginRegistry::load_file_in_trusted_folder(const fs::path& file) {
  refuse_untrusted(file, "plugin library " + file.string());
  const std::string sha256 = sha256_of_file(file);
  Library library(dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL));
  if (!library) throw InputError(fmt::format("plugin library {}: cannot be opened: {}", file.string(), dl_error()));
  opened_.push_back({file, sha256});
  const PluginBuild* build = check_data_symbols(library.get(), file);
  if (!build) return false;
  LoadedPlugin plugin = read_manifest(library.get(), file);
  check_schema_object(plugin.parameter_schema, Pointer(), file);
  plugin.sha256 = sha256;
  plugin.optimised = built_optimised(*build);
  for (const auto& other : plugins_) {
    if (other.manifest->kind != plugin.manifest->kind || std::string(other.manifest->name) != plugin.manifest->name)
      continue;
    if (fs::equivalent(other.file, file)) return true;  // the same library again
    throw InputError(fmt::format("two {} plugins are named \"{}\": {} and {}; remove one of them",
                                 kind_name(other.manifest->kind), other.manifest->name, other.file.string(),
                                 file.string()));
  }
  handles_.push_back(library.release());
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
