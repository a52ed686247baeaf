#include "plugin_compatibility.hpp"

#include "input_error.hpp"

#include <grainflow/version.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <map>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

namespace grainflow {

namespace {

// The core's own tables, evaluated by the core's compiler from the core's SDK headers.
constexpr auto kSettings = build_settings();
constexpr auto kLayout = sdk_layout();
constexpr auto kTarget = target_flags();

/// How many differing structs a message names before it says "and N more".
constexpr std::size_t kNamedTypes = 3;

bool defined(const BuildSetting& s) { return std::string_view(s.text) != s.name; }

/// "not defined", "defined" (as empty) or the macro's expansion.
std::string setting_value(const BuildSetting& s) {
  if (!defined(s)) return "not defined";
  return *s.text ? s.text : "defined";
}

/// Why a setting matters, for the message.
std::string_view setting_effect(std::string_view name) {
  static const std::map<std::string_view, std::string_view> effects = {
      {"_GLIBCXX_DEBUG", "libstdc++'s debug mode gives std::vector and the other containers another layout: "
                         "build the plugin without it; -D_GLIBCXX_ASSERTIONS keeps the library's checks and its "
                         "layout"},
      {"_GLIBCXX_USE_CXX11_ABI", "it selects libstdc++'s std::string and std::list"},
      {"EIGEN_DONT_VECTORIZE", "it sets Eigen's alignment to 0"},
      {"EIGEN_DEFAULT_TO_ROW_MAJOR", "it stores Eigen's matrices by rows, transposing every tensor that crosses"},
      {"JSON_DIAGNOSTICS", "it gives nlohmann::json another layout"},
  };
  const auto found = effects.find(name);
  return found == effects.end() ? std::string_view() : found->second;
}

/// The vector instruction sets defined on one side only: "this grainflow was compiled for
/// __AVX2__, __AVX512F__ and the plugin not; ...".
std::string cpu_flag_difference(std::span<const BuildSetting> plugin) {
  std::vector<std::string> core_only, plugin_only;
  for (const BuildSetting& mine : kTarget) {
    if (std::string_view(mine.name) == "__OPTIMIZE__") continue;
    bool theirs = false;
    for (const BuildSetting& s : plugin)
      if (std::string_view(s.name) == mine.name) theirs = defined(s);
    if (defined(mine) && !theirs) core_only.push_back(mine.name);
    if (!defined(mine) && theirs) plugin_only.push_back(mine.name);
  }
  std::string text;
  if (!core_only.empty())
    text += fmt::format("this grainflow was compiled for {} and the plugin not", fmt::join(core_only, ", "));
  if (!plugin_only.empty())
    text += fmt::format("{}the plugin was compiled for {} and this grainflow not", text.empty() ? "" : "; ",
                        fmt::join(plugin_only, ", "));
  return text.empty() ? "the same vector instruction sets on both sides" : text;
}

void refuse_other_settings(const PluginBuild& plugin, const std::filesystem::path& file) {
  const std::span<const BuildSetting> theirs(plugin.settings, plugin.setting_count);
  std::vector<std::string> differences;
  bool alignment = false;
  for (const BuildSetting& mine : kSettings) {
    std::string their_value = "not recorded";
    for (const BuildSetting& s : theirs)
      if (std::string_view(s.name) == mine.name) their_value = setting_value(s);
    if (their_value == setting_value(mine)) continue;
    const std::string_view effect = setting_effect(mine.name);
    differences.push_back(fmt::format("{} is {} in the plugin, {} in this grainflow{}{}{}", mine.name, their_value,
                                      setting_value(mine), effect.empty() ? "" : " (", effect,
                                      effect.empty() ? "" : ")"));
    alignment = alignment || std::string_view(mine.name).starts_with("EIGEN_MAX_");
  }
  if (differences.empty()) return;
  std::string why;
  if (alignment)
    why = fmt::format(
        ". Eigen sets its alignment from the vector instruction sets the compiler may use: {}. Build the plugin for "
        "the processor grainflow was built for (grainflow_add_plugin does, on a machine like grainflow's, unless "
        "GRAINFLOW_PLUGIN_NATIVE_ARCH is OFF), or build grainflow and its plugins with -DGRAINFLOW_NATIVE_ARCH=OFF",
        cpu_flag_difference({plugin.target, plugin.target_count}));
  throw InputError(fmt::format("plugin library {}: built with other library settings than this grainflow: {}{}; {}",
                               file.string(), fmt::join(differences, "; "), why, every_library_is_checked()));
}

using LayoutKey = std::pair<std::string_view, std::string_view>;  // type, member ("" for the type itself)

std::string entry_text(const LayoutEntry& e) {
  if (!*e.member) return fmt::format("size {}, alignment {}", e.size_bytes, e.alignment_bytes);
  return fmt::format("size {} at offset {}", e.size_bytes, e.offset_bytes);
}

/// Each type whose entries differ, with its differences: "MaterialResponse: size 96, alignment 8
/// in the plugin, size 88, alignment 8 here; member reset_reference: size 1 at offset 88 in the
/// plugin, size 1 at offset 80 here".
std::vector<std::string> layout_differences(std::span<const LayoutEntry> theirs) {
  std::map<LayoutKey, const LayoutEntry*> plugin;
  for (const LayoutEntry& e : theirs) plugin[{e.type, e.member}] = &e;
  std::map<std::string_view, std::vector<std::string>> by_type;
  std::vector<std::string_view> order;  // the core's order: library types first, then the SDK's
  const auto note = [&](std::string_view type, std::string text) {
    if (!by_type.count(type)) order.push_back(type);
    by_type[type].push_back(std::move(text));
  };
  for (const LayoutEntry& mine : kLayout) {
    const std::string label = *mine.member ? fmt::format("member {}: ", mine.member) : std::string();
    const auto found = plugin.find({mine.type, mine.member});
    if (found == plugin.end()) {
      note(mine.type, label + "not in the plugin's headers");
      continue;
    }
    const LayoutEntry& their = *found->second;
    if (their.size_bytes != mine.size_bytes || their.alignment_bytes != mine.alignment_bytes ||
        their.offset_bytes != mine.offset_bytes)
      note(mine.type, fmt::format("{}{} in the plugin, {} here", label, entry_text(their), entry_text(mine)));
    plugin.erase(found);
  }
  for (const auto& left : plugin) {  // what the core's headers do not have
    const auto [type, member] = left.first;
    note(type, member.empty() ? std::string("only in the plugin's headers")
                              : fmt::format("member {}: only in the plugin's headers", member));
  }
  std::vector<std::string> result;
  for (std::string_view type : order) result.push_back(fmt::format("{}: {}", type, fmt::join(by_type[type], "; ")));
  return result;
}

void refuse_other_layout(const PluginBuild& plugin, const std::filesystem::path& file) {
  std::vector<std::string> differences = layout_differences({plugin.layout, plugin.layout_count});
  if (differences.empty()) return;
  const std::size_t more = differences.size() > kNamedTypes ? differences.size() - kNamedTypes : 0;
  differences.resize(differences.size() - more);
  throw InputError(fmt::format(
      "plugin library {}: its SDK headers lay out {} otherwise than this grainflow's: {}{}. It was built against "
      "other SDK headers of the same plugin ABI version {} (an edited or older copy of include/grainflow/): "
      "rebuild it against this grainflow's SDK; {}",
      file.string(), differences.size() == 1 ? "a type" : "types", fmt::join(differences, " | "),
      more ? fmt::format(" | and {} more", more) : std::string(), GRAINFLOW_PLUGIN_ABI_VERSION,
      every_library_is_checked()));
}

/// A plugin compiled for instructions this processor lacks would stop the run with SIGILL in
/// its first vector loop, after the checks passed: refused before any of its code runs.
void refuse_unsupported_instructions(const PluginBuild& plugin, const std::filesystem::path& file) {
  const std::vector<std::string> missing =
      missing_instruction_sets({plugin.target, plugin.target_count}, this_processor_has);
  if (missing.empty()) return;
  throw InputError(fmt::format(
      "plugin library {}: compiled for {}, which this processor does not execute: its code would stop the run with "
      "an illegal instruction. Build it on a machine like this one (grainflow_add_plugin builds for the processor "
      "it runs on), or for any x86-64 with -DGRAINFLOW_PLUGIN_NATIVE_ARCH=OFF and grainflow with "
      "-DGRAINFLOW_NATIVE_ARCH=OFF; {}",
      file.string(), fmt::join(missing, ", "), every_library_is_checked()));
}

}  // namespace

std::vector<std::string> missing_instruction_sets(std::span<const BuildSetting> target,
                                                  const std::function<bool(std::string_view macro)>& processor_has) {
  std::vector<std::string> missing;
  for (const BuildSetting& s : target)
    if (std::string_view(s.name) != "__OPTIMIZE__" && defined(s) && !processor_has(s.name)) missing.push_back(s.name);
  return missing;
}

bool this_processor_has(std::string_view macro) {
#if defined(__x86_64__) || defined(__i386__)
  // __builtin_cpu_supports takes only string literals: one line per macro of target_flags().
  static const std::map<std::string_view, bool> supported = [] {
    __builtin_cpu_init();
    return std::map<std::string_view, bool>{
        {"__SSE2__", __builtin_cpu_supports("sse2")},         {"__SSE3__", __builtin_cpu_supports("sse3")},
        {"__SSSE3__", __builtin_cpu_supports("ssse3")},       {"__SSE4_1__", __builtin_cpu_supports("sse4.1")},
        {"__SSE4_2__", __builtin_cpu_supports("sse4.2")},     {"__AVX__", __builtin_cpu_supports("avx")},
        {"__AVX2__", __builtin_cpu_supports("avx2")},         {"__FMA__", __builtin_cpu_supports("fma")},
        {"__AVX512F__", __builtin_cpu_supports("avx512f")},   {"__AVX512DQ__", __builtin_cpu_supports("avx512dq")},
        {"__AVX512BW__", __builtin_cpu_supports("avx512bw")}, {"__AVX512VL__", __builtin_cpu_supports("avx512vl")},
    };
  }();
  const auto found = supported.find(macro);
  return found == supported.end() || found->second;
#else
  (void)macro;
  return true;
#endif
}

std::string every_library_is_checked() {
  return "every library in the plugin folders is checked, whether the case uses it or not (docs/plugin-guide.md, "
         "\"How the core loads plugins\"): move it out of the folder if no case needs it";
}

void refuse_incompatible_build(const PluginBuild& plugin, const std::filesystem::path& file) {
  refuse_unsupported_instructions(plugin, file);  // first: the other settings follow from the target
  refuse_other_settings(plugin, file);  // then: a library setting changes many layouts at once
  refuse_other_layout(plugin, file);
}

bool built_optimised(const PluginBuild& plugin) {
  for (const BuildSetting& s : std::span<const BuildSetting>(plugin.target, plugin.target_count))
    if (std::string_view(s.name) == "__OPTIMIZE__") return defined(s);
  return false;
}

}  // namespace grainflow
