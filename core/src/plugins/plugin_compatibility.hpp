#pragma once
// Whether a plugin library was built so that its objects can cross into this grainflow: its
// library-ABI macros and the layout of the SDK's types (grainflow/abi.hpp), compared with the
// core's before any function of the plugin runs.

#include <grainflow/abi.hpp>

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace grainflow {

/// What every refusal of an incompatible library ends with: the rule and what to do.
std::string every_library_is_checked();

/// Throws InputError naming the file, the macros or the struct and members that differ, and
/// (where Eigen's alignment differs) the vector instruction sets behind it.
void refuse_incompatible_build(const PluginBuild& plugin, const std::filesystem::path& file);

/// The vector instruction sets a target table (abi.hpp's target_flags()) was compiled for
/// that `processor_has` says the processor lacks, by their macros ("__AVX512F__").
std::vector<std::string> missing_instruction_sets(std::span<const BuildSetting> target,
                                                  const std::function<bool(std::string_view macro)>& processor_has);

/// Whether the processor this runs on executes the instruction set of a target macro, as it
/// reports itself (x86: __builtin_cpu_supports); true for macros it cannot ask about.
bool this_processor_has(std::string_view macro);

/// Whether the plugin was compiled with optimisation (__OPTIMIZE__).
bool built_optimised(const PluginBuild& plugin);

}  // namespace grainflow
