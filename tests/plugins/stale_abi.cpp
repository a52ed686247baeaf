// A plugin built for another plugin ABI: the core must refuse it before calling anything.
#include <cstdint>

extern "C" __attribute__((visibility("default"))) const std::uint32_t grainflow_plugin_abi_version = 999;
