#pragma once
// grainflow plugin SDK: the manifest a plugin exports and the macro that exports it.
//
// A plugin is a shared library holding one model. It exports three extern "C" symbols:
//   grainflow_plugin_abi_version        data, a std::uint32_t, stable across all ABI versions;
//   grainflow_plugin_build_fingerprint  data, the GRAINFLOW_BUILD_FINGERPRINT it was built with;
//   grainflow_plugin_manifest_v<ABI>    a function returning the PluginManifest below.
// The core reads the two data symbols first and closes the library unless both match its
// own; the entry point is the first function of the plugin it calls, then the parameter
// schema is read and, for a case, create(). What does run before the checks: dlopen runs
// the library's static initialisers (the constructors of its global objects), as the
// dynamic loader does for any library; a plugin should keep them free of side effects
// (GRAINFLOW_PLUGIN defines only constant data).

#include <grainflow/model_context.hpp>
#include <grainflow/version.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <type_traits>

#define GRAINFLOW_STRINGIFY_(x) #x
#define GRAINFLOW_STRINGIFY(x) GRAINFLOW_STRINGIFY_(x)

#if defined(__clang__)
#define GRAINFLOW_COMPILER_ID "clang " __clang_version__
#elif defined(__GNUC__)
#define GRAINFLOW_COMPILER_ID "gcc " __VERSION__
#else
#define GRAINFLOW_COMPILER_ID "unknown compiler"
#endif

#if defined(_GLIBCXX_RELEASE)
#define GRAINFLOW_STDLIB_ID                                                                   \
  "libstdc++ " GRAINFLOW_STRINGIFY(_GLIBCXX_RELEASE) " (" GRAINFLOW_STRINGIFY(__GLIBCXX__) \
      ") cxx11-abi " GRAINFLOW_STRINGIFY(_GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define GRAINFLOW_STDLIB_ID "libc++ " GRAINFLOW_STRINGIFY(_LIBCPP_VERSION)
#else
#define GRAINFLOW_STDLIB_ID "unknown standard library"
#endif

/// Everything that must agree between the core and a plugin for C++ objects to cross
/// the library boundary: core version, compiler, standard library, Eigen (version and
/// alignment), nlohmann_json and the scalar type.
#define GRAINFLOW_BUILD_FINGERPRINT                                                         \
  "grainflow " GRAINFLOW_VERSION "; " GRAINFLOW_COMPILER_ID "; " GRAINFLOW_STDLIB_ID        \
  "; eigen " GRAINFLOW_STRINGIFY(EIGEN_WORLD_VERSION) "." GRAINFLOW_STRINGIFY(              \
      EIGEN_MAJOR_VERSION) "." GRAINFLOW_STRINGIFY(EIGEN_MINOR_VERSION) " align " GRAINFLOW_STRINGIFY(EIGEN_MAX_ALIGN_BYTES) \
  "; nlohmann_json " GRAINFLOW_STRINGIFY(NLOHMANN_JSON_VERSION_MAJOR) "." GRAINFLOW_STRINGIFY( \
      NLOHMANN_JSON_VERSION_MINOR) "; scalar double"

#define GRAINFLOW_ENTRY_POINT_NAME_(abi) grainflow_plugin_manifest_v##abi
#define GRAINFLOW_ENTRY_POINT_NAME(abi) GRAINFLOW_ENTRY_POINT_NAME_(abi)
/// Name of the versioned entry point, e.g. grainflow_plugin_manifest_v1.
#define GRAINFLOW_ENTRY_POINT GRAINFLOW_ENTRY_POINT_NAME(GRAINFLOW_PLUGIN_ABI_VERSION)
#define GRAINFLOW_EXPORT __attribute__((visibility("default")))

namespace grainflow {

/// The families of models. A case file selects one model of each kind by name, and lists
/// any number of observers.
enum class PluginKind : std::uint32_t { constitutive = 1, drag = 2, air = 3, boundary = 4, observer = 5 };

/// Every kind, in the order listings show them.
inline constexpr PluginKind kPluginKinds[] = {PluginKind::constitutive, PluginKind::boundary, PluginKind::drag,
                                              PluginKind::air, PluginKind::observer};

/// Name of a kind as it appears in case files and messages.
constexpr const char* kind_name(PluginKind kind) {
  switch (kind) {
    case PluginKind::constitutive: return "constitutive";
    case PluginKind::drag: return "drag";
    case PluginKind::air: return "air";
    case PluginKind::boundary: return "boundary";
    case PluginKind::observer: return "observer";
  }
  return "unknown";
}

class ConstitutiveLaw;
class DragLaw;
class AirSolver;
class Boundary;
class Observer;

/// What a plugin tells the core about itself. The first three members keep their
/// place in every ABI version, so that the core can read them from any plugin.
struct PluginManifest {
  std::uint32_t abi_version;
  std::uint32_t manifest_size;     ///< sizeof(PluginManifest) as the plugin saw it
  const char* build_fingerprint;   ///< GRAINFLOW_BUILD_FINGERPRINT as the plugin saw it
  PluginKind kind;
  const char* name;                ///< the name a case file selects it by
  const char* version;             ///< the model's own version
  const char* summary;             ///< one line: what the model is, with its reference
  /// JSON schema of the parameters: an object whose "properties" give for each
  /// parameter its "type", "unit", "default" (or membership of "required"), range
  /// ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "enum") and
  /// "description". The core validates a case against it and fills in the defaults.
  const char* parameter_schema_json;
  /// Builds the model from validated parameters (defaults filled in). Returns a pointer
  /// to the interface of `kind` (ConstitutiveLaw*, DragLaw*, AirSolver*, Boundary* or Observer*),
  /// owned by the caller and released with destroy(). May throw ParameterError.
  void* (*create)(const ModelContext& context, const nlohmann::json& parameters);
  void (*destroy)(void* model);
};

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

}  // namespace grainflow

/// Exports a model class as a plugin. Use once per plugin library, at namespace scope:
///   GRAINFLOW_PLUGIN(MyLaw, "my_law", "1.0.0", "one-line summary", kMyLawSchema)
/// MyLaw derives from one model interface and has a constructor
///   MyLaw(const grainflow::ModelContext&, const nlohmann::json& parameters).
#define GRAINFLOW_PLUGIN(ModelClass, NAME, VERSION, SUMMARY, SCHEMA_JSON)                      \
  extern "C" GRAINFLOW_EXPORT const std::uint32_t grainflow_plugin_abi_version =             \
      GRAINFLOW_PLUGIN_ABI_VERSION;                                                          \
  extern "C" GRAINFLOW_EXPORT const char grainflow_plugin_build_fingerprint[] =              \
      GRAINFLOW_BUILD_FINGERPRINT;                                                           \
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
        [](void* model) { delete static_cast<Interface_*>(model); }};                        \
    return &manifest;                                                                        \
  }
