// grainflow: the command-line interface (CLI11).
//   grainflow run CASE [--set path=value]... [--out DIR] [--until T] [--from CHECKPOINT] [--overwrite]
//   grainflow check CASE [--set path=value]...
//   grainflow study STUDY [--out DIR] [--jobs N] [--threads T] [--ranks N] [--executor local|slurm] [--dry-run] [--report]
//                   [--rerun-failed] [--reuse-from DIR]...
//   grainflow plugins
//   grainflow schema [--markdown]
//   grainflow --version
// Every command has --help; an option that a command does not take, a missing case file or a
// bad value is refused with exit code 2 and a message that names it.

#include "allocation_error.hpp"
#include "case.hpp"
#include "communicator.hpp"
#include "input_error.hpp"
#include "json_reader.hpp"
#include "json_schema.hpp"
#include "memory_estimate.hpp"
#include "output_file.hpp"
#include "run.hpp"
#include "study.hpp"
#include "study_runner.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace grainflow;

/// `check` builds at most this many of the bed's particles (x fastest: the rows on the floor),
/// about 15 MB in 3-D, so that checking a case of millions of particles stays cheap.
constexpr std::size_t kCheckSampleParticles = 4096;

/// The commands, with their synopsis (for the messages) and what they do (for --help).
struct Command {
  const char* name;
  const char* synopsis;
  const char* description;
};
const Command kCommands[] = {
    {"run", "CASE [--set path=value]... [--out DIR] [--until T] [--from CHECKPOINT] [--overwrite]",
     "run a case (or repeat a run from its run.json)"},
    {"check", "CASE [--set path=value]...", "validate a case and the plugins it chooses; write nothing"},
    {"study", "STUDY [--out DIR] [--jobs N] [--threads T] [--ranks N] [--executor local|slurm] [--dry-run] [--report] [--rerun-failed] [--reuse-from DIR]...",
     "run a study's variants and replicates (docs/studies.md), or rebuild its tables"},
    {"plugins", "", "list every plugin found, with its parameters, units and defaults"},
    {"schema", "[--markdown]", "print the case-file reference (every key, type, unit, default, range)"},
};

const char* const kSetSyntax = R"(--set takes a dotted path or a JSON pointer and a JSON value (or a bare string):
  --set sph.courant_number=0.2  --set geometry.domain.max_m.2=0.3  --set constitutive.model=infinitesimal)";
const char* const kExitCodes =
    "exit codes: 0 done, 1 the run failed (unstable, not settled), 2 bad input, 3 an output could not be written\n"
    "(a full disk), 4 the system would not give the memory the case needs, 130 interrupted";

/// The usage line of one command, or of all of them (`name` empty).
std::string usage(const std::string& name = "") {
  std::string text = "usage:";
  for (const Command& c : kCommands)
    if (name.empty() || name == c.name)
      text += fmt::format("\n  grainflow {}{}{}", c.name, *c.synopsis ? " " : "", c.synopsis);
  if (name.empty()) text += "\n  grainflow --version";
  return text;
}

std::string version_text() {
  return fmt::format("grainflow {} (git {}), plugin ABI {}\nbuild: {}", GRAINFLOW_VERSION, git_revision(),
                     GRAINFLOW_PLUGIN_ABI_VERSION, GRAINFLOW_BUILD_FINGERPRINT);
}

struct Arguments {
  std::string command;
  std::string case_file;
  std::vector<std::string> overrides;
  std::string out;
  std::optional<double> until;
  std::string from;
  bool overwrite = false;
  bool markdown = false;
  std::string study_file;
  std::optional<int> jobs, threads, ranks;
  bool dry_run = false, report = false, rerun_failed = false;
  std::vector<std::string> reuse_from;
  std::string executor = "local";
};

/// --until's check, on the text as given: a finite time >= 0 in seconds.
std::string check_time(const std::string& text) {
  std::size_t used = 0;
  double t = -1;
  try {
    t = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(t) || t < 0)
    return fmt::format("expected a finite time >= 0 in seconds, found \"{}\"", text);
  return "";
}

CLI::App* add_command(CLI::App& app, const Command& command) {
  CLI::App* sub = app.add_subcommand(command.name, command.description);
  sub->allow_extras();  // what is left over is refused after parsing, with a message of our own
  sub->footer(kExitCodes);
  return sub;
}

/// CASE and --set, which run and check share.
void add_case_options(CLI::App& command, Arguments& a) {
  command.add_option("CASE", a.case_file, "the case file (JSON), or a run's run.json to repeat it")
      ->type_name("")
      ->required();  // refused in refuse_leftovers(), after any option that the command does not take
  command.add_option("--set", a.overrides, "change one value of the case (repeatable; also --set=path=value)")
      ->type_name("PATH=VALUE")
      ->allow_extra_args(false);  // one value per --set, so that CASE may follow
  command.footer(std::string(kSetSyntax) + "\n" + kExitCodes);
}

void add_study_options(CLI::App& study, Arguments& a) {
  study.add_option("STUDY", a.study_file, "the study file (JSON)")->type_name("")->required();
  study.add_option("--out", a.out, "the folder of the runs' folders (default: the study's output_directory)")
      ->type_name("DIR");
  study.add_option_function<int>("--jobs", [&a](const int& n) { a.jobs = n; }, "runs at once (default: cores / threads)")
      ->type_name("N")
      ->check(CLI::Range(1, 4096));
  study.add_option_function<int>("--threads", [&a](const int& n) { a.threads = n; }, "OpenMP threads of each run")
      ->type_name("T")
      ->check(CLI::Range(1, 4096));
  study.add_option_function<int>("--ranks", [&a](const int& n) { a.ranks = n; },
                                 "MPI ranks of each run (mpirun -np N; sbatch --ntasks=N with --executor slurm)")
      ->type_name("N")
      ->check(CLI::Range(1, 1048576));
  study.add_option("--executor", a.executor, "local (default) or slurm (sbatch array jobs; docs/studies.md)")
      ->type_name("local|slurm")
      ->check(CLI::IsMember({"local", "slurm"}));
  study.add_flag("--dry-run", a.dry_run, "list every run, its state and its command; run nothing");
  study.add_flag("--report", a.report, "rebuild study.csv and study.md from the runs' folders; run nothing");
  study.add_flag("--rerun-failed", a.rerun_failed, "run the failed runs again (their folders set aside first)");
  study.add_option("--reuse-from", a.reuse_from,
                   "another study's folder: its finished runs of the same case (and settled bed) are copied in "
                   "instead of run again (repeatable)")
      ->type_name("DIR")
      ->allow_extra_args(false);
}

void add_commands(CLI::App& app, Arguments& a) {
  CLI::App* run = add_command(app, kCommands[0]);
  add_case_options(*run, a);
  run->add_option("--out", a.out, "the output folder (default: the case's output.directory)")->type_name("DIR");
  run->add_option_function<double>("--until", [&a](const double& t) { a.until = t; },
                                   "end the run at this time [s] (sets run.end_time_s)")
      ->type_name("T")
      ->check(CLI::Validator(check_time, ""));
  run->add_option("--from", a.from, "start from a saved state (settled.chk, final.chk, ...) instead of settling")
      ->type_name("CHECKPOINT");
  run->add_flag("--overwrite", a.overwrite,
                "clear the outputs of another run from the output folder first (else such a folder is refused)");
  CLI::App* check = add_command(app, kCommands[1]);
  add_case_options(*check, a);
  add_study_options(*add_command(app, kCommands[2]), a);
  add_command(app, kCommands[3]);
  CLI::App* schema = add_command(app, kCommands[4]);
  schema->add_flag("--markdown", a.markdown, "print the reference as Markdown tables");
}

/// The command-line parser: the commands, --help and --version.
void describe(CLI::App& app, Arguments& a) {
  app.name("grainflow");
  app.description("grainflow: SPH granular flow coupled with air");
  app.set_version_flag("--version", version_text, "print the version, the plugin ABI and the build, and exit");
  app.require_subcommand(0, 1);
  app.allow_extras();
  app.footer(std::string(kSetSyntax) + "\n" + kExitCodes);
  add_commands(app, a);
}

/// Refuses what the parser left over: an unknown command or option, a second case file, a
/// missing one.
void refuse_leftovers(const CLI::App& app, const Arguments& a) {
  if (a.command.empty()) {
    const std::vector<std::string> left = app.remaining();
    throw InputError(fmt::format("expected a command (run, check, study, plugins or schema), found {}\n{}",
                                 left.empty() ? "none" : "\"" + left.front() + "\"", usage()));
  }
  const std::vector<std::string> left = app.remaining(true);
  if (!left.empty()) {
    const std::string& first = left.front();
    const bool option = first.size() > 1 && first[0] == '-';
    const Command& c = *std::find_if(std::begin(kCommands), std::end(kCommands),
                                     [&](const Command& k) { return a.command == k.name; });
    throw InputError(fmt::format("{}: {} \"{}\": {} takes {}\n(grainflow {} --help tells more)", c.name,
                                 option ? "unknown option" : "unexpected argument", first, c.name,
                                 *c.synopsis ? std::string("only ") + c.synopsis : "no options or arguments", c.name));
  }
  if ((a.command == "run" || a.command == "check") && a.case_file.empty())
    throw InputError(fmt::format("{}: expected a case file (CASE), found none\n{}", a.command, usage(a.command)));
  if (a.command == "study" && a.study_file.empty())
    throw InputError(fmt::format("study: expected a study file (STUDY), found none\n{}", usage("study")));
}

/// Reads the command line into `a`; throws CLI::Success for --help and --version, InputError
/// for a usage error.
void parse(CLI::App& app, Arguments& a, int argc, char** argv) {
  describe(app, a);
  std::vector<std::string> args(argv + 1, argv + argc);
  // run.json records the command line: what it cannot hold is refused here.
  for (std::size_t k = 0; k < args.size(); ++k)
    refuse_non_utf8(args[k], fmt::format("argument {} (\"{}\")", k + 1, bounded_excerpt(args[k])));
  if (!args.empty() && (args[0] == "help" || args[0] == "version")) args[0] = "--" + args[0];  // the old spellings
  std::reverse(args.begin(), args.end());  // CLI11 takes them last first
  std::optional<CLI::RequiredError> required;
  try {
    app.parse(args);
  } catch (const CLI::Success&) {
    throw;
  } catch (const CLI::RequiredError& e) {  // the case file: said in refuse_leftovers(), with what else is wrong
    required = e;
  } catch (const CLI::ParseError& e) {
    const auto chosen = app.get_subcommands();
    throw InputError(fmt::format("{}{}\n{}", chosen.empty() ? "" : chosen.front()->get_name() + ": ", e.what(),
                                 usage(chosen.empty() ? "" : chosen.front()->get_name())));
  }
  if (!app.get_subcommands().empty()) a.command = app.get_subcommands().front()->get_name();
  refuse_leftovers(app, a);
  if (required) throw InputError(required->what());
}

std::string range_of(const nlohmann::ordered_json& p) {
  std::string r;
  if (p.contains("enum")) {
    for (const auto& e : p["enum"]) r += (r.empty() ? "" : " | ") + e.get<std::string>();
    return r;
  }
  if (p.contains("minimum")) r += ">= " + p["minimum"].dump();
  if (p.contains("exclusiveMinimum")) r += "> " + p["exclusiveMinimum"].dump();
  if (p.contains("maximum")) r += std::string(r.empty() ? "" : ", ") + "<= " + p["maximum"].dump();
  if (p.contains("exclusiveMaximum")) r += std::string(r.empty() ? "" : ", ") + "< " + p["exclusiveMaximum"].dump();
  return r;
}

std::string type_of(const nlohmann::ordered_json& p) {
  std::string t = p.value("type", "");
  if (t == "array" && p.contains("items")) t += " of " + p["items"].value("type", "");
  if (t == "model") t = "model (" + p.value("kind", "") + ")";
  return t;
}

/// One table of parameters, in Markdown or as plain text.
void print_parameters(const nlohmann::ordered_json& schema, const std::string& prefix, bool markdown) {
  if (markdown) {
    std::cout << "| key | type | unit | default | range | description |\n|---|---|---|---|---|---|\n";
  }
  for_each_schema_leaf(schema, prefix, [&](const std::string& path, const nlohmann::ordered_json& p) {
    const std::string def = p.contains("default") ? p["default"].dump() : "-";
    const std::string unit = p.value("unit", "");
    // A plugin's parameter without a default says what its model does without it.
    const std::string description =
        p.value("description", "") + (p.contains("absent") ? " Absent: " + p.value("absent", "") + "." : "");
    if (markdown) {
      const auto cell = [](std::string text) {  // a '|' would end the table cell
        for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2)) text.insert(at, "\\");
        return text;
      };
      std::cout << fmt::format("| `{}` | {} | {} | `{}` | {} | {} |\n", path, cell(type_of(p)), unit, cell(def),
                               cell(range_of(p)), cell(description));
    } else {
      std::cout << fmt::format("    {:<34} {:<16} {:<8} default {:<12} {}{}\n", path, type_of(p), unit, def,
                               range_of(p).empty() ? "" : "[" + range_of(p) + "] ", description);
    }
  });
}

int list_plugins() {
  PluginRegistry registry;
  load_default_plugins(registry);
  for (const auto& folder : registry.folders()) std::cout << "plugin folder: " << folder.string() << "\n";
  for (PluginKind kind : kPluginKinds) {
    std::cout << "\n" << kind_name(kind) << ":\n";
    const auto names = registry.names(kind);
    if (names.empty()) std::cout << "  (none)\n";
    for (const auto& name : names) {
      const LoadedPlugin* p = registry.find(kind, name);
      std::cout << fmt::format("  {} {} ({})\n    {}\n", name, p->manifest->version, p->file.string(),
                               p->manifest->summary);
      print_parameters(p->parameter_schema, "", false);
    }
  }
  return 0;
}

int print_schema(bool markdown) {
  PluginRegistry registry;
  load_default_plugins(registry);
  if (markdown) std::cout << "### Case file\n\n";
  print_parameters(case_schema(), "", markdown);
  for (PluginKind kind : kPluginKinds) {
    for (const auto& name : registry.names(kind)) {
      const LoadedPlugin* p = registry.find(kind, name);
      const std::string prefix = kind == PluginKind::observer ? std::string("/observers/<k>/parameters")
                                                              : std::string("/") + kind_name(kind) + "/parameters";
      std::cout << fmt::format("\n{}{} plugin `{}`: {}\n\n", markdown ? "### " : "", kind_name(kind), name,
                               p->manifest->summary);
      print_parameters(p->parameter_schema, prefix, markdown);
    }
  }
  std::cout << fmt::format("\n{}Study file (grainflow study, docs/studies.md)\n\n", markdown ? "### " : "");
  print_parameters(study_schema(), "", markdown);
  return 0;
}

/// The program itself, for the runs of a study.
std::filesystem::path this_executable() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this program's path (/proc/self/exe): " + ec.message());
  return self;
}

/// `grainflow check`: the models and a sample of the bed, on which the first step is
/// evaluated (its particles all start at rest, like the whole bed's; run evaluates it on the
/// whole bed). Writes nothing.
int check_case(const ResolvedCase& resolved) {
  refuse_case_beyond_memory(resolved);  // before the particles are allocated
  std::optional<Simulation> built;
  allocating(estimate_memory(resolved).total_bytes(), resolved.source + ": the models and a sample of the bed",
             [&] {
               built.emplace(resolved, kCheckSampleParticles);
               built->refuse_unrunnable_start();
             });
  const Simulation& sample = *built;
  sample.warn_unoptimised_plugins();
  const ArtificialViscosityEstimate viscosity = sample.artificial_viscosity_estimate();
  std::cout << fmt::format("{}: {}{}\n", resolved.source, viscosity.dominates_dense_flow ? "warning: " : "",
                           viscosity.text);
  std::cout << fmt::format("{}: valid ({} particles, constitutive {}, boundary {}, {})\n", resolved.source,
                           sample.bed_particle_count(), resolved.constitutive.plugin->manifest->name,
                           resolved.boundary.plugin->manifest->name,
                           resolved.air ? fmt::format("drag {}, air {}", resolved.drag->plugin->manifest->name,
                                                      resolved.air->plugin->manifest->name)
                                        : std::string("vacuum"));
  return exit_ok;
}

/// `grainflow run`: the cheap refusals first (another run's folder, then the memory), then
/// the bed and the models, then the run.
int run_case(const ResolvedCase& resolved, const Arguments& args, int argc, char** argv) {
  RunOptions options;
  options.output_directory = args.out;
  options.until_s = args.until;
  options.from_checkpoint = args.from;
  options.overwrite = args.overwrite;
  options.command_line.assign(argv, argv + argc);
  refuse_another_runs_folder(resolved, options);  // before the bed is built: a refusal costs nothing
  refuse_case_beyond_memory(resolved);            // before the particles are allocated
  const MemoryEstimate memory = estimate_memory(resolved);
  std::optional<Simulation> simulation;
  allocating(memory.total_bytes(),
             fmt::format("{}: the models and the bed of {:.3g} particles", resolved.source, memory.particles),
             [&] { simulation.emplace(resolved, std::numeric_limits<std::size_t>::max(), Communicator::world()); });
  install_interrupt_handler();
  return allocating(memory.total_bytes(), resolved.source + ": the run", [&] { return run(*simulation, options); });
}

int study(const Arguments& args) {
  const Study study = load_study(args.study_file,
                                 args.out.empty() ? std::nullopt : std::optional<std::filesystem::path>(args.out),
                                 args.ranks);
  StudyOptions options;
  options.jobs = args.jobs;
  options.threads = args.threads;
  options.dry_run = args.dry_run;
  options.report_only = args.report;
  options.rerun_failed = args.rerun_failed;
  for (const std::string& folder : args.reuse_from) options.reuse_from.emplace_back(folder);
  options.executor = args.executor == "slurm" ? StudyOptions::Executor::slurm : StudyOptions::Executor::local;
  options.executable = this_executable();
  return run_study(study, options);
}

/// On many ranks (mpirun -np N, srun) only `run` divides its work among them (issue 35);
/// another command stops before it reads or writes anything, since N copies of it would
/// write the same files. Rank 0 alone writes files and logs.
void refuse_many_ranks(const std::string& command) {
  const Communicator world = Communicator::world();
  if (world.distributed() && command != "run")
    throw InputError(fmt::format("{}: started on {} ranks; only `grainflow run` divides a case among ranks (issue 35): "
                                 "start it without mpirun or srun, or with one rank",
                                 command.empty() ? "grainflow" : command, world.size()));
}

/// Says what stopped the program and returns its exit code; on many ranks it ends every
/// rank at once (one rank's error would leave the others waiting for it).
int stop_on_error(const char* kind, const char* what, int code) {
  std::cerr << "grainflow: " << kind << ": " << what << "\n";
  const Communicator world = Communicator::world();
  if (world.distributed()) {
    std::cerr.flush();
    world.abort(code);
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  if (Communicator::world().rank() != 0) {
    set_writes_files(false);
    spdlog::set_level(spdlog::level::off);
  }
  CLI::App app;
  Arguments args;
  try {
    parse(app, args, argc, argv);
    refuse_many_ranks(args.command);
    if (args.command == "plugins") return list_plugins();
    if (args.command == "schema") return print_schema(args.markdown);
    if (args.command == "study") return study(args);

    const CaseDocument document = read_case(args.case_file, args.overrides);
    PluginRegistry registry;
    load_default_plugins(registry);
    const ResolvedCase resolved = resolve_case(document, registry);
    return args.command == "check" ? check_case(resolved) : run_case(resolved, args, argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const InputError& e) {
    return stop_on_error("error", e.what(), exit_input);
  } catch (const OutputError& e) {  // a study's tables, a file before the run's log is open
    return stop_on_error("error", e.what(), exit_output);
  } catch (const AllocationError& e) {
    return stop_on_error("error", e.what(), exit_memory);
  } catch (const std::exception& e) {
    return stop_on_error("internal error", e.what(), exit_failed);
  }
}
