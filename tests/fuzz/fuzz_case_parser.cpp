// libFuzzer target: the case parser. Any bytes, read as a case file, must give a case or an
// InputError; never a crash, a hang, another exception or a sanitizer report (issue 18).
// Built by tools/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include "case.hpp"
#include "input_error.hpp"
#include "json_schema.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json document = grainflow::parse_json_text(text, "fuzz.json");
    // The core schema, models taken as given (no plugins: the parser and validator alone).
    grainflow::ValidationContext context{"fuzz.json", nullptr};
    (void)grainflow::validate_json(grainflow::case_schema(), document, "", context);
  } catch (const grainflow::InputError&) {
  }
  return 0;
}
