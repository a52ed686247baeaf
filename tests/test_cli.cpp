// The command line of grainflow and grainflow-bench: every command answers --help, and an
// option it does not take, a missing case file or a bad value is refused with exit code 2
// and a message that names it. Only `check` and `--help` run here: no simulation.
#include "test_support.hpp"

#include <doctest/doctest.h>

using namespace grainflow;

namespace {

std::string column_case() { return "'" + (test::source_dir() / "cases" / "column.json").string() + "'"; }

bool mentions(const test::CommandResult& result, const std::string& text) {
  return result.output.find(text) != std::string::npos;
}

}  // namespace

TEST_CASE("cli: grainflow --help, --version and each command's --help exit 0 and print its usage") {
  // The top-level help lists the commands; --version names the program.
  const auto help = test::run_cli("--help");
  CHECK(help.exit_code == 0);
  for (const char* command : {"run", "check", "study", "plugins", "schema"}) CHECK(mentions(help, command));
  const auto version = test::run_cli("--version");
  CHECK(version.exit_code == 0);
  CHECK(mentions(version, "grainflow " GRAINFLOW_VERSION));
  // `run --help` (refused as an unknown option before CLI11) prints run's usage, naming --until.
  const auto run_help = test::run_cli("run --help");
  CHECK(run_help.exit_code == 0);
  CHECK(mentions(run_help, "Usage"));
  CHECK(mentions(run_help, "--until"));
  CHECK(mentions(run_help, "--from"));
  // The other commands answer --help too, each with its own options only.
  const auto check_help = test::run_cli("check --help");
  CHECK(check_help.exit_code == 0);
  CHECK(mentions(check_help, "--set"));
  CHECK_FALSE(mentions(check_help, "--until"));
  CHECK(test::run_cli("plugins --help").exit_code == 0);
  const auto schema_help = test::run_cli("schema --help");
  CHECK(schema_help.exit_code == 0);
  CHECK(mentions(schema_help, "--markdown"));
  const auto study_help = test::run_cli("study --help");
  CHECK(study_help.exit_code == 0);
  CHECK(mentions(study_help, "--dry-run"));
  CHECK_FALSE(mentions(study_help, "--until"));
}

TEST_CASE("cli: an option that a command does not take exits 2 and names the option") {
  // check takes CASE and --set only: run's --from and schema's --markdown are refused
  // (before CLI11 both were silently accepted and the check exited 0).
  const auto from = test::run_cli("check " + column_case() + " --from x");
  CHECK(from.exit_code == 2);
  CHECK(mentions(from, "\"--from\""));
  const auto markdown = test::run_cli("check " + column_case() + " --markdown");
  CHECK(markdown.exit_code == 2);
  CHECK(mentions(markdown, "\"--markdown\""));
  // plugins takes no option at all.
  const auto bogus = test::run_cli("plugins --bogus");
  CHECK(bogus.exit_code == 2);
  CHECK(mentions(bogus, "\"--bogus\""));
  // schema takes --markdown only, and no argument.
  CHECK(test::run_cli("schema --set a=1").exit_code == 2);
  CHECK(test::run_cli("schema extra").exit_code == 2);
}

TEST_CASE("cli: a missing or extra case file, or an unknown command, exits 2") {
  // run and check need a case file; the message says so.
  const auto run = test::run_cli("run");
  CHECK(run.exit_code == 2);
  CHECK(mentions(run, "expected a case file"));
  CHECK(test::run_cli("check").exit_code == 2);
  const auto study = test::run_cli("study");
  CHECK(study.exit_code == 2);
  CHECK(mentions(study, "expected a study file"));
  CHECK(test::run_cli("study " + column_case() + " --jobs 0").exit_code == 2);
  // A second case file is refused, not ignored.
  const auto two = test::run_cli("check " + column_case() + " " + column_case());
  CHECK(two.exit_code == 2);
  CHECK(mentions(two, "unexpected argument \"" + (test::source_dir() / "cases" / "column.json").string()));
  // No command, or one that does not exist.
  CHECK(test::run_cli("").exit_code == 2);
  const auto unknown = test::run_cli("frobnicate");
  CHECK(unknown.exit_code == 2);
  CHECK(mentions(unknown, "\"frobnicate\""));
}

TEST_CASE("cli: a bad --until value exits 2 and the message names --until, what it expects and what it found") {
  // A --from that does not exist and an --out in a temporary folder: should a bad value ever
  // be taken, the run stops at the checkpoint at once instead of simulating the column (and the
  // message then fails the check on --until).
  test::TempDir dir("grainflow-cli-until");
  const std::string guard =
      " --from '" + (dir.path() / "absent.chk").string() + "' --out '" + (dir.path() / "out").string() + "'";
  for (const char* bad : {"abc", "inf", "nan", "-1", "1s"}) {
    CAPTURE(bad);
    const auto result = test::run_cli("run " + column_case() + " --until='" + bad + "'" + guard);
    CHECK(result.exit_code == 2);
    CHECK(mentions(result, "--until"));
    CHECK(mentions(result, "expected a finite time >= 0 in seconds, found \"" + std::string(bad) + "\""));
  }
  // The same with the value as a separate argument; and --until with no value at all (CLI11's
  // message: "--until: 1 required T missing").
  const auto separate = test::run_cli("run " + column_case() + " --until abc" + guard);
  CHECK(separate.exit_code == 2);
  CHECK(mentions(separate, "found \"abc\""));
  const auto missing = test::run_cli("run " + column_case() + guard + " --until");
  CHECK(missing.exit_code == 2);
  CHECK(mentions(missing, "--until"));
  CHECK_FALSE(std::filesystem::exists(dir.path() / "out"));
}

TEST_CASE("cli: check takes --set both as --set path=value and as --set=path=value, before or after the case") {
  // Valid overrides: the check passes (exit 0) whichever spelling and order is used.
  CHECK(test::run_cli("check " + column_case() + " --set sph.courant_number=0.2").exit_code == 0);
  CHECK(test::run_cli("check " + column_case() + " --set=sph.courant_number=0.2").exit_code == 0);
  CHECK(test::run_cli("check --set sph.courant_number=0.2 " + column_case()).exit_code == 0);
  // A bad override is still the case's InputError (exit 2, the value named).
  const auto bad = test::run_cli("check " + column_case() + " --set=sph.courant_number=-1");
  CHECK(bad.exit_code == 2);
  CHECK(mentions(bad, "/sph/courant_number:"));
}

TEST_CASE("cli: --set KEY=null takes the key out: the case in air becomes the vacuum") {
  // Reference: the schema's rule that an absent "air" (with its "drag") is a vacuum.
  const std::string air = "'" + (test::source_dir() / "cases" / "hopper_air.json").string() + "'";
  const auto vacuum = test::run_cli("check " + air + " --set air=null --set drag=null");
  CHECK(vacuum.exit_code == 0);
  CHECK(mentions(vacuum, "vacuum"));
  const auto refused = [&](const std::string& set, const std::string& words) {
    const auto result = test::run_cli("check " + air + " --set " + set);
    return result.exit_code == 2 && mentions(result, words);
  };
  // Half of it is refused as before: the air and the drag come together.
  CHECK(refused("air=null", "/air: expected an air model too"));
  // A key with a default takes its default; a required one is then missing.
  CHECK(test::run_cli("check " + air + " --set sph.courant_number=null").exit_code == 0);
  CHECK(refused("bed=null", "/bed: expected an object (required), found nothing"));
  // An array element is not taken out (the others would move): null is refused there.
  CHECK(refused("geometry.domain.max_m.2=null", "/geometry/domain/max_m/2: expected a number, found null"));
}

TEST_CASE("cli: grainflow-bench --help exits 0, an unknown option exits 2") {
  // --help lists the benchmark's options.
  const auto help = test::run_program(GRAINFLOW_TEST_BENCH, "--help");
  CHECK(help.exit_code == 0);
  CHECK(mentions(help, "--steps"));
  CHECK(mentions(help, "--threads"));
  // An unknown option, a missing case file or a bad count is refused before anything runs.
  const auto bogus = test::run_program(GRAINFLOW_TEST_BENCH, column_case() + " --bogus");
  CHECK(bogus.exit_code == 2);
  CHECK(mentions(bogus, "--bogus"));
  CHECK(test::run_program(GRAINFLOW_TEST_BENCH, "").exit_code == 2);
  CHECK(test::run_program(GRAINFLOW_TEST_BENCH, column_case() + " --steps abc").exit_code == 2);
}
