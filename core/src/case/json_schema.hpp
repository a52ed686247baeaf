#pragma once
// Validation of JSON values against the small JSON-schema dialect that the core's case
// schema and every plugin's parameter schema are written in:
//   "type": "object" | "number" | "integer" | "string" | "boolean" | "array" | "model"
//   objects: "properties", "required", "additionalProperties" (false unless true; a schema:
//            every other key's value validated against it, a map keyed by names)
//   numbers: "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "unit"
//   strings: "enum";  arrays: "items", "minItems", "maxItems"
//   "model": a plugin selection {"model": NAME, "parameters": {...}} of plugin "kind"
//            ("named": true admits a "name" too, for observers)
//   every node: "default", "description"; a plugin's parameter without a default and not
//            "required": "absent", what the model does without it (docs/plugin-guide.md)
// Validation fills in every default, so that the result is the resolved value.

#include <nlohmann/json.hpp>

#include <functional>
#include <string>

namespace grainflow {

/// Resolves a "model" node: validates `selection` (already checked to be an object with a
/// string "model") for plugin kind `kind`, returning it with defaults filled in. Throws
/// InputError, naming `path`, for an unknown name or bad parameters.
using ModelResolver = std::function<nlohmann::json(const std::string& kind, const nlohmann::json& selection,
                                                   const std::string& path)>;

struct ValidationContext {
  std::string source;  ///< what the message names first: the file, with any --set noted
  ModelResolver resolve_model;
};

/// Returns `value` validated against `schema` with every default filled in. `path` is the
/// JSON pointer of `value` in its document ("" for the root). Throws InputError with one
/// message: "<source>: <path>: expected <what>, found <what>".
nlohmann::json validate_json(const nlohmann::ordered_json& schema, const nlohmann::json& value,
                             const std::string& path, const ValidationContext& context);

/// Short rendering of a JSON value for messages.
std::string describe_json_value(const nlohmann::json& value);

/// "a number in [0, 1]" and the like, from a schema node.
std::string describe_schema_expectation(const nlohmann::ordered_json& schema);

/// Calls `visit(path, node)` for every leaf parameter of a schema, depth first, in the
/// order the schema lists them (for the parameter listing and the case-file reference).
void for_each_schema_leaf(const nlohmann::ordered_json& schema, const std::string& path,
                          const std::function<void(const std::string&, const nlohmann::ordered_json&)>& visit);

}  // namespace grainflow
