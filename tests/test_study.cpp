// grainflow study (docs/studies.md): every run resolved before anything runs, a bad value
// named by its axis, value and JSON path; runs into folders named by their axes and seed,
// a shared settled stage, study.csv and study.md; a rerun keeps what is done and reruns
// what changed, setting the old folder aside.
#include "communicator.hpp"
#include "run.hpp"
#include "study.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>

using nlohmann::json;

namespace {

std::string text_of(const std::filesystem::path& file) {
  std::ifstream in(file);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

/// A study of the 2-D column collapse at 5 mm (6 x 6 particles), settled once for 5 ms,
/// then 10 ms per run: two laws, two replicates.
json small_study(const std::string& mu_i_set) {
  const std::string collapse = (grainflow::test::source_dir() / "cases" / "validation" / "column_collapse_2d.json").string();
  return json{
      {"case", collapse},
      {"set", {"bed.spacing_m=0.005", "bed.counts=[6,1,6]", "run.end_time_s=0.01", "output.snapshot_interval_s=0",
               "run.settle.max_time_s=0.005"}},
      {"stage", {{"enabled", true}}},
      {"axes", {{{"name", "law"},
                 {"values", {{{"name", "almansi"}, {"set", {"constitutive.model=almansi"}}},
                             {{"name", "mu_i"}, {"set", {"constitutive.model=mu_i", mu_i_set}}}}}}}},
      {"replicates", 2},
      {"threads_per_run", 1},
      {"metrics", {{{"name", "run-out front"}, {"summary_key", "deposit.front_m"}, {"unit", "m"},
                    {"reference", 0.04}, {"band", 0.01}, {"reference_source", "a test value"}}}}};
}

grainflow::test::CommandResult study(const std::filesystem::path& file, const std::string& options = "") {
  return grainflow::test::run_cli("study '" + file.string() + "' " + options);
}

}  // namespace

TEST_CASE("study: a bad value is refused before anything runs, naming the study, the axis, the value and the JSON path") {
  grainflow::test::TempDir dir("grainflow-study-bad");
  json bad = small_study("sph.courant_number=0.7");
  bad["axes"][0]["values"][1]["set"] = {"constitutive.model=mu_j"};
  bad["output_directory"] = (dir.path() / "out").string();
  std::ofstream(dir.path() / "bad.json") << bad.dump(2);
  const auto result = study(dir.path() / "bad.json");
  INFO(result.output);
  CHECK(result.exit_code == 2);
  CHECK(result.output.find("bad.json: axis \"law\" value \"mu_i\" (/axes/0/values/1)") != std::string::npos);
  CHECK(result.output.find("/constitutive/model: expected the name of a constitutive plugin") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.path() / "out"));

  // A bed on a wall (moved 1 mm along x, its last column of particles 1.5 mm from the gate at
  // L0 = 30 mm, closer than half a spacing) is the bed's check, which a run meets only as it
  // starts: the study meets it at load.
  json through_gate = small_study("bed.min_m=[0.001,0,0]");
  through_gate["output_directory"] = (dir.path() / "out").string();
  through_gate["stage"]["enabled"] = false;
  std::ofstream(dir.path() / "gate.json") << through_gate.dump(2);
  const auto gate = study(dir.path() / "gate.json", "--dry-run");
  INFO(gate.output);
  CHECK(gate.exit_code == 2);
  CHECK(gate.output.find("gate.json: axis \"law\" value \"mu_i\" (/axes/0/values/1)") != std::string::npos);
  CHECK(gate.output.find("/bed: expected every particle at least half a spacing") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.path() / "out"));

  json unknown = small_study("sph.courant_number=0.7");
  unknown["replicate"] = 3;
  std::ofstream(dir.path() / "unknown.json") << unknown.dump(2);
  const auto refused = study(dir.path() / "unknown.json");
  CHECK(refused.exit_code == 2);
  CHECK(refused.output.find("unknown.json: /replicate: expected one of the keys") != std::string::npos);
}

TEST_CASE("study: runs of many ranks start under mpirun, and a build without MPI refuses them before anything runs") {
  grainflow::test::TempDir dir("grainflow-study-ranks");
  json ranked = small_study("sph.courant_number=0.7");
  ranked["set"].push_back("run.perturbation.velocity_m_per_s=0.001");  // drawn by particle id on many ranks
  ranked["output_directory"] = (dir.path() / "out").string();
  for (const std::string option : {"", "--ranks 2"}) {
    CAPTURE(option);
    ranked["ranks_per_run"] = option.empty() ? 2 : 1;
    std::ofstream(dir.path() / "ranked.json") << ranked.dump(2);
    const auto result = study(dir.path() / "ranked.json", option + " --dry-run");
    INFO(result.output);
    if (grainflow::MpiSession::built_with_mpi()) {
      CHECK(result.exit_code == 0);
      CHECK(result.output.find("on 2 ranks each") != std::string::npos);
      CHECK(result.output.find("mpirun -np 2 --bind-to none") != std::string::npos);
    } else {
      CHECK(result.exit_code == 2);
      CHECK(result.output.find(option.empty() ? "/ranks_per_run: expected 1 in a grainflow built without MPI"
                                              : "--ranks: expected 1 in a grainflow built without MPI") != std::string::npos);
    }
    CHECK_FALSE(std::filesystem::exists(dir.path() / "out"));
  }
}

TEST_CASE("study: runs, a shared stage, study.csv and study.md; a rerun keeps what is done and reruns what changed") {
  grainflow::test::TempDir dir("grainflow-study");
  const std::filesystem::path file = dir.path() / "collapse.json", out = dir.path() / "out";
  std::ofstream(file) << small_study("sph.courant_number=0.7").dump(2);
  const auto first = study(file, "--out '" + out.string() + "' --jobs 2");
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  for (const char* run : {"stage", "law-almansi_seed1", "law-almansi_seed2", "law-mu_i_seed1", "law-mu_i_seed2"})
    CHECK_MESSAGE(std::filesystem::exists(out / run / "summary.json"), run);
  // Every run branched from the stage's settled bed.
  const json run_info = json::parse(text_of(out / "law-mu_i_seed2" / "run.json"));
  CHECK(run_info["grainflow"]["from_checkpoint"].get<std::string>().find("stage/settled.chk") != std::string::npos);
  CHECK(run_info["case"]["run"]["seed"] == 2);

  const std::string csv = text_of(out / "study.csv");
  CHECK(csv.rfind("run,law,seed,status,exit_code,wall_time_s,", 0) == 0);
  CHECK(csv.find("\nlaw-mu_i_seed2,mu_i,2,done,0,") != std::string::npos);
  CHECK(csv.find(",deposit.front_m,") != std::string::npos);
  const std::string md = text_of(out / "study.md");
  CHECK(md.find("## run-out front [m]") != std::string::npos);
  CHECK(md.find("| almansi | 2 (2) |") != std::string::npos);

  // Run again: nothing is run. Then one value changes: its two runs are set aside and rerun.
  const auto again = study(file, "--out '" + out.string() + "'");
  CHECK(again.exit_code == 0);
  CHECK(again.output.find("0 run(s) done now, 5 kept from before") != std::string::npos);
  std::ofstream(file) << small_study("sph.courant_number=0.6").dump(2);
  const auto changed = study(file, "--out '" + out.string() + "' --jobs 2");
  INFO(changed.output);
  CHECK(changed.exit_code == 0);
  CHECK(changed.output.find("2 run(s) done now, 3 kept from before") != std::string::npos);
  CHECK(std::filesystem::exists(out / "superseded" / "law-mu_i_seed1.1" / "summary.json"));
  CHECK(json::parse(text_of(out / "law-mu_i_seed1" / "run.json"))["case"]["sph"]["courant_number"] == 0.6);

  // --report rebuilds the tables from the folders and the study's record alone.
  const std::string after_change = text_of(out / "study.csv");
  std::filesystem::remove(out / "study.csv");
  CHECK(study(file, "--out '" + out.string() + "' --report").exit_code == 0);
  CHECK(text_of(out / "study.csv") == after_change);
  CHECK(std::filesystem::exists(out / "figures" / "metric_1_run_out_front.svg"));

  // A second study into a folder that a running one holds is refused (here: this process's id).
  std::ofstream(out / "study.lock") << getpid() << "\n";
  const auto locked = study(file, "--out '" + out.string() + "'");
  CHECK(locked.exit_code == 2);
  CHECK(locked.output.find("expected no other grainflow study running into this folder") != std::string::npos);
}

TEST_CASE("study: runs are launched seed by seed, so that a study stopped partway holds replicates of every variant") {
  grainflow::test::TempDir dir("grainflow-study-order");
  std::ofstream(dir.path() / "order.json") << small_study("sph.courant_number=0.7").dump(2);
  const auto result = study(dir.path() / "order.json", "--dry-run --out '" + (dir.path() / "out").string() + "'");
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  std::vector<std::size_t> at;
  for (const char* run : {"\nlaw-almansi_seed1 ", "\nlaw-mu_i_seed1 ", "\nlaw-almansi_seed2 ", "\nlaw-mu_i_seed2 "})
    at.push_back(result.output.find(run));
  CHECK(at[0] != std::string::npos);
  CHECK(at[3] != std::string::npos);
  CHECK(std::is_sorted(at.begin(), at.end()));
}

TEST_CASE("study: every study under cases/studies/ resolves every run (grainflow study --dry-run)") {
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(grainflow::test::source_dir() / "cases" / "studies")) {
    if (entry.path().extension() != ".json") continue;
    grainflow::test::TempDir dir("grainflow-study-dry");
    const auto result = study(entry.path(), "--dry-run --out '" + (dir.path() / "out").string() + "'");
    INFO(entry.path().filename().string() << ": " << result.output);
    CHECK(result.exit_code == 0);
    CHECK(result.output.find(" pending ") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir.path() / "out"));
    ++checked;
  }
  CHECK(checked > 0);
}

TEST_CASE("study: SIGTERM stops every run with its interrupted.chk (exit 130), and the next call continues them") {
  // Reference: grainflow run's own continuation in place (tests/test_hopper.cpp); here the
  // study must hand each run its interrupted.chk and record the interruption.
  grainflow::test::TempDir dir("grainflow-study-interrupt");
  const std::filesystem::path file = dir.path() / "collapse.json", out = dir.path() / "out";
  json two_seeds = small_study("sph.courant_number=0.7");
  two_seeds["set"] = {"run.end_time_s=0.6", "output.snapshot_interval_s=0", "run.settle.max_time_s=0.005"};
  two_seeds["axes"][0]["values"].erase(1);  // almansi alone: the collapse of 288 particles, about 10 s a run
  two_seeds["stage"]["enabled"] = false;
  std::ofstream(file) << two_seeds.dump(2);
  const std::string command = "'" + std::string(GRAINFLOW_TEST_CLI) + "' study '" + file.string() + "' --out '" +
                              out.string() + "' --jobs 2";
  const auto stopped = grainflow::test::run_program("/bin/sh", "-c \"" + command + " & sleep 3; kill -TERM \\$!; wait \\$!\"");
  INFO(stopped.output);
  CHECK(stopped.exit_code == 130);
  for (const char* run : {"law-almansi_seed1", "law-almansi_seed2"}) {
    CHECK_MESSAGE(std::filesystem::exists(out / run / "interrupted.chk"), run);
    CHECK(json::parse(text_of(out / "study_runs.json"))["runs"][run]["status"] == "interrupted");
  }
  const double stopped_wall_s = json::parse(text_of(out / "study_runs.json"))["runs"]["law-almansi_seed1"]["wall_time_s"];
  const auto continued = study(file, "--out '" + out.string() + "' --jobs 2");
  INFO(continued.output);
  CHECK(continued.exit_code == 0);
  CHECK(continued.output.find("2 run(s) done now, 0 kept from before") != std::string::npos);
  const json run_info = json::parse(text_of(out / "law-almansi_seed1" / "run.json"));
  CHECK(run_info["grainflow"]["from_checkpoint"].get<std::string>().find("interrupted.chk") != std::string::npos);
  CHECK(json::parse(text_of(out / "law-almansi_seed1" / "summary.json"))["status"] == "done");
  // The record's wall time is the whole run's: the part before the stop and the part after.
  const json record = json::parse(text_of(out / "study_runs.json"))["runs"]["law-almansi_seed1"];
  CHECK(record["wall_time_s"].get<double>() ==
        doctest::Approx(stopped_wall_s + record["wall_time_of_this_part_s"].get<double>()));
}

TEST_CASE("study: a run killed without its summary continues from its newest periodic checkpoint and writes the uninterrupted run's series") {
  // What SIGKILL (a machine going down, an out-of-memory kill, Slurm past its grace time)
  // leaves: the rows and snapshots written after the last periodic checkpoint, but no
  // summary.json, no final.chk and no interrupted.chk. Reference: a restart is exact with
  // one thread (tests/test_hopper.cpp), so the continued run's series.csv must equal the
  // uninterrupted run's character for character.
  grainflow::test::TempDir dir("grainflow-study-killed");
  const std::filesystem::path file = dir.path() / "collapse.json", out = dir.path() / "out";
  json one_run = small_study("sph.courant_number=0.7");
  one_run["set"].push_back("run.end_time_s=0.02");
  one_run["set"].push_back("output.checkpoint_interval_s=0.005");
  one_run["axes"][0]["values"].erase(1);
  one_run["stage"]["enabled"] = false;
  one_run["replicates"] = 1;
  std::ofstream(file) << one_run.dump(2);
  const std::filesystem::path run = out / "law-almansi_seed1";
  REQUIRE(study(file, "--out '" + out.string() + "'").exit_code == 0);
  const std::string uninterrupted = text_of(run / "series.csv");
  std::filesystem::remove(run / "summary.json");
  std::filesystem::remove(run / "final.chk");
  const std::filesystem::path newest = grainflow::newest_periodic_checkpoint(run);
  REQUIRE(!newest.empty());
  CHECK(newest.filename().string().rfind("t_0.015", 0) == 0);  // of 0.005, 0.010 and 0.015 s

  const auto planned = study(file, "--out '" + out.string() + "' --dry-run");
  INFO(planned.output);
  CHECK(planned.output.find("killed") != std::string::npos);
  CHECK(planned.output.find(newest.string()) != std::string::npos);
  const auto continued = study(file, "--out '" + out.string() + "'");
  INFO(continued.output);
  CHECK(continued.exit_code == 0);
  CHECK(continued.output.find("1 run(s) done now, 0 kept from before") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out / "superseded"));
  CHECK(json::parse(text_of(run / "run.json"))["grainflow"]["from_checkpoint"] == newest.string());
  CHECK(json::parse(text_of(run / "summary.json"))["status"] == "done");
  CHECK(std::count(uninterrupted.begin(), uninterrupted.end(), '\n') > 4);
  CHECK(text_of(run / "series.csv") == uninterrupted);
  // Its wall time: from its start (run.json) to the checkpoint's writing, then this part.
  const json record = json::parse(text_of(out / "study_runs.json"))["runs"]["law-almansi_seed1"];
  CHECK(record["continued_from"] == newest.string());
  REQUIRE(record["wall_time_s"].is_number());
  CHECK(record["wall_time_s"].get<double>() >= record["wall_time_of_this_part_s"].get<double>());

  // Killed again, now in a part that itself continued the run, with no record of what its
  // earlier part took: the run goes on, and its wall time is left blank, not understated.
  std::filesystem::remove(run / "summary.json");
  std::filesystem::remove(run / "final.chk");
  REQUIRE(study(file, "--out '" + out.string() + "'").exit_code == 0);
  CHECK(json::parse(text_of(out / "study_runs.json"))["runs"]["law-almansi_seed1"]["wall_time_s"].is_null());
  CHECK(text_of(out / "study.csv").find("\nlaw-almansi_seed1,almansi,1,done,0,,") != std::string::npos);
  CHECK(text_of(run / "series.csv") == uninterrupted);
}

TEST_CASE("study: a checkpoint is a run folder's own only in that folder or its checkpoints/, not in a folder whose name extends it") {
  // What decides whether a killed part was itself a continuation (the study's wall time of
  // a continued run) and whether `grainflow run --from` continues a folder's run: seed1 must
  // not claim seed10's checkpoints, which a comparison of path prefixes did.
  grainflow::test::TempDir dir("grainflow-study-own-checkpoint");
  const std::filesystem::path seed1 = dir.path() / "law-almansi_seed1", seed10 = dir.path() / "law-almansi_seed10";
  std::filesystem::create_directories(seed1 / "checkpoints");
  std::filesystem::create_directories(seed10 / "checkpoints");
  CHECK(grainflow::checkpoint_of_run_folder(seed1 / "checkpoints" / "t_0.500000.chk", seed1));
  CHECK(grainflow::checkpoint_of_run_folder(seed1 / "interrupted.chk", seed1));
  CHECK(grainflow::checkpoint_of_run_folder(seed1 / "." / "checkpoints" / "t_0.5.chk", seed1));
  CHECK_FALSE(grainflow::checkpoint_of_run_folder(seed10 / "checkpoints" / "t_0.500000.chk", seed1));
  CHECK_FALSE(grainflow::checkpoint_of_run_folder(seed10 / "interrupted.chk", seed1));
  CHECK_FALSE(grainflow::checkpoint_of_run_folder(dir.path() / "stage" / "settled.chk", seed1));
}

TEST_CASE("study: --reuse-from takes another study's finished runs of the same case and settled bed, and nothing else") {
  // A study of almansi alone is run; a study of almansi and mu_i then takes its stage and two
  // runs whole and runs only mu_i's. A third, whose stage settles for another time (stage.set),
  // has runs of the same cases but another settled bed: it takes nothing.
  grainflow::test::TempDir dir("grainflow-study-reuse");
  json almansi_only = small_study("sph.courant_number=0.7");
  almansi_only["axes"][0]["values"].erase(1);
  std::ofstream(dir.path() / "almansi.json") << almansi_only.dump(2);
  std::ofstream(dir.path() / "both.json") << small_study("sph.courant_number=0.7").dump(2);
  json other_bed = small_study("sph.courant_number=0.7");
  other_bed["stage"]["set"] = {"run.settle.max_time_s=0.004"};
  std::ofstream(dir.path() / "other_bed.json") << other_bed.dump(2);
  const std::filesystem::path first = dir.path() / "first", second = dir.path() / "second";
  REQUIRE(study(dir.path() / "almansi.json", "--out '" + first.string() + "'").exit_code == 0);

  const auto both = study(dir.path() / "both.json", "--out '" + second.string() + "' --reuse-from '" + first.string() + "'");
  INFO(both.output);
  CHECK(both.exit_code == 0);
  CHECK(both.output.find("study: law-almansi_seed2 taken from " + (first / "law-almansi_seed2").string()) != std::string::npos);
  CHECK(both.output.find("2 run(s) done now, 3 kept from before") != std::string::npos);
  CHECK(text_of(second / "law-almansi_seed1" / "series.csv") == text_of(first / "law-almansi_seed1" / "series.csv"));
  const json record = json::parse(text_of(second / "study_runs.json"))["runs"]["law-almansi_seed1"];
  CHECK(record["taken_from"] == (first / "law-almansi_seed1").string());
  CHECK(record["wall_time_s"].is_number());
  CHECK(json::parse(text_of(second / "study_runs.json"))["runs"]["law-mu_i_seed1"]["status"] == "done");

  // The third study's runs are of the same cases as the first's; its stage is not.
  const grainflow::Study first_study = grainflow::load_study(dir.path() / "almansi.json", first),
                         other_study = grainflow::load_study(dir.path() / "other_bed.json", first);
  CHECK(grainflow::results_relevant_case(first_study.runs[0].resolved_case) ==
        grainflow::results_relevant_case(other_study.runs[0].resolved_case));
  CHECK(grainflow::results_relevant_case(first_study.stages[0].resolved_case) !=
        grainflow::results_relevant_case(other_study.stages[0].resolved_case));
  const auto other = study(dir.path() / "other_bed.json",
                           "--out '" + (dir.path() / "third").string() + "' --reuse-from '" + first.string() + "' --dry-run");
  INFO(other.output);
  CHECK(other.exit_code == 0);
  CHECK(other.output.find("taken") == std::string::npos);

  const auto missing = study(dir.path() / "both.json", "--out '" + (dir.path() / "fourth").string() + "' --reuse-from '" +
                                                           (dir.path() / "nowhere").string() + "'");
  CHECK(missing.exit_code == 2);
  CHECK(missing.output.find("--reuse-from: expected a study's folder, found") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.path() / "fourth"));
}
