// What the core compares before it calls a plugin's code (grainflow/abi.hpp): the library-ABI
// macros and the layout of the SDK's types; and what it says of a plugin built without
// optimisation. The plugins are the tiny law of tests/plugins/tiny_law.cpp, built by
// tests/CMakeLists.txt in the ways each test names.
#include "input_error.hpp"
#include "memory_estimate.hpp"
#include "plugin_compatibility.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <Eigen/Core>

using namespace grainflow;

namespace {

/// The message with which loading the folder of test plugin `name` is refused ("" if loaded).
std::string refusal(const std::string& name, PluginRegistry& r) {
  return test::load_refusal(r, test::stale_dir() / name, "test");
}

std::size_t occurrences(const std::string& text, const std::string& word) {
  std::size_t count = 0;
  for (std::size_t at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) ++count;
  return count;
}

}  // namespace

TEST_CASE("a plugin built against SDK headers that lay out MaterialResponse otherwise is refused, naming the struct, the member and the file") {
  PluginRegistry r;
  const std::string message = refusal("test_edited_sdk", r);
  INFO(message);
  CHECK(message.find((test::stale_dir() / "test_edited_sdk" / "test_edited_sdk.so").string()) != std::string::npos);
  CHECK(message.find("MaterialResponse: size 96, alignment 8 in the plugin, size 88, alignment 8 here") !=
        std::string::npos);
  CHECK(message.find("member reset_reference: size 1 at offset 88 in the plugin, size 1 at offset 80 here") !=
        std::string::npos);
  CHECK(message.find("rebuild it against this grainflow's SDK") != std::string::npos);
  CHECK(message.find("every library in the plugin folders is checked, whether the case uses it or not") !=
        std::string::npos);
  CHECK(r.plugins().empty());
}

TEST_CASE("a plugin built with -D_GLIBCXX_DEBUG is refused, naming the macro, before its layouts are compared") {
  PluginRegistry r;
  const std::string message = refusal("test_debug_stdlib", r);
  INFO(message);
  CHECK(message.find("test_debug_stdlib.so: built with other library settings than this grainflow: "
                     "_GLIBCXX_DEBUG is 1 in the plugin, not defined in this grainflow") != std::string::npos);
  CHECK(message.find("_GLIBCXX_ASSERTIONS") != std::string::npos);
  CHECK(message.find("lay out") == std::string::npos);
  CHECK(r.plugins().empty());
}

#ifdef GRAINFLOW_TEST_OTHER_CPU
TEST_CASE("a plugin built for another processor is refused where its Eigen alignment differs, naming the instruction sets") {
  PluginRegistry r;
  const std::string message = refusal("test_other_cpu", r);
  INFO(message);
  if (EIGEN_MAX_ALIGN_BYTES == 16) {  // grainflow built for the baseline x86-64 too: nothing differs
    CHECK(message.empty());
    return;
  }
  CHECK(message.find("EIGEN_MAX_ALIGN_BYTES is 16 in the plugin, " + std::to_string(EIGEN_MAX_ALIGN_BYTES) +
                     " in this grainflow") != std::string::npos);
  CHECK(message.find("this grainflow was compiled for ") != std::string::npos);
  CHECK(message.find("__AVX__") != std::string::npos);
  CHECK(message.find("GRAINFLOW_NATIVE_ARCH=OFF") != std::string::npos);
}
#endif

TEST_CASE("a plugin compiled for instruction sets the processor lacks is named before its code could run") {
  // Reference: the processor's own report (__builtin_cpu_supports). The core runs here, so
  // this processor executes every instruction set the core was compiled for; a table that
  // also claims one the processor is said to lack gives exactly that one.
  constexpr auto core_target = target_flags();
  CHECK(missing_instruction_sets(core_target, this_processor_has).empty());
  const BuildSetting newer[] = {{"__OPTIMIZE__", "1"}, {"__AVX2__", "1"}, {"__AVX512F__", "1"}, {"__AVX512BW__", "__AVX512BW__"}};
  const auto without_avx512 = [](std::string_view macro) { return !macro.starts_with("__AVX512"); };
  CHECK(missing_instruction_sets(newer, without_avx512) == std::vector<std::string>{"__AVX512F__"});
}

TEST_CASE("a plugin built without optimisation loads, and a case that uses it warns once, naming the file") {
  PluginRegistry r;
  r.load_folder(test::stale_dir() / "test_unoptimised", "test");
  const LoadedPlugin* law = r.find(PluginKind::constitutive, "test_unoptimised");
  REQUIRE(law != nullptr);
  CHECK_FALSE(law->optimised);
  CHECK(test::registry().find(PluginKind::constitutive, "almansi")->optimised);

  const std::string library = (test::stale_dir() / "test_unoptimised" / "test_unoptimised.so").string();
  const test::CommandResult check = test::run_cli(
      "check '" + (test::source_dir() / "cases" / "column.json").string() + "' --set constitutive.model=test_unoptimised" +
      " --set 'plugin_path=[\"" + (test::stale_dir() / "test_unoptimised").string() + "\"]'");
  INFO(check.output);
  CHECK(check.exit_code == 0);
  CHECK(occurrences(check.output, "plugin library " + library + " (constitutive \"test_unoptimised\") was built "
                                  "without optimisation") == 1);
}

TEST_CASE("the memory estimate asks the air plugin for its grid through the SDK") {
  const ResolvedCase resolved = resolve_case(read_case(test::source_dir() / "cases" / "hopper_air.json", {}), test::registry());
  const MemoryEstimate estimate = estimate_memory(resolved);
  REQUIRE(estimate.model_grids.size() == 1);
  const ModelGrid& air = estimate.model_grids[0];
  CHECK(air.name == "air");
  CHECK(air.set_by == "/air/parameters/cell_size_m");
  CHECK(air.cells == 80 * 4 * 200);  // the paper's Table 1: 1.25 mm cells
  CHECK(air.bytes_per_cell == 320);
  CHECK(estimate.breakdown().find("6.4e+04 air cells") != std::string::npos);
}
