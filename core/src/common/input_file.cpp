#include "input_file.hpp"

#include "input_error.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace grainflow {

namespace fs = std::filesystem;

std::string read_input_file(const fs::path& file) {
  const auto refuse = [&](const std::string& reason) {
    throw InputError(fmt::format("{}: cannot be read ({})", file.string(), reason));
  };
  std::error_code ec;
  if (fs::is_directory(file, ec)) refuse("a folder, not a file");
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) refuse(errno != 0 ? std::strerror(errno) : "it cannot be opened");
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  if (in.bad()) refuse(errno != 0 ? std::strerror(errno) : "a read error");
  return bytes;
}

}  // namespace grainflow
