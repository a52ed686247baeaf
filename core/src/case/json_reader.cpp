#include "json_reader.hpp"

#include "input_error.hpp"
#include "input_file.hpp"

#include <fmt/format.h>

#include <set>
#include <vector>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

std::string bounded_excerpt(std::string_view text, std::size_t max_chars) {
  if (text.size() <= max_chars) return std::string(text);
  return std::string(text.substr(0, max_chars > 3 ? max_chars - 3 : 0)) + "...";
}

std::string json_error_reason(const std::exception& error) {
  const std::string what = error.what();
  const auto tag = what.find("] ");
  return bounded_excerpt(what.rfind("[json.exception.", 0) == 0 && tag != std::string::npos ? what.substr(tag + 2) : what,
                         200);
}

void refuse_non_utf8(const std::string& text, const std::string& what) {
  try {
    (void)json(text).dump();
  } catch (const json::type_error& e) {  // 316: "invalid UTF-8 byte at index 3: 0xFF"
    throw InputError(fmt::format("{}: expected UTF-8 text, found {}", what, json_error_reason(e)));
  }
}

namespace {

/// Line and column of a byte offset, for syntax errors.
std::pair<std::size_t, std::size_t> line_and_column(const std::string& text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

/// Follows the parser through the document, so that a refusal can name the JSON pointer of
/// the place: one frame per open array or object.
class StrictParse {
 public:
  explicit StrictParse(std::string source) : source_(std::move(source)) {}

  bool operator()(int depth, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        begin_element();
        if (depth >= kMaxJsonDepth)
          refuse(fmt::format("expected arrays and objects nested at most {} levels deep, found deeper nesting",
                             kMaxJsonDepth));
        frames_.push_back(Frame{event == json::parse_event_t::object_start, {}, {}, 0});
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end: frames_.pop_back(); break;
      case json::parse_event_t::key: {
        Frame& object = frames_.back();
        object.key = parsed.get<std::string>();
        if (!object.keys.insert(object.key).second)
          refuse(fmt::format("expected each key once in an object, found \"{}\" twice (the JSON standard leaves "
                             "which one counts open)",
                             bounded_excerpt(object.key)));
        break;
      }
      case json::parse_event_t::value: begin_element(); break;
    }
    return true;
  }

  /// The JSON pointer of the element being read (`pending`: of the next one, which the
  /// parser has not announced yet).
  std::string pointer(bool pending = false) const {
    std::string path;
    for (std::size_t k = 0; k < frames_.size(); ++k) {
      const Frame& f = frames_[k];
      const bool next = pending && k + 1 == frames_.size();
      std::string name = f.is_object ? f.key : std::to_string(next || f.index == 0 ? f.index : f.index - 1);
      std::string escaped;
      for (char c : bounded_excerpt(name, 40)) escaped += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
      path += "/" + escaped;
    }
    return path.empty() ? "/" : path;
  }

  [[noreturn]] void refuse(const std::string& what, bool pending = false) const {
    throw InputError(fmt::format("{}: {}: {}", source_, pointer(pending), what));
  }

 private:
  struct Frame {
    bool is_object;
    std::set<std::string> keys;
    std::string key;
    std::size_t index;  ///< elements of an array begun so far
  };
  void begin_element() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().index;
  }

  std::string source_;
  std::vector<Frame> frames_;
};

}  // namespace

json parse_json_text(const std::string& text, const std::string& source) {
  // The parser skips one UTF-8 byte-order mark at the start; UTF-16 and UTF-32 it would call
  // a syntax error without saying why.
  using std::string_view;
  for (const string_view mark : {string_view("\xFF\xFE"), string_view("\xFE\xFF"), string_view("\0\0\xFE\xFF", 4)})
    if (string_view(text).substr(0, mark.size()) == mark)
      throw InputError(fmt::format("{}: expected JSON in UTF-8 (RFC 8259), found the byte-order mark of UTF-16 or "
                                   "UTF-32; save the file as UTF-8",
                                   source));
  StrictParse strict(source);
  try {
    return json::parse(text, std::ref(strict));
  } catch (const json::parse_error& e) {
    const auto [line, column] = line_and_column(text, e.byte == 0 ? 0 : e.byte - 1);
    const std::string what = e.what();
    const auto colon = what.find(": ");  // "[json.exception.parse_error.101] parse error at line 1, column 3: "
    throw InputError(fmt::format("{}:{}:{}: expected valid JSON, found a syntax error ({})", source, line, column,
                                 bounded_excerpt(colon == std::string::npos ? what : what.substr(colon + 2), 200)));
  } catch (const json::out_of_range& e) {  // 406: "number overflow parsing '1e400'"
    const std::string what = e.what();
    const auto open = what.find('\''), close = what.rfind('\'');
    const std::string number = open < close ? what.substr(open + 1, close - open - 1) : what;
    strict.refuse(fmt::format("expected a number within a double's range (magnitude below 1.8e308), found {}",
                              bounded_excerpt(number)),
                  /*pending=*/true);
  }
}

json read_json_file(const fs::path& file) { return parse_json_text(read_input_file(file), file.string()); }

}  // namespace grainflow
