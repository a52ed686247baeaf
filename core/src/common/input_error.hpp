#pragma once
// A problem with the user's input (case file, command line, plugin folder). The CLI turns
// it into exit code 2 before anything is written.

#include <stdexcept>
#include <string>

namespace grainflow {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace grainflow
