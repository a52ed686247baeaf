#pragma once
// Reading a file the user named (a case, a study, a checkpoint, a plugin library) whole,
// with the system's reason when it cannot be read.

#include <filesystem>
#include <string>

namespace grainflow {

/// The bytes of `file`. Throws InputError "<file>: cannot be read (<reason>)", the reason
/// being the system's (No such file or directory, Permission denied, ...) or "a folder, not
/// a file".
std::string read_input_file(const std::filesystem::path& file);

}  // namespace grainflow
