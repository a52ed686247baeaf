// Every kind of case-file error stops the run with exit code 2, one message that names the
// file and the JSON path, and no output written.
#include "allocation_error.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <fstream>

using namespace grainflow;
using nlohmann::json;

namespace {

json valid_case(const std::filesystem::path& out) {
  json document = json::parse(R"({
    "geometry": {"domain": {"min_m": [0, 0, 0], "max_m": [0.02, 0.005, 0.02]},
                 "faces": {"y_min": "periodic", "y_max": "periodic"}},
    "bed": {"min_m": [0, 0, 0], "counts": [8, 2, 4], "spacing_m": 2.5e-3},
    "run": {"end_time_s": 1e-5, "settle": {"enabled": false}}
  })");
  document["output"]["directory"] = out.string();
  return document;
}

struct Outcome {
  int exit_code;
  std::string message;
  bool wrote_output;
};

Outcome run_case(const json& document, const std::string& extra = "") {
  test::TempDir dir("grainflow-case-error");
  const auto out = dir.path() / "out";
  json doc = document;
  doc["output"]["directory"] = out.string();
  const auto file = dir.path() / "case.json";
  std::ofstream(file) << doc.dump(2);
  const auto result = test::run_cli("run '" + file.string() + "' " + extra);
  return {result.exit_code, result.output, std::filesystem::exists(out)};
}

}  // namespace

TEST_CASE("a valid small case runs and writes its outputs (the control for the error cases)") {
  const Outcome ok = run_case(valid_case(""));
  CHECK(ok.exit_code == 0);
  CHECK(ok.wrote_output);
}

TEST_CASE("an unknown key, a wrong type, a value out of range, an unknown plugin, a 2-D case that is not plane or a choice the law refuses give exit code 2") {
  struct Bad {
    const char* what;
    json document;
    const char* path;
    const char* expected;
  };
  json unknown_key = valid_case("");
  unknown_key["sph"]["courant"] = 0.2;
  json wrong_type = valid_case("");
  wrong_type["bed"]["spacing_m"] = "fine";
  json out_of_range = valid_case("");
  out_of_range["sph"]["courant_number"] = 3;
  json unknown_plugin = valid_case("");
  unknown_plugin["constitutive"] = {{"model", "almansy"}};
  json bad_parameter = valid_case("");
  bad_parameter["constitutive"] = {{"model", "almansi"}, {"parameters", {{"A1_0_Pa", -1}}}};
  json cross_check = valid_case("");
  cross_check["constitutive"] = {{"model", "almansi"}, {"parameters", {{"A2_0_Pa", 3e6}}}};
  json bad_plate = valid_case("");
  bad_plate["geometry"]["patches"] = json::array({{{"name", "p"}, {"min_m", {0, 0, 0.01}}, {"max_m", {0.01, 0.005, 0.02}}}});
  json plane_with_depth = valid_case("");
  plane_with_depth["dimensions"] = 2;  // bed.counts[1] is 2
  json plane_half_sphere = valid_case("");
  plane_half_sphere["dimensions"] = 2;
  plane_half_sphere["bed"]["counts"][1] = 1;
  plane_half_sphere["sph"]["deformation_gradient"] = "half_sphere";
  json plane_gravity = valid_case("");
  plane_gravity["dimensions"] = 2;
  plane_gravity["bed"]["counts"][1] = 1;
  plane_gravity["gravity_m_per_s2"] = {0, -9.8, 0};
  // A law's refusal of the SPH method (ConstitutiveLaw::refuse; the reasons: docs/model.md).
  json conventional_half_sphere = valid_case("");
  conventional_half_sphere["constitutive"] = {{"model", "mu_i"}};
  conventional_half_sphere["sph"]["deformation_gradient"] = "half_sphere";
  json infinitesimal_long_step = valid_case("");
  infinitesimal_long_step["constitutive"] = {{"model", "infinitesimal"}};
  infinitesimal_long_step["sph"] = {{"integrator", "leapfrog"}, {"courant_number", 0.7}};
  // A case's refusal of a law (refused_constitutive_laws), and a misspelt law there.
  json refused_by_case = valid_case("");
  refused_by_case["refused_constitutive_laws"] = {{"almansi", "measured to go unstable here"}};
  json refused_unknown_law = valid_case("");
  refused_unknown_law["refused_constitutive_laws"] = {{"almansy", "a typo"}};
  const Bad cases[] = {
      {"unknown key", unknown_key, "/sph/courant", "one of the keys"},
      {"wrong type", wrong_type, "/bed/spacing_m", "expected a number > 0 (m), found string \"fine\""},
      {"out of range", out_of_range, "/sph/courant_number", "expected a number > 0 and <= 1, found number 3"},
      {"unknown plugin", unknown_plugin, "/constitutive/model", "one of almansi, drucker_prager, infinitesimal, mu_i), found \"almansy\""},
      {"plugin parameter out of range", bad_parameter, "/constitutive/parameters/A1_0_Pa", "expected a number > 0"},
      {"plugin cross-check", cross_check, "/constitutive/parameters/A2_0_Pa", "A2_0_Pa < A1_0_Pa"},
      {"geometry", bad_plate, "/geometry/patches/0", "exactly one axis"},
      {"2-D bed with depth", plane_with_depth, "/bed/counts/1", "expected 1 with \"dimensions\": 2"},
      {"2-D half sphere", plane_half_sphere, "/sph/deformation_gradient", "expected \"rate_integration\""},
      {"2-D gravity along y", plane_gravity, "/gravity_m_per_s2/1", "expected 0 with \"dimensions\": 2"},
      {"a conventional law with the half sphere", conventional_half_sphere, "/sph/deformation_gradient",
       "expected \"rate_integration\" with the constitutive law \"mu_i\", found \"half_sphere\": the law makes"},
      {"the infinitesimal strain at a long step", infinitesimal_long_step, "/sph/courant_number",
       "expected at most 0.35 with the constitutive law \"infinitesimal\", found 0.7: the infinitesimal strain"},
      {"a law the case refuses", refused_by_case, "/constitutive/model",
       "expected a law this case does not refuse (/refused_constitutive_laws), found \"almansi\": measured to go"},
      {"an unknown law among the refused", refused_unknown_law, "/refused_constitutive_laws/almansy",
       "expected the name of a constitutive plugin (almansi, drucker_prager, infinitesimal, mu_i), found \"almansy\""},
  };
  for (const Bad& bad : cases) {
    CAPTURE(bad.what);
    const Outcome o = run_case(bad.document);
    CHECK(o.exit_code == 2);
    CHECK(o.message.find("case.json") != std::string::npos);
    CHECK(o.message.find(std::string(bad.path) + ":") != std::string::npos);
    CHECK(o.message.find(bad.expected) != std::string::npos);
    CHECK_FALSE(o.wrote_output);
  }
}

TEST_CASE("bad --set overrides and unreadable or malformed files give exit code 2 and write nothing") {
  const Outcome bad_value = run_case(valid_case(""), "--set sph.courant_number=-1");
  CHECK(bad_value.exit_code == 2);
  CHECK(bad_value.message.find("--set sph.courant_number=-1") != std::string::npos);
  CHECK(bad_value.message.find("/sph/courant_number:") != std::string::npos);
  CHECK_FALSE(bad_value.wrote_output);
  const Outcome no_equals = run_case(valid_case(""), "--set sph.courant_number");
  CHECK(no_equals.exit_code == 2);
  CHECK(no_equals.message.find("expected path=value") != std::string::npos);

  test::TempDir dir("grainflow-malformed");
  const auto file = dir.path() / "broken.json";
  std::ofstream(file) << "{\n  \"domain\": {\"min_m\": [0, 0, 0],,\n}";
  const auto broken = test::run_cli("check '" + file.string() + "'");
  CHECK(broken.exit_code == 2);
  CHECK(broken.output.find("broken.json:2:") != std::string::npos);
  const auto missing = test::run_cli("check '" + (dir.path() / "absent.json").string() + "'");
  CHECK(missing.exit_code == 2);
  CHECK(missing.output.find("absent.json: cannot be read") != std::string::npos);
}

TEST_CASE("--set overrides any value and run.json records the resolved case, defaults filled in") {
  test::TempDir dir("grainflow-set");
  const auto file = dir.path() / "case.json";
  std::ofstream(file) << valid_case(dir.path() / "out").dump(2);
  const auto result = test::run_cli("run '" + file.string() + "' --set sph.courant_number=0.2 --set constitutive.model=infinitesimal");
  REQUIRE(result.exit_code == 0);
  json run_info;
  std::ifstream(dir.path() / "out" / "run.json") >> run_info;
  CHECK(run_info["case"]["sph"]["courant_number"] == 0.2);
  CHECK(run_info["case"]["constitutive"]["model"] == "infinitesimal");
  CHECK(run_info["case"]["constitutive"]["parameters"]["A1_0_Pa"] == 2.5e6);  // a default, filled in
  CHECK(run_info["grainflow"]["version"] == GRAINFLOW_VERSION);
  CHECK(run_info["plugins"].size() == 2);
  CHECK(run_info["plugins"][0]["name"] == "infinitesimal");
  // The run repeats from its run.json.
  const auto again = test::run_cli("run '" + (dir.path() / "out" / "run.json").string() + "' --out '" +
                                   (dir.path() / "again").string() + "'");
  REQUIRE(again.exit_code == 0);
  std::ifstream a(dir.path() / "out" / "series.csv"), b(dir.path() / "again" / "series.csv");
  const std::string first((std::istreambuf_iterator<char>(a)), {}), second((std::istreambuf_iterator<char>(b)), {});
  CHECK(first == second);
}

TEST_CASE("Ctrl-C stops a run after the current step, with its outputs written and exit code 130") {
  test::TempDir dir("grainflow-interrupt");
  json document = valid_case(dir.path() / "out");
  document["run"]["end_time_s"] = 10.0;  // far longer than the test waits
  const auto file = dir.path() / "case.json";
  std::ofstream(file) << document.dump(2);
  // Start the run, interrupt it once it has written its first row, collect the exit code.
  const std::string script = "'" + std::string(GRAINFLOW_TEST_CLI) + "' run '" + file.string() +
                             "' > /dev/null 2>&1 & pid=$!; "
                             "for i in $(seq 1 200); do [ -s '" + (dir.path() / "out" / "series.csv").string() +
                             "' ] && break; sleep 0.05; done; sleep 0.3; kill -INT $pid; wait $pid; echo $?";
  FILE* pipe = popen(script.c_str(), "r");
  char buffer[64] = {0};
  const std::size_t got = std::fread(buffer, 1, sizeof buffer - 1, pipe);
  pclose(pipe);
  CHECK(std::stoi(std::string(buffer, got)) == 130);
  json summary;
  std::ifstream(dir.path() / "out" / "summary.json") >> summary;
  CHECK(summary["status"] == "interrupted");
  CHECK(summary["end_time_s"].get<double>() < 10.0);
  CHECK(std::filesystem::exists(dir.path() / "out" / "interrupted.chk"));
}

TEST_CASE("GRAINFLOW_PLUGIN_PATH adds plugin folders, and a stale library there is refused with exit code 2") {
  const auto listed = test::run_cli("plugins");
  CHECK(listed.exit_code == 0);
  CHECK(listed.output.find("almansi") != std::string::npos);
  const std::string stale = (test::stale_dir() / "wrong_fingerprint").string();
  FILE* pipe = popen(("GRAINFLOW_PLUGIN_PATH='" + stale + "' '" + GRAINFLOW_TEST_CLI + "' plugins 2>&1").c_str(), "r");
  std::string output;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  const int status = pclose(pipe);
  CHECK(WEXITSTATUS(status) == 2);
  CHECK(output.find("GRAINFLOW_PLUGIN_PATH: plugin library") != std::string::npos);
  CHECK(output.find("test_wrong_fingerprint.so") != std::string::npos);
  CHECK(output.find("build fingerprint") != std::string::npos);
  // Brought in by a case: the message names the case file and its /plugin_path/k.
  json document = valid_case("");
  document["plugin_path"] = {test::plugin_dir().string(), stale};
  const Outcome by_case = run_case(document);
  CHECK(by_case.exit_code == 2);
  CHECK(by_case.message.find("case.json: /plugin_path/1: plugin library " + stale) != std::string::npos);
  CHECK_FALSE(by_case.wrote_output);
}

// A key a plugin reads that its validated parameters lack (json::at throwing out_of_range in
// create()) is the plugin's slip: the message names the plugin, its file, the case's
// /constitutive/parameters and the key, never nlohmann_json's raw text (issue 37, item 4).
TEST_CASE("a parameter a plugin reads but its schema does not declare stops the run with exit code 2, naming the plugin, the case's parameters and the key") {
  const std::string folder = (test::stale_dir() / "reads_undeclared_parameter").string();
  json document = valid_case("");
  document["plugin_path"] = {folder};
  document["constitutive"] = {{"model", "reads_undeclared_parameter"}};
  const Outcome outcome = run_case(document);
  INFO(outcome.message);
  CHECK(outcome.exit_code == 2);
  CHECK(outcome.message.find("case.json: /constitutive/parameters: the constitutive plugin \"reads_undeclared_parameter\" (" +
                             folder) != std::string::npos);
  CHECK(outcome.message.find("reads the key \"youngs_modulus_Pa\", which is not there") != std::string::npos);
  CHECK(outcome.message.find("json.exception") == std::string::npos);
  CHECK_FALSE(outcome.wrote_output);
}

TEST_CASE("every case file under cases/ passes grainflow check with each constitutive law, or the law refuses its SPH method, the case refuses the law, or the law refuses the case's parameters of another") {
  int checked = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(test::source_dir() / "cases")) {
    if (entry.path().extension() != ".json" || entry.path().parent_path().filename() == "studies") continue;
    for (const char* law : {"", "almansi", "infinitesimal", "mu_i", "drucker_prager"}) {
      const std::string set = *law ? std::string(" --set constitutive.model=") + law : "";
      const auto result = test::run_cli("check '" + entry.path().string() + "'" + set);
      INFO(entry.path().filename().string() << set << ": " << result.output);
      // A law may refuse the case's SPH method (ConstitutiveLaw::refuse): exit code 2,
      // naming the key; the case then passes with what the refusals ask for.
      // A case may refuse a law (refused_constitutive_laws, with the reason): it then
      // passes only when told to run it anyway.
      const bool refused = result.exit_code == 2 && result.output.find(": /sph/") != std::string::npos &&
                           result.output.find("with the constitutive law") != std::string::npos;
      const bool refused_by_case =
          result.exit_code == 2 && result.output.find(": /constitutive/model: expected a law this case does not refuse") !=
                                       std::string::npos;
      // A case may give its own law parameters (the incline's softened moduli): another law
      // refuses them by name, and passes without them.
      const bool others_parameters = result.exit_code == 2 && *law &&
                                     result.output.find(": /constitutive/parameters/") != std::string::npos;
      CHECK((result.exit_code == 0 || refused || refused_by_case || others_parameters));
      if (refused || refused_by_case || others_parameters) {
        const std::string without_others_parameters = others_parameters ? " --set constitutive.parameters={}" : "";
        const auto complying = test::run_cli("check '" + entry.path().string() + "'" + set + without_others_parameters +
                                             " --set refused_constitutive_laws={}"
                                             " --set sph.courant_number=0.35 --set sph.deformation_gradient=rate_integration");
        INFO(complying.output);
        CHECK(complying.exit_code == 0);
      }
    }
    ++checked;
  }
  CHECK(checked > 0);
}

TEST_CASE("a case of the layout before the one geometry is refused with exit code 2, naming where each key moved") {
  // The issue's example: a slit-width ablation in air that once ran two different hoppers
  // (the grains' 40 mm slit at 100 mm, the air's 20 mm at 50 mm) can no longer be written.
  const auto ablation = test::run_cli("check '" + (test::source_dir() / "cases" / "hopper_air_coarse.json").string() +
                                      "' --set air.parameters.hopper_bottom.slit_width_m=0.02"
                                      " --set air.parameters.hopper_bottom.height_m=0.05");
  CHECK(ablation.exit_code == 2);
  CHECK(ablation.output.find("/air/parameters/hopper_bottom moved to /geometry/hopper_bottom") != std::string::npos);
  // A whole case of the old layout: every moved key is named, and nothing is written.
  const json old = json::parse(R"({
    "domain": {"min_m": [0, 0, 0], "max_m": [0.02, 0.005, 0.02]},
    "bed": {"min_m": [0, 0, 0], "counts": [8, 2, 4], "spacing_m": 2.5e-3},
    "boundary": {"model": "mirror_walls", "parameters": {"faces": {"y_min": "periodic", "y_max": "periodic"}}}
  })");
  const Outcome o = run_case(old);
  CHECK(o.exit_code == 2);
  CHECK(o.message.find("/domain moved to /geometry/domain") != std::string::npos);
  CHECK(o.message.find("/boundary/parameters/faces moved to /geometry/faces") != std::string::npos);
  CHECK(o.message.find("\"solid\" is now \"wall\"") != std::string::npos);
  CHECK_FALSE(o.wrote_output);
}

TEST_CASE("an allocation that fails is an AllocationError (exit 4) with its size and what asked for it") {
  // A vector beyond max_size() (the 1e-9 m grid's length_error) and one the system refuses
  // (std::bad_alloc) both name the size and the purpose.
  const auto message_of = [](auto&& allocate) {
    try {
      grainflow::allocating(1.5 * 1024 * 1024 * 1024, "the output grid", allocate);
    } catch (const grainflow::AllocationError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message_of([] { std::vector<double>(std::size_t(-1) / 2); }).rfind(
            "cannot allocate about 1.5 GiB for the output grid (cannot create std::vector larger than max_size()", 0) == 0);
  CHECK(message_of([] { throw std::bad_alloc(); }) ==
        "cannot allocate about 1.5 GiB for the output grid (the system refused the memory)");
  CHECK(message_of([] {}) == "no error");
}
