#pragma once
// grainflow plugin SDK: the macro that exports a model as a plugin.
//
// A plugin is a shared library holding one model. It exports four extern "C" symbols:
//   grainflow_plugin_abi_version        data, a std::uint32_t, stable across all ABI versions;
//   grainflow_plugin_build_fingerprint  data, the GRAINFLOW_BUILD_FINGERPRINT it was built with;
//   grainflow_plugin_build              data, a grainflow::PluginBuild (abi.hpp): the library-ABI
//                                       macros, the layout of the SDK's types, the target;
//   grainflow_plugin_manifest_v<ABI>    a function returning its PluginManifest (manifest.hpp).
// The core reads the three data symbols first and closes the library unless all match its
// own; the entry point is the first function of the plugin it calls, then the parameter
// schema is read and, for a case, create(). What does run before the checks: dlopen runs
// the library's static initialisers (the constructors of its global objects), as the
// dynamic loader does for any library; a plugin should keep them free of side effects
// (GRAINFLOW_PLUGIN defines only constant data).

#include <grainflow/abi.hpp>
#include <grainflow/manifest.hpp>
#include <grainflow/version.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <concepts>
#include <cstdint>
#include <type_traits>

#if defined(__clang__)
#define GRAINFLOW_COMPILER_ID "clang " __clang_version__
#elif defined(__GNUC__)
#define GRAINFLOW_COMPILER_ID "gcc " __VERSION__
#else
#define GRAINFLOW_COMPILER_ID "unknown compiler"
#endif

#if defined(_GLIBCXX_RELEASE)
#define GRAINFLOW_STDLIB_ID \
  "libstdc++ " GRAINFLOW_STRINGIFY(_GLIBCXX_RELEASE) " (" GRAINFLOW_STRINGIFY(__GLIBCXX__) ")"
#elif defined(_LIBCPP_VERSION)
#define GRAINFLOW_STDLIB_ID "libc++ " GRAINFLOW_STRINGIFY(_LIBCPP_VERSION)
#else
#define GRAINFLOW_STDLIB_ID "unknown standard library"
#endif

/// The versions that must agree between the core and a plugin for C++ objects to cross
/// the library boundary: core, compiler, standard library, Eigen and nlohmann_json, and the
/// scalar type. The macros that change those libraries' types (their ABI modes, Eigen's
/// alignment) are compared apart, by name (abi.hpp).
#define GRAINFLOW_BUILD_FINGERPRINT                                                         \
  "grainflow " GRAINFLOW_VERSION "; " GRAINFLOW_COMPILER_ID "; " GRAINFLOW_STDLIB_ID        \
  "; eigen " GRAINFLOW_STRINGIFY(EIGEN_WORLD_VERSION) "." GRAINFLOW_STRINGIFY(              \
      EIGEN_MAJOR_VERSION) "." GRAINFLOW_STRINGIFY(EIGEN_MINOR_VERSION)                       \
  "; nlohmann_json " GRAINFLOW_STRINGIFY(NLOHMANN_JSON_VERSION_MAJOR) "." GRAINFLOW_STRINGIFY( \
      NLOHMANN_JSON_VERSION_MINOR) "; scalar double"

#define GRAINFLOW_ENTRY_POINT_NAME_(abi) grainflow_plugin_manifest_v##abi
#define GRAINFLOW_ENTRY_POINT_NAME(abi) GRAINFLOW_ENTRY_POINT_NAME_(abi)
/// Name of the versioned entry point, e.g. grainflow_plugin_manifest_v1.
#define GRAINFLOW_ENTRY_POINT GRAINFLOW_ENTRY_POINT_NAME(GRAINFLOW_PLUGIN_ABI_VERSION)
#define GRAINFLOW_EXPORT __attribute__((visibility("default")))

namespace grainflow {

template <class Model>
constexpr PluginKind plugin_kind_of() {
  if constexpr (std::is_base_of_v<ConstitutiveLaw, Model>) return PluginKind::constitutive;
  else if constexpr (std::is_base_of_v<DragLaw, Model>) return PluginKind::drag;
  else if constexpr (std::is_base_of_v<AirSolver, Model>) return PluginKind::air;
  else if constexpr (std::is_base_of_v<Boundary, Model>) return PluginKind::boundary;
  else if constexpr (std::is_base_of_v<Observer, Model>) return PluginKind::observer;
  else static_assert(sizeof(Model) == 0, "a plugin model must derive from one model interface");
}

/// The interface class a model implements: ConstitutiveLaw, DragLaw, AirSolver, Boundary or
/// Observer.
template <class Model>
using plugin_interface_t = std::conditional_t<
    std::is_base_of_v<ConstitutiveLaw, Model>, ConstitutiveLaw,
    std::conditional_t<
        std::is_base_of_v<DragLaw, Model>, DragLaw,
        std::conditional_t<std::is_base_of_v<AirSolver, Model>, AirSolver,
                           std::conditional_t<std::is_base_of_v<Boundary, Model>, Boundary, Observer>>>>;

/// The model's `static MemoryNeed memory_need(const nlohmann::json&, const DomainBox&)`, or
/// null where it has none (PluginManifest::memory_need).
template <class Model>
constexpr auto memory_need_of() -> MemoryNeed (*)(const nlohmann::json&, const DomainBox&) {
  if constexpr (requires(const nlohmann::json& parameters, const DomainBox& domain) {
                  { Model::memory_need(parameters, domain) } -> std::same_as<MemoryNeed>;
                })
    return [](const nlohmann::json& parameters, const DomainBox& domain) { return Model::memory_need(parameters, domain); };
  else
    return nullptr;
}

}  // namespace grainflow

/// Exports a model class as a plugin. Use once per plugin library, at namespace scope:
///   GRAINFLOW_PLUGIN(MyLaw, "my_law", "1.0.0", "one-line summary", kMyLawSchema)
/// MyLaw derives from one model interface and has a constructor
///   MyLaw(const grainflow::ModelContext&, const nlohmann::json& parameters).
/// The tables of grainflow_plugin_build are evaluated here, by the plugin's compiler.
#define GRAINFLOW_PLUGIN(ModelClass, NAME, VERSION, SUMMARY, SCHEMA_JSON)                      \
  extern "C" GRAINFLOW_EXPORT const std::uint32_t grainflow_plugin_abi_version =             \
      GRAINFLOW_PLUGIN_ABI_VERSION;                                                          \
  extern "C" GRAINFLOW_EXPORT const char grainflow_plugin_build_fingerprint[] =              \
      GRAINFLOW_BUILD_FINGERPRINT;                                                           \
  static constexpr auto grainflow_plugin_settings_ = grainflow::build_settings();            \
  static constexpr auto grainflow_plugin_layout_ = grainflow::sdk_layout();                  \
  static constexpr auto grainflow_plugin_target_ = grainflow::target_flags();                \
  extern "C" GRAINFLOW_EXPORT const grainflow::PluginBuild grainflow_plugin_build{           \
      grainflow_plugin_settings_.data(), std::uint32_t(grainflow_plugin_settings_.size()),   \
      grainflow_plugin_layout_.data(),   std::uint32_t(grainflow_plugin_layout_.size()),     \
      grainflow_plugin_target_.data(),   std::uint32_t(grainflow_plugin_target_.size())};    \
  extern "C" GRAINFLOW_EXPORT const grainflow::PluginManifest* GRAINFLOW_ENTRY_POINT() {     \
    using Interface_ = grainflow::plugin_interface_t<ModelClass>;              \
    static const grainflow::PluginManifest manifest{                                         \
        GRAINFLOW_PLUGIN_ABI_VERSION,                                                        \
        static_cast<std::uint32_t>(sizeof(grainflow::PluginManifest)),                       \
        GRAINFLOW_BUILD_FINGERPRINT,                                                         \
        grainflow::plugin_kind_of<ModelClass>(),                                             \
        NAME,                                                                                \
        VERSION,                                                                             \
        SUMMARY,                                                                             \
        SCHEMA_JSON,                                                                         \
        [](const grainflow::ModelContext& context, const nlohmann::json& parameters) -> void* { \
          return static_cast<Interface_*>(new ModelClass(context, parameters));              \
        },                                                                                   \
        [](void* model) { delete static_cast<Interface_*>(model); },                         \
        grainflow::memory_need_of<ModelClass>()};                                            \
    return &manifest;                                                                        \
  }
