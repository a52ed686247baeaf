#pragma once
// grainflow plugin SDK: the manifest, what a plugin tells the core about itself. GRAINFLOW_PLUGIN
// (plugin.hpp) fills it in; a plugin never writes one by hand.

#include <grainflow/model_context.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>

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

/// The case's domain box, for a model's memory estimate (asked before the geometry is built).
struct DomainBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  int dimensions = 3;  ///< 3, or 2: the plane x-z
};

/// What a model's own grid will take, for the core's memory estimate.
struct MemoryNeed {
  double cells = 0;           ///< cells of the grid (a double: a bad case may ask for more than 2^64)
  double bytes_per_cell = 0;  ///< what one cell holds: fields and work arrays
  /// The parameter that sets the count, as a JSON pointer into the model's parameters
  /// ("/cell_size_m"); the core names it when a case cannot fit in any machine.
  const char* set_by = "";
};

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
  /// parameter its "type", "unit" (numbers and arrays of them; "1" when dimensionless),
  /// "default" (or membership of "required", or an "absent" text saying what the model
  /// does without it), range ("minimum", "maximum", "exclusiveMinimum",
  /// "exclusiveMaximum", "enum") and "description". The core holds the schema to this rule
  /// when it loads the plugin (docs/plugin-guide.md, "The parameter schema"), validates a
  /// case against it and fills in the defaults.
  const char* parameter_schema_json;
  /// Builds the model from validated parameters (defaults filled in). Returns a pointer
  /// to the interface of `kind` (ConstitutiveLaw*, DragLaw*, AirSolver*, Boundary* or Observer*),
  /// owned by the caller and released with destroy(). May throw ParameterError.
  void* (*create)(const ModelContext& context, const nlohmann::json& parameters);
  void (*destroy)(void* model);
  /// What the model's grid will take, from validated parameters and the domain, asked before
  /// the run allocates anything (a case beyond the memory limit is refused with it); null for
  /// a model without a grid of its own. GRAINFLOW_PLUGIN sets it from the model class's
  ///   static MemoryNeed memory_need(const nlohmann::json& parameters, const DomainBox& domain);
  /// where it has one (the air solver "projection" does). May throw ParameterError.
  MemoryNeed (*memory_need)(const nlohmann::json& parameters, const DomainBox& domain);
};

}  // namespace grainflow
