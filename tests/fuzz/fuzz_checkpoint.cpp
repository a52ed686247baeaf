// libFuzzer target: the checkpoint reader. Any bytes read as a checkpoint of a store of four
// particles must be read or refused with an InputError; never a crash, another exception or
// a sanitizer report (issue 18). Built by tools/fuzz.sh. The input's last 8 bytes are
// replaced by the checksum of the rest: a mutation would otherwise fail the checksum and
// stop there (40 minutes without it stayed at 1005 edges, none past the checksum), so the header
// and the data would go unfuzzed; the checksum's own refusal is tested in tests/.
#include "checkpoint.hpp"
#include "input_error.hpp"

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  grainflow::ParticleStore store;
  store.add_field({"position_m", 3, "m", 0, "position"});
  store.add_field({"velocity_m_per_s", 3, "m/s", 0, "velocity"});
  store.resize(4);
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (bytes.size() >= 8) {
    const std::uint64_t sum = grainflow::checkpoint_checksum(std::string_view(bytes).substr(0, bytes.size() - 8));
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
  }
  std::vector<std::string> missing, ignored;
  try {
    (void)grainflow::parse_checkpoint(bytes, "fuzz.chk", store, missing, ignored);
  } catch (const grainflow::InputError&) {
  }
  return 0;
}
