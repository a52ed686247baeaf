// libFuzzer target: the checkpoint reader. Any bytes read as a checkpoint of a store of four
// particles must be read or refused with an InputError; never a crash, another exception or
// a sanitizer report (issue 18). Built by tools/fuzz.sh.
#include "checkpoint.hpp"
#include "input_error.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  grainflow::ParticleStore store;
  store.add_field({"position_m", 3, "m", 0, "position"});
  store.add_field({"velocity_m_per_s", 3, "m/s", 0, "velocity"});
  store.resize(4);
  std::vector<std::string> missing, ignored;
  try {
    (void)grainflow::parse_checkpoint(std::string(reinterpret_cast<const char*>(data), size), "fuzz.chk", store,
                                      missing, ignored);
  } catch (const grainflow::InputError&) {
  }
  return 0;
}
