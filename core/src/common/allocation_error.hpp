#pragma once
// Memory the system would not give, as a clear error that says how much and what for
// (`grainflow` exits with code 4 before it writes anything where it can), in place of
// std::bad_alloc or a vector's length_error.

#include <fmt/format.h>

#include <new>
#include <stdexcept>
#include <string>

namespace grainflow {

class AllocationError : public std::runtime_error {
 public:
  explicit AllocationError(const std::string& message) : std::runtime_error(message) {}
};

/// An amount of memory for messages: "512 MiB", "3.2 GiB".
inline std::string memory_text(double bytes) {
  constexpr double kMiB = 1024.0 * 1024.0, kGiB = 1024.0 * kMiB;
  return bytes < kGiB ? fmt::format("{:.3g} MiB", bytes / kMiB) : fmt::format("{:.3g} GiB", bytes / kGiB);
}

/// Calls `allocate()`; an allocation that fails in it becomes AllocationError "cannot
/// allocate about <bytes> for <what> (<why>)".
template <class Allocate>
decltype(auto) allocating(double bytes, const std::string& what, Allocate&& allocate) {
  const auto refuse = [&](const std::string& why) {
    return AllocationError(fmt::format("cannot allocate about {} for {} ({})", memory_text(bytes), what, why));
  };
  try {
    return allocate();
  } catch (const std::bad_alloc&) {
    throw refuse("the system refused the memory");
  } catch (const std::length_error& e) {  // a vector asked for more elements than it can hold
    throw refuse(e.what());
  }
}

}  // namespace grainflow
