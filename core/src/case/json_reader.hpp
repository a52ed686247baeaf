#pragma once
// Reading JSON that a user wrote (case and study files, --set values, a checkpoint's
// header, a run's records) strictly: what the JSON standard leaves open is refused, with a
// message of bounded length that names the source and the place.
//   - nesting deeper than kMaxJsonDepth levels (a case nests five; the limit keeps every
//     recursive walk over the value, and its destruction, far from the stack's end);
//   - a key given twice in one object (the standard lets the last one win in silence);
//   - a number beyond a double's range (1e400);
//   - a byte-order mark other than one UTF-8 mark at the start, which is ignored (RFC 8259
//     section 8.1 allows either; docs/cases.md, Validation): UTF-16's and UTF-32's are named.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <string_view>

namespace grainflow {

/// The deepest nesting of arrays and objects a document may have.
constexpr int kMaxJsonDepth = 64;

/// Parses `text`; throws InputError "<source>:<line>:<column>: ..." for a syntax error and
/// "<source>: <JSON pointer>: ..." for the refusals above.
nlohmann::json parse_json_text(const std::string& text, const std::string& source);

/// Reads and parses a JSON file with parse_json_text(); throws InputError naming the file.
nlohmann::json read_json_file(const std::filesystem::path& file);

/// `text` cut to at most `max_chars` characters (with "..." where cut), for messages that
/// quote what a user gave.
std::string bounded_excerpt(std::string_view text, std::size_t max_chars = 60);

/// What a library exception says, without nlohmann's "[json.exception.type_error.316] ".
std::string json_error_reason(const std::exception& error);

/// Throws InputError "<what>: expected UTF-8 text, found ..." unless `text` is UTF-8 (what
/// run.json and the other records cannot hold is refused before it is used).
void refuse_non_utf8(const std::string& text, const std::string& what);

}  // namespace grainflow
