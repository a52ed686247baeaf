// A plugin of the right ABI version built with another toolchain: the core must refuse it
// on the build fingerprint (a data symbol) before calling any of its functions: its entry
// point aborts the process if called.
#include <grainflow/constitutive.hpp>
#include <grainflow/plugin.hpp>

#include <cstdlib>

namespace {

const grainflow::PluginManifest manifest{
    GRAINFLOW_PLUGIN_ABI_VERSION,
    static_cast<std::uint32_t>(sizeof(grainflow::PluginManifest)),
    "grainflow 0.0.1; gcc 4.8.0; libstdc++ 4 (20130322) cxx11-abi 0; eigen 3.2.0 align 16; nlohmann_json 2.0; scalar double",
    grainflow::PluginKind::constitutive,
    "stale_law",
    "0.0.1",
    "built elsewhere",
    "{\"type\": \"object\"}",
    nullptr,
    nullptr};

}  // namespace

extern "C" GRAINFLOW_EXPORT const std::uint32_t grainflow_plugin_abi_version = GRAINFLOW_PLUGIN_ABI_VERSION;
extern "C" GRAINFLOW_EXPORT const char grainflow_plugin_build_fingerprint[] =
    "grainflow 0.0.1; gcc 4.8.0; libstdc++ 4 (20130322) cxx11-abi 0; eigen 3.2.0 align 16; nlohmann_json 2.0; scalar double";
extern "C" GRAINFLOW_EXPORT const grainflow::PluginManifest* GRAINFLOW_ENTRY_POINT() {
  std::abort();  // never reached: the fingerprint is refused first
  return &manifest;
}
