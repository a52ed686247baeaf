#include "output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace grainflow {

namespace fs = std::filesystem;

namespace {

/// Whether two times written with 9 significant digits are the same instant.
bool same_written_time(double a_s, double b_s) {
  return std::abs(a_s - b_s) <= 1e-8 * std::max(std::abs(a_s), std::abs(b_s)) + 1e-15;
}

/// t at or before until_s, as written with 9 significant digits.
bool not_after(double t_s, double until_s) { return t_s < until_s || same_written_time(t_s, until_s); }

}  // namespace

CsvSeries::CsvSeries(const fs::path& file, std::vector<std::string> columns, std::optional<double> keep_rows_until_s)
    : columns_(columns.size()) {
  std::string header;
  for (std::size_t c = 0; c < columns.size(); ++c) header += (c ? "," : "") + columns[c];
  std::vector<std::string> kept;
  if (keep_rows_until_s) {
    std::ifstream in(file);
    std::string line;
    if (in && std::getline(in, line) && line == header)
      while (std::getline(in, line) && !line.empty()) {
        // A row cut short (a run killed as it wrote) ends what is kept.
        if (std::size_t(std::count(line.begin(), line.end(), ',')) + 1 != columns.size()) break;
        const double t = std::strtod(line.c_str(), nullptr);
        if (!not_after(t, *keep_rows_until_s)) break;
        kept.push_back(line);
      }
  }
  std::string initial = header + '\n';
  for (const auto& line : kept) initial += line + '\n';
  out_ = std::make_unique<AppendFile>(file, initial);
  kept_rows_ = kept.size();
}

void CsvSeries::add_row(const std::vector<double>& values) {
  if (values.size() != columns_) throw std::logic_error("CsvSeries: wrong number of values");
  std::string row;
  for (std::size_t c = 0; c < values.size(); ++c) row += fmt::format("{}{:.9g}", c ? "," : "", values[c]);
  out_->append(row + '\n');  // a row at a time, so that a running or interrupted run can be read
}

namespace {

/// The XML of a particle file: every field but the position as point data, the position as
/// the points, each point a vertex cell; the arrays appended raw in that order, each as a
/// UInt64 byte count followed by its values.
std::string vtu_header(std::size_t n, const ParticleStore& store, ParticleStore::FieldId position_field,
                       const std::vector<ExtraArray>& extras) {
  std::uint64_t offset = 0;
  const auto array_xml = [&](const std::string& type, const std::string& name, int components,
                             std::size_t value_bytes) {
    std::string xml = fmt::format("        <DataArray type=\"{}\" Name=\"{}\"{} format=\"appended\" offset=\"{}\"/>\n",
                                  type, name,
                                  components ? fmt::format(" NumberOfComponents=\"{}\"", components) : std::string(),
                                  offset);
    offset += sizeof(std::uint64_t) + std::uint64_t(n) * std::uint64_t(components ? components : 1) * value_bytes;
    return xml;
  };
  std::string header = "<?xml version=\"1.0\"?>\n";
  header += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  header += "  <UnstructuredGrid>\n";
  header += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", n, n);
  header += "      <PointData>\n";
  for (std::size_t f = 0; f < store.field_count(); ++f)
    if (f != position_field)
      header += array_xml("Float64", store.field(f).spec.name, store.field(f).spec.components, sizeof(double));
  for (const auto& e : extras) header += array_xml("Float64", e.name, e.components, sizeof(double));
  header += "      </PointData>\n      <Points>\n";
  header += array_xml("Float64", "position_m", 3, sizeof(double));
  header += "      </Points>\n      <Cells>\n";
  // Cells are vertices: connectivity i, offsets i+1, type 1 (VTK_VERTEX), written as Int64/UInt8.
  header += array_xml("Int64", "connectivity", 0, sizeof(std::int64_t));
  header += array_xml("Int64", "offsets", 0, sizeof(std::int64_t));
  header += array_xml("UInt8", "types", 0, sizeof(std::uint8_t));
  header += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _";
  return header;
}

/// One appended array: its byte count, then its bytes.
void append_array(std::ostream& out, const void* data, std::uint64_t bytes) {
  out.write(reinterpret_cast<const char*>(&bytes), sizeof(bytes));
  out.write(static_cast<const char*>(data), std::streamsize(bytes));
}

/// The appended arrays in vtu_header's order.
void append_vtu_data(std::ostream& out, std::size_t n, const ParticleStore& store,
                     ParticleStore::FieldId position_field, const std::vector<ExtraArray>& extras) {
  std::vector<double> interleaved;
  const auto write_block = [&](const std::vector<ParticleStore::ConstColumn>& components) {
    interleaved.resize(n * components.size());
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t c = 0; c < components.size(); ++c) interleaved[i * components.size() + c] = components[c][i];
    append_array(out, interleaved.data(), interleaved.size() * sizeof(double));
  };
  const auto field_block = [&](std::size_t f) {
    std::vector<ParticleStore::ConstColumn> comps;
    for (int c = 0; c < store.field(f).spec.components; ++c) comps.push_back(store.column(f, c));
    write_block(comps);
  };
  for (std::size_t f = 0; f < store.field_count(); ++f)
    if (f != position_field) field_block(f);
  for (const auto& e : extras) {
    std::vector<ParticleStore::ConstColumn> comps;
    for (int c = 0; c < e.components; ++c) comps.push_back({e.values.data() + std::size_t(c) * n, 1});
    write_block(comps);
  }
  field_block(position_field);
  std::vector<std::int64_t> ints(n);
  for (std::size_t i = 0; i < n; ++i) ints[i] = std::int64_t(i);
  append_array(out, ints.data(), n * sizeof(std::int64_t));  // connectivity
  for (std::size_t i = 0; i < n; ++i) ints[i] = std::int64_t(i + 1);
  append_array(out, ints.data(), n * sizeof(std::int64_t));  // offsets
  const std::vector<std::uint8_t> types(n, 1);
  append_array(out, types.data(), n);
}

/// A particle file's bytes (vtu_header's XML, then the arrays).
std::string particles_vtu(const ParticleStore& store, ParticleStore::FieldId position_field,
                          const std::vector<ExtraArray>& extras) {
  const std::size_t n = store.size();
  std::ostringstream out(std::ios::binary);
  out << vtu_header(n, store, position_field, extras);
  append_vtu_data(out, n, store, position_field, extras);
  out << "\n  </AppendedData>\n</VTKFile>\n";
  return std::move(out).str();
}

}  // namespace

void write_particles_vtu(const fs::path& file, const ParticleStore& store, ParticleStore::FieldId position_field,
                         const std::vector<ExtraArray>& extras) {
  write_file_atomically(file, particles_vtu(store, position_field, extras));
}

void write_particles_vtu_piece(const fs::path& file, const ParticleStore& store, ParticleStore::FieldId position_field,
                               const std::vector<ExtraArray>& extras) {
  write_own_file_atomically(file, particles_vtu(store, position_field, extras));
}

void write_particles_pvtu(const fs::path& file, const std::vector<std::string>& pieces, const ParticleStore& store,
                          ParticleStore::FieldId position_field, const std::vector<ExtraArray>& extras) {
  const auto array_xml = [](const std::string& name, int components) {
    return fmt::format("      <PDataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n", name, components);
  };
  std::string xml = "<?xml version=\"1.0\"?>\n";
  xml += "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  xml += "  <PUnstructuredGrid GhostLevel=\"0\">\n    <PPointData>\n";
  for (std::size_t f = 0; f < store.field_count(); ++f)
    if (f != position_field) xml += array_xml(store.field(f).spec.name, store.field(f).spec.components);
  for (const auto& e : extras) xml += array_xml(e.name, e.components);
  xml += "    </PPointData>\n    <PPoints>\n  " + array_xml("position_m", 3) + "    </PPoints>\n";
  for (const std::string& piece : pieces) xml += fmt::format("    <Piece Source=\"{}\"/>\n", piece);
  xml += "  </PUnstructuredGrid>\n</VTKFile>\n";
  write_file_atomically(file, xml);
}

void PvdCollection::add(double time_s, const std::string& relative_file) {
  entries_.emplace_back(time_s, relative_file);
  write();
}

std::size_t PvdCollection::keep_entries_until(double time_s) {
  std::ifstream in(file_);
  std::string line;
  const std::string time_key = "timestep=\"", file_key = "file=\"";
  while (std::getline(in, line)) {
    const auto t = line.find(time_key), f = line.find(file_key);
    if (t == std::string::npos || f == std::string::npos) continue;
    const double entry_time = std::strtod(line.c_str() + t + time_key.size(), nullptr);
    const auto file_end = line.find('"', f + file_key.size());
    if (file_end == std::string::npos || !not_after(entry_time, time_s)) continue;
    entries_.emplace_back(entry_time, line.substr(f + file_key.size(), file_end - f - file_key.size()));
  }
  return entries_.size();
}

nlohmann::json PvdCollection::entries_json() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [t, f] : entries_) list.push_back({t, f});
  return list;
}

void PvdCollection::keep_existing_entries(const nlohmann::json& entries) {
  entries_.clear();
  for (const auto& e : entries)
    if (fs::exists(file_.parent_path() / e.at(1).get<std::string>()))
      entries_.emplace_back(e.at(0).get<double>(), e.at(1).get<std::string>());
}

void PvdCollection::write() const {
  std::string text = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
                     "  <Collection>\n";
  for (const auto& [t, f] : entries_) text += fmt::format("    <DataSet timestep=\"{:.9g}\" file=\"{}\"/>\n", t, f);
  text += "  </Collection>\n</VTKFile>\n";
  write_file_atomically(file_, text);
}

}  // namespace grainflow
