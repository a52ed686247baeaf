#include "json_schema.hpp"

#include "input_error.hpp"
#include "json_reader.hpp"

#include <fmt/format.h>

#include <cmath>
#include <set>

namespace grainflow {

using nlohmann::json;
using nlohmann::ordered_json;

namespace {

/// Appends the JSON text of `value` to `out` until `out` holds more than `limit` characters:
/// a message never renders more of a value than it shows.
void append_bounded_dump(const json& value, std::string& out, std::size_t limit) {
  const auto text_of = [](const json& v) { return v.dump(-1, ' ', false, json::error_handler_t::replace); };
  if (value.is_array() || value.is_object()) {
    out += value.is_array() ? '[' : '{';
    bool first = true;
    for (const auto& [key, item] : value.items()) {
      if (out.size() > limit) return;
      if (!first) out += ',';
      first = false;
      if (value.is_object()) out += text_of(json(bounded_excerpt(key, limit))) + ':';
      append_bounded_dump(item, out, limit);
    }
    out += value.is_array() ? ']' : '}';
  } else if (value.is_string()) {
    out += text_of(json(bounded_excerpt(value.get_ref<const std::string&>(), limit)));
  } else {
    out += text_of(value);
  }
}

}  // namespace

std::string describe_json_value(const json& value) {
  std::string kind;
  switch (value.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: kind = "boolean"; break;
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: kind = "number"; break;
    case json::value_t::string: kind = "string"; break;
    case json::value_t::array: kind = "array"; break;
    case json::value_t::object: kind = "object"; break;
    default: kind = "value"; break;
  }
  std::string text;
  append_bounded_dump(value, text, 60);
  return kind + " " + bounded_excerpt(text, 60);
}

namespace {

std::string number_text(const ordered_json& n) { return n.dump(); }

[[noreturn]] void fail(const ValidationContext& context, const std::string& path, const std::string& expected,
                       const std::string& found) {
  throw InputError(fmt::format("{}: {}: expected {}, found {}", context.source, path.empty() ? "/" : path,
                               expected, found));
}

std::string child_path(const std::string& path, const std::string& key) {
  std::string escaped;
  for (char c : key) {
    if (c == '~') escaped += "~0";
    else if (c == '/') escaped += "~1";
    else escaped += c;
  }
  return path + "/" + escaped;
}

bool is_number(const json& v) { return v.is_number(); }

bool is_integral(const json& v) {
  if (v.is_number_integer() || v.is_number_unsigned()) return true;
  if (v.is_number_float()) {
    const double d = v.get<double>();
    return std::isfinite(d) && std::floor(d) == d;
  }
  return false;
}

std::string range_text(const ordered_json& schema) {
  std::string lo, hi;
  if (schema.contains("minimum")) lo = ">= " + number_text(schema["minimum"]);
  if (schema.contains("exclusiveMinimum")) lo = "> " + number_text(schema["exclusiveMinimum"]);
  if (schema.contains("maximum")) hi = "<= " + number_text(schema["maximum"]);
  if (schema.contains("exclusiveMaximum")) hi = "< " + number_text(schema["exclusiveMaximum"]);
  if (!lo.empty() && !hi.empty()) return lo + " and " + hi;
  return lo + hi;
}

}  // namespace

std::string describe_schema_expectation(const ordered_json& schema) {
  const std::string type = schema.value("type", "value");
  if (type == "number" || type == "integer") {
    std::string text = type == "number" ? "a number" : "an integer";
    const std::string range = range_text(schema);
    if (!range.empty()) text += " " + range;
    if (schema.contains("unit") && schema["unit"] != "1") text += " (" + schema["unit"].get<std::string>() + ")";
    return text;
  }
  if (type == "string") {
    if (schema.contains("enum")) {
      std::string text = "one of";
      for (const auto& e : schema["enum"]) text += " \"" + e.get<std::string>() + "\"";
      return text;
    }
    return "a string";
  }
  if (type == "boolean") return "true or false";
  if (type == "array") {
    std::string text = "an array";
    if (schema.contains("minItems") && schema.contains("maxItems") && schema["minItems"] == schema["maxItems"])
      text += " of " + schema["minItems"].dump();
    else {
      if (schema.contains("minItems")) text += " of at least " + schema["minItems"].dump();
      if (schema.contains("maxItems")) text += " of at most " + schema["maxItems"].dump();
    }
    if (schema.contains("items")) text += " items, each " + describe_schema_expectation(schema["items"]);
    return text;
  }
  if (type == "object") return "an object";
  if (type == "model") return "a model selection {\"model\": NAME, \"parameters\": {...}}";
  return "a value";
}

namespace {

/// Fails with the schema's expectation and the value found unless `ok`.
void expect(bool ok, const ordered_json& schema, const json& value, const std::string& path,
            const ValidationContext& context) {
  if (!ok) fail(context, path, describe_schema_expectation(schema), describe_json_value(value));
}

json validate_number(const ordered_json& schema, const json& value, const std::string& path,
                     const ValidationContext& context) {
  const bool integer = schema["type"] == "integer";
  const auto check = [&](bool ok) { expect(ok, schema, value, path, context); };
  check(integer ? is_integral(value) : is_number(value));
  const double v = value.get<double>();
  check(std::isfinite(v));
  if (schema.contains("minimum")) check(v >= schema["minimum"].get<double>());
  if (schema.contains("maximum")) check(v <= schema["maximum"].get<double>());
  if (schema.contains("exclusiveMinimum")) check(v > schema["exclusiveMinimum"].get<double>());
  if (schema.contains("exclusiveMaximum")) check(v < schema["exclusiveMaximum"].get<double>());
  if (!integer) return value;
  // Beyond 2^53 a double no longer holds every integer, and a count would overflow.
  if (std::abs(v) > 9007199254740992.0)
    fail(context, path, describe_schema_expectation(schema) + " of magnitude at most 2^53", describe_json_value(value));
  return json(std::int64_t(v));
}

json validate_string(const ordered_json& schema, const json& value, const std::string& path,
                     const ValidationContext& context) {
  expect(value.is_string(), schema, value, path, context);
  if (value.get_ref<const std::string&>().find('\0') != std::string::npos)
    fail(context, path, describe_schema_expectation(schema) + " without NUL characters", "a NUL (\\u0000) in it");
  if (schema.contains("enum")) {
    bool found = false;
    for (const auto& e : schema["enum"]) found = found || e.get<std::string>() == value.get<std::string>();
    expect(found, schema, value, path, context);
  }
  return value;
}

json validate_array(const ordered_json& schema, const json& value, const std::string& path,
                    const ValidationContext& context) {
  expect(value.is_array(), schema, value, path, context);
  if (schema.contains("minItems")) expect(value.size() >= schema["minItems"].get<std::size_t>(), schema, value, path, context);
  if (schema.contains("maxItems")) expect(value.size() <= schema["maxItems"].get<std::size_t>(), schema, value, path, context);
  json result = json::array();
  for (std::size_t i = 0; i < value.size(); ++i)
    result.push_back(schema.contains("items")
                         ? validate_json(schema["items"], value[i], child_path(path, std::to_string(i)), context)
                         : value[i]);
  return result;
}

/// A model selection {"model": NAME, "parameters": {...}} (and "name" where named), handed to
/// the context's resolver, which validates the parameters against the model's own schema.
json validate_model(const ordered_json& schema, const json& value, const std::string& path,
                    const ValidationContext& context) {
  if (!value.is_object() || !value.contains("model") || !value["model"].is_string())
    fail(context, path, describe_schema_expectation(schema), describe_json_value(value));
  const bool named = schema.value("named", false);
  for (const auto& [key, _] : value.items()) {
    if (key != "model" && key != "parameters" && !(named && key == "name"))
      fail(context, child_path(path, key),
           named ? "one of the keys \"model\", \"name\", \"parameters\"" : "one of the keys \"model\", \"parameters\"",
           "unknown key \"" + key + "\"");
  }
  if (named && value.contains("name") && (!value["name"].is_string() || value["name"].get<std::string>().empty()))
    fail(context, child_path(path, "name"), "a non-empty string", describe_json_value(value["name"]));
  if (value.contains("parameters") && !value["parameters"].is_object())
    fail(context, child_path(path, "parameters"), "an object", describe_json_value(value["parameters"]));
  if (!context.resolve_model) return value;
  return context.resolve_model(schema.at("kind").get<std::string>(), value, path);
}

/// An object's keys against the schema's properties: an unknown key fails unless the schema
/// admits other keys ("additionalProperties": true, or a schema for each such key's value).
void check_keys(const ordered_json& properties, bool open, const json& value, const std::string& path,
                const ValidationContext& context) {
  if (open) return;
  for (const auto& [key, _] : value.items()) {
    if (properties.contains(key)) continue;
    std::string known;
    for (const auto& [name, __] : properties.items()) known += (known.empty() ? "" : ", ") + name;
    fail(context, child_path(path, key), known.empty() ? "no keys here" : "one of the keys: " + known,
         "unknown key \"" + key + "\"");
  }
}

json validate_object(const ordered_json& schema, const json& value, const std::string& path,
                     const ValidationContext& context) {
  expect(value.is_object(), schema, value, path, context);
  // "additionalProperties": true admits any other key as it is; a schema validates every
  // other key's value against it (a map keyed by names, such as patch names).
  const ordered_json& extra = schema.contains("additionalProperties") ? schema["additionalProperties"] : ordered_json(false);
  const bool map = extra.is_object();
  const bool open = map || (extra.is_boolean() && extra.get<bool>());
  const ordered_json properties = schema.value("properties", ordered_json::object());
  check_keys(properties, open, value, path, context);
  std::set<std::string> required;
  for (const auto& r : schema.value("required", ordered_json::array())) required.insert(r.get<std::string>());
  json result = open ? value : json::object();
  if (map)
    for (const auto& [key, item] : value.items())
      if (!properties.contains(key)) result[key] = validate_json(extra, item, child_path(path, key), context);
  for (const auto& [key, sub] : properties.items()) {
    const std::string sub_path = child_path(path, key);
    if (value.contains(key)) {
      result[key] = validate_json(sub, value[key], sub_path, context);
    } else if (sub.contains("default")) {
      result[key] = validate_json(sub, json(sub["default"]), sub_path, context);
    } else if (required.count(key)) {
      fail(context, sub_path, describe_schema_expectation(sub) + " (required)", "nothing");
    } else if (sub.value("type", "") == "object") {
      result[key] = validate_json(sub, json::object(), sub_path, context);
    }
  }
  return result;
}

}  // namespace

json validate_json(const ordered_json& schema, const json& value, const std::string& path,
                   const ValidationContext& context) {
  // Nothing in a schema means null: it is refused wherever it stands (docs/cases.md, Validation).
  if (value.is_null())
    fail(context, path, describe_schema_expectation(schema),
         "null (leave the key out for its default, or for none where it has no default)");
  const std::string type = schema.value("type", "");
  if (type == "number" || type == "integer") return validate_number(schema, value, path, context);
  if (type == "string") return validate_string(schema, value, path, context);
  if (type == "boolean") {
    expect(value.is_boolean(), schema, value, path, context);
    return value;
  }
  if (type == "array") return validate_array(schema, value, path, context);
  if (type == "model") return validate_model(schema, value, path, context);
  if (type == "object") return validate_object(schema, value, path, context);
  return value;
}

void for_each_schema_leaf(const ordered_json& schema, const std::string& path,
                          const std::function<void(const std::string&, const ordered_json&)>& visit) {
  if (schema.value("type", "") == "object" && schema.contains("additionalProperties") &&
      schema["additionalProperties"].is_object()) {
    for_each_schema_leaf(schema["additionalProperties"], path + "/<name>", visit);
    return;
  }
  if (schema.value("type", "") == "object" && schema.contains("properties")) {
    for (const auto& [key, sub] : schema["properties"].items()) for_each_schema_leaf(sub, path + "/" + key, visit);
    return;
  }
  visit(path, schema);
  // An array of objects: the array, then each item's keys.
  if (schema.value("type", "") == "array" && schema.contains("items") && schema["items"].contains("properties"))
    for_each_schema_leaf(schema["items"], path + "/<k>", visit);
}

}  // namespace grainflow
