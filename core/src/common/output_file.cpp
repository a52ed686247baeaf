#include "output_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

namespace grainflow {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const fs::path& file, const char* doing, int error) {
  throw OutputError(fmt::format("cannot write {}: {} failed: {}", file.string(), doing, std::strerror(error)));
}

/// write() until every byte is out (a write may take fewer); false with errno set on error.
bool write_all(int descriptor, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t written = ::write(descriptor, bytes.data(), bytes.size());
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) return false;
    bytes.remove_prefix(std::size_t(written));
  }
  return true;
}

bool g_writes_files = true;

void write_whole(const fs::path& file, std::string_view contents, bool durable);

}  // namespace

bool writes_files() { return g_writes_files; }
void set_writes_files(bool writes) { g_writes_files = writes; }

void write_file_atomically(const fs::path& file, std::string_view contents, bool durable) {
  if (g_writes_files) write_whole(file, contents, durable);
}

void write_own_file_atomically(const fs::path& file, std::string_view contents, bool durable) {
  write_whole(file, contents, durable);
}

namespace {

void write_whole(const fs::path& file, std::string_view contents, bool durable) {
  const fs::path partial = file.string() + ".partial";
  const int descriptor = ::open(partial.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (descriptor < 0) fail(partial, "open", errno);
  const auto give_up = [&](const char* doing) {
    const int error = errno;
    ::close(descriptor);
    ::unlink(partial.c_str());
    fail(file, doing, error);
  };
  if (!write_all(descriptor, contents)) give_up("write");
  if (durable && ::fsync(descriptor) != 0) give_up("fsync");
  if (::close(descriptor) != 0) {
    const int error = errno;
    ::unlink(partial.c_str());
    fail(file, "close", error);
  }
  if (::rename(partial.c_str(), file.c_str()) != 0) {
    const int error = errno;
    ::unlink(partial.c_str());
    fail(file, "rename", error);
  }
  if (!durable) return;
  const fs::path folder = file.has_parent_path() ? file.parent_path() : fs::path(".");
  const int folder_descriptor = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (folder_descriptor < 0) fail(folder, "open", errno);
  const int synced = ::fsync(folder_descriptor);
  const int error = errno;
  ::close(folder_descriptor);
  if (synced != 0) fail(folder, "fsync", error);
}

}  // namespace

AppendFile::AppendFile(fs::path file, std::string_view initial) : file_(std::move(file)) {
  if (!g_writes_files) return;
  write_file_atomically(file_, initial);
  descriptor_ = ::open(file_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (descriptor_ < 0) fail(file_, "open", errno);
  size_ = initial.size();
}

AppendFile::~AppendFile() {
  if (descriptor_ >= 0) ::close(descriptor_);
}

void AppendFile::append(std::string_view text) {
  if (descriptor_ < 0) return;  // a rank that writes no files
  if (!write_all(descriptor_, text)) {
    const int error = errno;
    if (::ftruncate(descriptor_, off_t(size_)) != 0) {}  // no half line left behind, where it can be helped
    fail(file_, "write", error);
  }
  size_ += text.size();
}

}  // namespace grainflow
