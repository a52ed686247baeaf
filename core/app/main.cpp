// grainflow: the command-line interface.
//   grainflow run CASE [--set path=value]... [--out DIR] [--until T] [--from CHECKPOINT]
//   grainflow check CASE [--set path=value]...
//   grainflow plugins
//   grainflow schema [--markdown]
//   grainflow --version

#include "case.hpp"
#include "input_error.hpp"
#include "json_schema.hpp"
#include "simulation.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <string>
#include <vector>

namespace {

using namespace grainflow;

const char* const kUsage = R"(usage:
  grainflow run CASE [--set path=value]... [--out DIR] [--until T] [--from CHECKPOINT]
      run a case (or repeat a run from its run.json); outputs go to DIR
      (default: the case's output.directory); --until sets run.end_time_s [s];
      --from starts from a saved state (settled.chk, final.chk, ...) instead of settling
  grainflow check CASE [--set path=value]...
      validate a case and the plugins it chooses; write nothing
  grainflow plugins
      list every plugin found, with its parameters, units and defaults
  grainflow schema [--markdown]
      print the case-file reference (every key, type, unit, default, range)
  grainflow --version

--set takes a dotted path or a JSON pointer and a JSON value (or a bare string):
  --set sph.courant_number=0.2  --set domain.max_m.2=0.3  --set constitutive.model=infinitesimal
exit codes: 0 done, 1 the run failed (unstable, not settled), 2 bad input, 130 interrupted
)";

struct Arguments {
  std::string command;
  std::string case_file;
  std::vector<std::string> overrides;
  std::string out;
  std::optional<double> until;
  std::string from;
  bool markdown = false;
};

Arguments parse(int argc, char** argv) {
  Arguments a;
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) throw InputError(std::string("no command given\n") + kUsage);
  a.command = args[0];
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& s = args[i];
    const auto value = [&](const char* option) -> std::string {
      if (i + 1 >= args.size()) throw InputError(fmt::format("{} expects a value", option));
      return args[++i];
    };
    if (s == "--set") a.overrides.push_back(value("--set"));
    else if (s.rfind("--set=", 0) == 0) a.overrides.push_back(s.substr(6));
    else if (s == "--out") a.out = value("--out");
    else if (s == "--from") a.from = value("--from");
    else if (s == "--until") {
      const std::string v = value("--until");
      try {
        std::size_t used = 0;
        a.until = std::stod(v, &used);
        if (used != v.size() || !(*a.until >= 0)) throw std::invalid_argument(v);
      } catch (const std::exception&) {
        throw InputError(fmt::format("--until: expected a time >= 0 in seconds, found \"{}\"", v));
      }
    } else if (s == "--markdown") a.markdown = true;
    else if (!s.empty() && s[0] == '-') throw InputError(fmt::format("unknown option {}\n{}", s, kUsage));
    else if (a.case_file.empty()) a.case_file = s;
    else throw InputError(fmt::format("unexpected argument \"{}\"\n{}", s, kUsage));
  }
  if ((a.command == "run" || a.command == "check") && a.case_file.empty())
    throw InputError(fmt::format("{} expects a case file\n{}", a.command, kUsage));
  return a;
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
    if (markdown) {
      const auto cell = [](std::string text) {  // a '|' would end the table cell
        for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2)) text.insert(at, "\\");
        return text;
      };
      std::cout << fmt::format("| `{}` | {} | {} | `{}` | {} | {} |\n", path, cell(type_of(p)), unit, cell(def),
                               cell(range_of(p)), cell(p.value("description", "")));
    } else {
      std::cout << fmt::format("    {:<34} {:<16} {:<8} default {:<12} {}{}\n", path, type_of(p), unit, def,
                               range_of(p).empty() ? "" : "[" + range_of(p) + "] ", p.value("description", ""));
    }
  });
}

int list_plugins() {
  PluginRegistry registry;
  load_default_plugins(registry);
  for (const auto& folder : registry.folders()) std::cout << "plugin folder: " << folder.string() << "\n";
  for (PluginKind kind : {PluginKind::constitutive, PluginKind::boundary, PluginKind::drag, PluginKind::air}) {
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
  for (PluginKind kind : {PluginKind::constitutive, PluginKind::boundary, PluginKind::drag, PluginKind::air}) {
    for (const auto& name : registry.names(kind)) {
      const LoadedPlugin* p = registry.find(kind, name);
      const std::string prefix = std::string("/") + kind_name(kind) + "/parameters";
      std::cout << fmt::format("\n{}{} plugin `{}`: {}\n\n", markdown ? "### " : "", kind_name(kind), name,
                               p->manifest->summary);
      print_parameters(p->parameter_schema, prefix, markdown);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 2 && (std::string(argv[1]) == "--version" || std::string(argv[1]) == "version")) {
      std::cout << fmt::format("grainflow {} (git {}), plugin ABI {}\nbuild: {}\n", GRAINFLOW_VERSION,
                               git_revision(), GRAINFLOW_PLUGIN_ABI_VERSION, GRAINFLOW_BUILD_FINGERPRINT);
      return exit_ok;
    }
    if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
                      std::string(argv[1]) == "help")) {
      std::cout << kUsage;
      return exit_ok;
    }
    const Arguments args = parse(argc, argv);
    if (args.command == "plugins") return list_plugins();
    if (args.command == "schema") return print_schema(args.markdown);
    if (args.command != "run" && args.command != "check")
      throw InputError(fmt::format("unknown command \"{}\"\n{}", args.command, kUsage));

    const CaseDocument document = read_case(args.case_file, args.overrides);
    PluginRegistry registry;
    load_default_plugins(registry);
    const ResolvedCase resolved = resolve_case(document, registry);
    Simulation simulation(resolved);
    if (args.command == "check") {
      std::cout << fmt::format("{}: valid ({} particles, constitutive {}, boundary {}, {})\n", resolved.source,
                               simulation.solver().store().size(), resolved.constitutive.plugin->manifest->name,
                               resolved.boundary.plugin->manifest->name,
                               resolved.air ? fmt::format("drag {}, air {}", resolved.drag->plugin->manifest->name,
                                                          resolved.air->plugin->manifest->name)
                                            : std::string("vacuum"));
      return exit_ok;
    }
    install_interrupt_handler();
    RunOptions options;
    options.output_directory = args.out;
    options.until_s = args.until;
    options.from_checkpoint = args.from;
    options.command_line.assign(argv, argv + argc);
    return simulation.run(options);
  } catch (const InputError& e) {
    std::cerr << "grainflow: error: " << e.what() << "\n";
    return exit_input;
  } catch (const std::exception& e) {
    std::cerr << "grainflow: internal error: " << e.what() << "\n";
    return exit_failed;
  }
}
