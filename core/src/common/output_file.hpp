#pragma once
// Writing a run's files so that a reader, or a run killed at any moment, never finds half a
// file under its final name, and so that a write error (a full disk, a file-size limit)
// stops the run naming the file and the system's reason instead of losing data in silence.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace grainflow {

/// A file could not be written (`grainflow run` exits with code 3).
class OutputError : public std::runtime_error {
 public:
  explicit OutputError(const std::string& message) : std::runtime_error(message) {}
};

/// Whether this process writes the run's files: on many ranks only rank 0 does (main sets
/// it), as LAMMPS's rank 0 alone writes its log and dumps; the others' writes below are
/// no-ops, so that one run on N ranks writes one folder. True unless set otherwise.
bool writes_files();
void set_writes_files(bool writes);

/// Writes `contents` to `file` whole or not at all: to "<file>.partial" beside it, renamed
/// over `file` once complete. `durable` also fsyncs the file and then its folder (a
/// checkpoint: once written, it survives a crash of the machine). Throws OutputError, with
/// the partial file removed and `file` as it was.
void write_file_atomically(const std::filesystem::path& file, std::string_view contents, bool durable = false);
/// The same for a file that this rank alone writes, whatever writes_files() says: its piece
/// of a snapshot or a checkpoint on many ranks.
void write_own_file_atomically(const std::filesystem::path& file, std::string_view contents, bool durable = false);

/// A file that grows by whole lines (series.csv, settle.csv): each append() is one write(),
/// so a reader or a killed run sees whole rows, and the rows are in the file (not in a
/// buffer) as soon as append() returns.
class AppendFile {
 public:
  /// Starts `file` with `initial` (written atomically), then opens it for appending.
  AppendFile(std::filesystem::path file, std::string_view initial);
  ~AppendFile();
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  /// Throws OutputError, with the file cut back to the lines before.
  void append(std::string_view text);

 private:
  std::filesystem::path file_;
  int descriptor_ = -1;
  std::size_t size_ = 0;  ///< bytes in the file: what an append that fails is cut back to
};

}  // namespace grainflow
