// docs/cases.md carries the case-file reference generated from the schemas (the core's and
// every plugin's), between two markers; it must equal what `grainflow schema --markdown`
// prints now, so that the reference cannot drift from the code. Regenerate it with
//   tools/update_case_reference.sh
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <sstream>

TEST_CASE("docs/cases.md holds the current case-file reference") {
  std::ifstream in(grainflow::test::source_dir() / "docs" / "cases.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::string begin = "<!-- BEGIN GENERATED REFERENCE -->\n", end = "<!-- END GENERATED REFERENCE -->";
  const auto b = doc.find(begin), e = doc.find(end);
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  const auto generated = grainflow::test::run_cli("schema --markdown");
  REQUIRE(generated.exit_code == 0);
  CHECK(doc.substr(b + begin.size(), e - b - begin.size()) == generated.output);
}

TEST_CASE("the Python package carries the project's one version number") {
  // CMakeLists.txt's project(VERSION) is the version; python/grainflow/__init__.py repeats it.
  std::ifstream in(grainflow::test::source_dir() / "python" / "grainflow" / "__init__.py");
  std::stringstream text;
  text << in.rdbuf();
  CHECK(text.str().find(std::string("__version__ = \"") + GRAINFLOW_VERSION + "\"") != std::string::npos);
}
