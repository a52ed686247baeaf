#pragma once
// Files a run writes: CSV series with units in the header, VTU particle snapshots and a
// PVD collection of them for ParaView (python/grainflow reads both from Python).

#include "output_file.hpp"
#include "particle_store.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace grainflow {

/// A CSV file whose header names each column with its unit ("t_s", "max_speed_m_per_s").
class CsvSeries {
 public:
  /// Starts the file. With keep_rows_until_s (a run continued from a checkpoint into the
  /// folder of the run it came from) the rows the file already holds up to that time are
  /// kept, if its header is this one; the continued run's rows follow them.
  CsvSeries(const std::filesystem::path& file, std::vector<std::string> columns,
            std::optional<double> keep_rows_until_s = std::nullopt);
  void add_row(const std::vector<double>& values);
  std::size_t kept_rows() const { return kept_rows_; }

 private:
  std::unique_ptr<AppendFile> out_;
  std::size_t columns_;
  std::size_t kept_rows_ = 0;
};

/// An extra per-particle array for a snapshot (derived quantities such as packing).
struct ExtraArray {
  std::string name;
  int components = 1;
  std::vector<double> values;  ///< component-major: values[c * n + i]
};

/// Writes the real particles of `store` as an unstructured grid of vertices (VTK XML,
/// raw appended Float64 data): the field `position_field` as the points, every other
/// field and each extra array as point data. Whole or not at all (write_file_atomically).
void write_particles_vtu(const std::filesystem::path& file, const ParticleStore& store,
                         ParticleStore::FieldId position_field, const std::vector<ExtraArray>& extras);
/// The same file as this rank's piece of a snapshot on many ranks: written by every rank
/// (write_own_file_atomically), its particles only.
void write_particles_vtu_piece(const std::filesystem::path& file, const ParticleStore& store,
                               ParticleStore::FieldId position_field, const std::vector<ExtraArray>& extras);
/// The parallel file (VTK's PVTU) that makes one snapshot of the pieces, their paths
/// relative to its folder, in rank order; the arrays are those write_particles_vtu writes
/// for `store`'s fields and `extras`. Rank 0 writes it once every piece is written.
void write_particles_pvtu(const std::filesystem::path& file, const std::vector<std::string>& pieces,
                          const ParticleStore& store, ParticleStore::FieldId position_field,
                          const std::vector<ExtraArray>& extras);

/// The ParaView collection that lists snapshots with their times, rewritten whole
/// (write_file_atomically) at every add().
class PvdCollection {
 public:
  explicit PvdCollection(std::filesystem::path file) : file_(std::move(file)) {}
  void add(double time_s, const std::string& relative_file);
  void write() const;
  /// Takes over the entries up to time_s from the collection already in the file (a run
  /// continued into the folder of the run it came from); returns how many.
  std::size_t keep_entries_until(double time_s);
  /// The entries as [[time_s, file], ...] (a checkpoint keeps them), and back.
  nlohmann::json entries_json() const;
  /// Takes the entries of entries_json() whose files exist beside the collection (a run
  /// continued in its own folder keeps them; a fresh folder has none).
  void keep_existing_entries(const nlohmann::json& entries);
  std::size_t size() const { return entries_.size(); }

 private:
  std::filesystem::path file_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace grainflow
