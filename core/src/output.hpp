#pragma once
// Files a run writes: CSV series with units in the header, VTU particle snapshots and a
// PVD collection of them for ParaView (tools/grainflow_io.py reads both from Python).

#include "particle_store.hpp"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace grainflow {

/// A CSV file whose header names each column with its unit ("t_s", "max_speed_m_per_s").
class CsvSeries {
 public:
  CsvSeries(const std::filesystem::path& file, std::vector<std::string> columns);
  void add_row(const std::vector<double>& values);

 private:
  std::ofstream out_;
  std::size_t columns_;
};

/// An extra per-particle array for a snapshot (derived quantities such as packing).
struct ExtraArray {
  std::string name;
  int components = 1;
  std::vector<double> values;  ///< component-major: values[c * n + i]
};

/// Writes the real particles of `store` as an unstructured grid of vertices (VTK XML,
/// raw appended Float64 data): the field `position_field` as the points, every other
/// field and each extra array as point data.
void write_particles_vtu(const std::filesystem::path& file, const ParticleStore& store,
                         ParticleStore::FieldId position_field, const std::vector<ExtraArray>& extras);

/// The ParaView collection that lists snapshots with their times.
class PvdCollection {
 public:
  explicit PvdCollection(std::filesystem::path file) : file_(std::move(file)) {}
  void add(double time_s, const std::string& relative_file);
  void write() const;

 private:
  std::filesystem::path file_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace grainflow
