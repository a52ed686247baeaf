// The schema dialect: defaults, unknown keys, types and ranges.
#include "input_error.hpp"
#include "json_reader.hpp"
#include "json_schema.hpp"

#include <doctest/doctest.h>

using namespace grainflow;
using nlohmann::json;

namespace {

const nlohmann::ordered_json schema = nlohmann::ordered_json::parse(R"({
  "type": "object", "required": ["name"],
  "properties": {
    "name": {"type": "string"},
    "speed_m_per_s": {"type": "number", "unit": "m/s", "default": 1.5, "exclusiveMinimum": 0, "maximum": 10},
    "count": {"type": "integer", "default": 3, "minimum": 1},
    "mode": {"type": "string", "enum": ["a", "b"], "default": "a"},
    "nested": {"type": "object", "properties": {"flag": {"type": "boolean", "default": true}}},
    "corner_m": {"type": "array", "minItems": 3, "maxItems": 3, "items": {"type": "number"}, "default": [0, 0, 0]}
  }})");

std::string error_of(const json& value) {
  try {
    validate_json(schema, value, "", ValidationContext{"case.json", nullptr});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("validation fills every default, nested ones included") {
  const json result = validate_json(schema, json{{"name", "x"}}, "", ValidationContext{"case.json", nullptr});
  CHECK(result["speed_m_per_s"] == 1.5);
  CHECK(result["count"] == 3);
  CHECK(result["mode"] == "a");
  CHECK(result["nested"]["flag"] == true);
  CHECK(result["corner_m"] == json::array({0, 0, 0}));
}

TEST_CASE("validation errors name the file, the JSON path, what was expected and what was found") {
  CHECK(error_of({{"name", "x"}, {"speedd", 1}}) ==
        "case.json: /speedd: expected one of the keys: name, speed_m_per_s, count, mode, nested, corner_m, "
        "found unknown key \"speedd\"");
  CHECK(error_of({{"name", "x"}, {"speed_m_per_s", "fast"}}) ==
        "case.json: /speed_m_per_s: expected a number > 0 and <= 10 (m/s), found string \"fast\"");
  CHECK(error_of({{"name", "x"}, {"speed_m_per_s", 11}}) ==
        "case.json: /speed_m_per_s: expected a number > 0 and <= 10 (m/s), found number 11");
  CHECK(error_of({{"name", "x"}, {"count", 2.5}}) == "case.json: /count: expected an integer >= 1, found number 2.5");
  CHECK(error_of({{"name", "x"}, {"mode", "c"}}) == "case.json: /mode: expected one of \"a\" \"b\", found string \"c\"");
  CHECK(error_of({{"name", "x"}, {"nested", {{"flag", 1}}}}) ==
        "case.json: /nested/flag: expected true or false, found number 1");
  CHECK(error_of({{"name", "x"}, {"corner_m", {1, 2}}}) ==
        "case.json: /corner_m: expected an array of 3 items, each a number, found array [1,2]");
  CHECK(error_of(json::object()) == "case.json: /name: expected a string (required), found nothing");
}

TEST_CASE("null is refused wherever it stands: a key with a default or without, the root, an array element") {
  // docs/cases.md, Validation: nothing in a schema means null.
  const std::string why = ", found null (leave the key out for its default, or for none where it has no default)";
  CHECK(error_of(json{{"name", "x"}, {"nested", nullptr}}) == "case.json: /nested: expected an object" + why);
  CHECK(error_of(json{{"name", "x"}, {"count", nullptr}}) == "case.json: /count: expected an integer >= 1" + why);
  CHECK(error_of(json{{"name", nullptr}}) == "case.json: /name: expected a string" + why);
  CHECK(error_of(json{{"name", "x"}, {"corner_m", {0, nullptr, 0}}}) == "case.json: /corner_m/1: expected a number" + why);
  CHECK(error_of(json(nullptr)) == "case.json: /: expected an object" + why);
}

TEST_CASE("one UTF-8 byte-order mark at the start of a JSON text is ignored (RFC 8259 section 8.1), no other") {
  // docs/cases.md, Validation.
  CHECK(parse_json_text("\xEF\xBB\xBF{\"a\": 1}", "case.json") == json{{"a", 1}});
  CHECK_THROWS_WITH_AS(parse_json_text("\xEF\xBB\xBF\xEF\xBB\xBF{}", "case.json"),
                       doctest::Contains("case.json:1:4: expected valid JSON"), InputError);
  CHECK_THROWS_WITH_AS(parse_json_text("\xFF\xFE{\0}\0", "case.json"),
                       doctest::Contains("case.json: expected JSON in UTF-8 (RFC 8259), found the byte-order mark"),
                       InputError);
}
