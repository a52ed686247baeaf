#pragma once
// Whether a plugin library was built so that its objects can cross into this grainflow: its
// library-ABI macros and the layout of the SDK's types (grainflow/abi.hpp), compared with the
// core's before any function of the plugin runs.

#include <grainflow/abi.hpp>

#include <filesystem>
#include <string>

namespace grainflow {

/// What every refusal of an incompatible library ends with: the rule and what to do.
std::string every_library_is_checked();

/// Throws InputError naming the file, the macros or the struct and members that differ, and
/// (where Eigen's alignment differs) the vector instruction sets behind it.
void refuse_incompatible_build(const PluginBuild& plugin, const std::filesystem::path& file);

/// Whether the plugin was compiled with optimisation (__OPTIMIZE__).
bool built_optimised(const PluginBuild& plugin);

}  // namespace grainflow
