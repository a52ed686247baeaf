#include "checkpoint.hpp"

#include "input_error.hpp"
#include "input_file.hpp"
#include "json_reader.hpp"
#include "output_file.hpp"

#include <grainflow/version.hpp>

#include <fmt/format.h>

#include <cmath>
#include <cstring>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kMagic = "GRAINFLOW-CHECKPOINT 1\n";

/// 64-bit FNV-1a, fed incrementally.
struct Fnv1a {
  std::uint64_t hash = 1469598103934665603ull;
  void add(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) {
      hash ^= p[i];
      hash *= 1099511628211ull;
    }
  }
};

}  // namespace

std::uint64_t checkpoint_checksum(std::string_view bytes) {
  Fnv1a sum;
  sum.add(bytes.data(), bytes.size());
  return sum.hash;
}

std::uint64_t stored_checksum(std::string_view bytes) {
  std::uint64_t stored = 0;
  if (bytes.size() >= sizeof stored) std::memcpy(&stored, bytes.data() + bytes.size() - sizeof stored, sizeof stored);
  return stored;
}

fs::path piece_file(const fs::path& file, int rank) {
  return fs::path(file.filename().string() + ".pieces") / fmt::format("rank_{:05d}.chk", rank);
}

void write_checkpoint(const fs::path& file, const ParticleStore& store, const CheckpointInfo& info) {
  // A reader never sees half a checkpoint, and one written survives a crash of the machine.
  write_file_atomically(file, checkpoint_bytes(store, info), /*durable=*/true);
}

std::string checkpoint_bytes(const ParticleStore& store, const CheckpointInfo& info) {
  json header;
  header["grainflow_version"] = GRAINFLOW_VERSION;
  header["time_s"] = info.clock.time_s;
  header["steps"] = info.clock.steps;
  header["first_time_step_s"] = info.clock.first_time_step_s;
  header["last_time_step_s"] = info.clock.last_time_step_s;
  header["lagged_update_time_step_s"] = info.clock.lagged_update_time_step_s;
  header["removed_walls"] = info.removed_walls;
  header["plugins"] = info.plugins;
  header["particles"] = store.size();
  header["particle_mass_kg"] = info.particle_mass_kg;
  header["dimensions"] = info.dimensions;
  header["observers"] = info.observers;
  header["air_state_values"] = info.air_state.size();
  header["phase"] = info.phase;
  header["run_state"] = info.run_state;
  if (!info.pieces.empty()) header["pieces"] = info.pieces;
  json fields = json::array();
  for (std::size_t f = 0; f < store.field_count(); ++f)
    fields.push_back({{"name", store.field(f).spec.name}, {"components", store.field(f).spec.components}});
  header["fields"] = fields;
  const std::string text = header.dump();

  std::string bytes;
  Fnv1a sum;
  const auto put = [&](const void* data, std::size_t size) {
    if (size == 0) return;  // an empty vector's data() may be null
    bytes.append(static_cast<const char*>(data), size);
    sum.add(data, size);
  };
  put(kMagic.data(), kMagic.size());
  const std::uint64_t length = text.size();
  put(&length, sizeof length);
  put(text.data(), text.size());
  std::vector<double> values(store.size());  // one component of one field, contiguous
  for (std::size_t f = 0; f < store.field_count(); ++f)
    for (int c = 0; c < store.field(f).spec.components; ++c) {
      const ParticleStore::ConstColumn column = store.column(f, c);
      for (std::size_t i = 0; i < values.size(); ++i) values[i] = column[i];
      put(values.data(), values.size() * sizeof(double));
    }
  put(info.air_state.data(), info.air_state.size() * sizeof(double));
  bytes.append(reinterpret_cast<const char*>(&sum.hash), sizeof sum.hash);
  return bytes;
}

namespace {

/// A checkpoint's header read into `info` and its list of fields; throws (through `fail`)
/// for a key that is missing or of the wrong type, and for a clock that cannot be.
struct HeaderFields {
  std::string name;
  int components;
};

template <class Fail>
std::vector<HeaderFields> read_header(const json& header, CheckpointInfo& info, std::size_t& particles, Fail fail) {
  std::vector<HeaderFields> fields;
  try {
    info.clock.time_s = header.at("time_s").get<double>();
    info.clock.steps = header.at("steps").get<std::uint64_t>();
    info.clock.first_time_step_s = header.at("first_time_step_s").get<double>();
    info.clock.last_time_step_s = header.at("last_time_step_s").get<double>();
    // Leapfrog's pending update of rho_b and F; checkpoints from before the leapfrog have none.
    info.clock.lagged_update_time_step_s = header.value("lagged_update_time_step_s", 0.0);
    info.removed_walls = header.at("removed_walls").get<std::vector<std::string>>();
    info.plugins = header.at("plugins");
    info.particle_mass_kg = header.at("particle_mass_kg").get<double>();
    info.dimensions = header.value("dimensions", 3);  // checkpoints from before the 2-D mode are 3-D
    // Each observer's state by its name; a checkpoint from before the observers has none.
    info.observers = header.value("observers", json::object());
    // Checkpoints from before the settling could be interrupted are of the run proper.
    info.phase = header.value("phase", std::string("running"));
    info.run_state = header.value("run_state", json::object());
    info.pieces = header.value("pieces", json::array());
    for (const json& piece : info.pieces) {
      (void)piece.at("file").get<std::string>();
      (void)piece.at("particles").get<std::size_t>();
      (void)piece.at("checksum").get<std::uint64_t>();
    }
    particles = header.at("particles").get<std::size_t>();
    for (const auto& f : header.at("fields"))
      fields.push_back({f.at("name").get<std::string>(), f.at("components").get<int>()});
  } catch (const json::exception& e) {
    fail("a header that is not a grainflow checkpoint's (" + json_error_reason(e) + ")");
  }
  const auto& clock = info.clock;
  if (!(std::isfinite(clock.time_s) && clock.time_s >= 0))
    fail(fmt::format("a time of {} s (expected a finite time >= 0)", clock.time_s));
  for (double dt : {clock.first_time_step_s, clock.last_time_step_s, clock.lagged_update_time_step_s})
    if (!(std::isfinite(dt) && dt >= 0)) fail(fmt::format("a time step of {} s (expected a finite step >= 0)", dt));
  if (!(std::isfinite(info.particle_mass_kg) && info.particle_mass_kg > 0))
    fail(fmt::format("a particle mass of {} kg (expected a finite mass > 0)", info.particle_mass_kg));
  if (!info.observers.is_object()) fail("observers' states that are not an object");
  if (info.phase != "settling" && info.phase != "running")
    fail(fmt::format("phase \"{}\" (expected \"settling\" or \"running\")", bounded_excerpt(info.phase)));
  if (!info.run_state.is_object()) fail("a run state that is not an object");
  for (const HeaderFields& f : fields)
    if (f.components < 1 || f.components > 9)
      fail(fmt::format("field \"{}\" of {} components (expected 1 to 9)", bounded_excerpt(f.name), f.components));
  return fields;
}

}  // namespace

CheckpointInfo read_checkpoint(const fs::path& file, ParticleStore& store, std::vector<std::string>& missing,
                               std::vector<std::string>& ignored) {
  return parse_checkpoint(read_input_file(file), file.string(), store, missing, ignored);
}

namespace {

/// The header of a checkpoint's bytes, after its signature and checksum are checked; `at`
/// becomes where the particles' values start.
template <class Fail>
json checked_header(const std::string& bytes, const std::string& source, std::size_t& at, Fail fail) {
  if (bytes.size() < kMagic.size() + 16 || bytes.compare(0, kMagic.size(), kMagic) != 0)
    fail("a file without the checkpoint signature");
  if (stored_checksum(bytes) != checkpoint_checksum(std::string_view(bytes).substr(0, bytes.size() - 8)))
    fail("a checksum mismatch (the file is damaged or truncated)");
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data() + kMagic.size(), 8);
  at = kMagic.size() + 8;
  const std::size_t end = bytes.size() - 8;  // where the checksum starts
  if (length > end - at) fail("a header longer than the file");
  const json header = parse_json_text(bytes.substr(at, length), source + " (its header)");
  at += length;
  return header;
}

/// The particles (into `store`, which must hold as many) and the air's state of a checkpoint
/// whose signature, checksum and header checked_header() has read; `at` is where its
/// particles' values start.
template <class Fail>
CheckpointInfo read_body(const std::string& bytes, const json& header, std::size_t at, ParticleStore& store,
                         std::vector<std::string>& missing, std::vector<std::string>& ignored, Fail fail) {
  const std::size_t end = bytes.size() - 8;  // where the checksum starts

  CheckpointInfo info;
  std::size_t n = 0;
  const std::vector<HeaderFields> fields = read_header(header, info, n, fail);
  if (n != store.size())
    fail(fmt::format("{} particles, where the case has {} (bed.counts): the checkpoint was written for another bed", n,
                     store.size()));
  // The data's length is checked against the header before anything is read.
  std::size_t values = 0;
  for (const HeaderFields& f : fields) values += std::size_t(f.components) * n;
  const std::size_t air_values = header.value("air_state_values", std::size_t(0));
  if ((end - at) / sizeof(double) != values + air_values || (end - at) % sizeof(double) != 0)
    fail("data of another length than its header says");

  std::vector<bool> loaded(store.field_count(), false);
  for (const HeaderFields& f : fields) {
    const std::size_t bytes_of_field = std::size_t(f.components) * n * sizeof(double);
    const auto id = store.find(f.name);
    if (id && store.field(*id).spec.components == f.components) {
      for (int c = 0; c < f.components; ++c) {
        const ParticleStore::Column column = store.column(*id, c);
        const char* data = bytes.data() + at + std::size_t(c) * n * sizeof(double);
        for (std::size_t i = 0; i < n; ++i) {
          std::memcpy(&column[i], data + i * sizeof(double), sizeof(double));
          if (!std::isfinite(column[i]))
            fail(fmt::format("a value of {} in field \"{}\" (component {}) of particle {} (expected finite values)",
                             column[i], f.name, c, i));
        }
      }
      loaded[*id] = true;
    } else {
      ignored.push_back(f.name);
    }
    at += bytes_of_field;
  }
  for (std::size_t f = 0; f < store.field_count(); ++f)
    if (!loaded[f]) missing.push_back(store.field(f).spec.name);
  info.air_state.resize(air_values);
  if (air_values > 0)  // memcpy to the null data() of an empty vector is undefined, even of 0 bytes
    std::memcpy(info.air_state.data(), bytes.data() + at, air_values * sizeof(double));
  for (std::size_t k = 0; k < air_values; ++k)
    if (!std::isfinite(info.air_state[k])) fail(fmt::format("a value of {} in the air's state (expected finite values)",
                                                            info.air_state[k]));
  return info;
}

}  // namespace

CheckpointInfo parse_checkpoint(const std::string& bytes, const std::string& source, ParticleStore& store,
                                std::vector<std::string>& missing, std::vector<std::string>& ignored) {
  const auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("{}: expected a grainflow checkpoint, found {}", source, what));
  };
  std::size_t at = 0;
  const json header = checked_header(bytes, source, at, fail);
  return read_body(bytes, header, at, store, missing, ignored, fail);
}

CheckpointInfo read_checkpoint_share(const fs::path& file, ParticleStore& store, int rank, int ranks,
                                     std::size_t case_particles, std::vector<std::string>& missing,
                                     std::vector<std::string>& ignored, bool& in_pieces) {
  const std::string bytes = read_input_file(file), source = file.string();
  const auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("{}: expected a grainflow checkpoint, found {}", source, what));
  };
  std::size_t at = 0;
  const json header = checked_header(bytes, source, at, fail);  // its checksum read once
  in_pieces = header.contains("pieces");
  // A whole checkpoint holds every particle; one in pieces none (its clock, observers and air).
  store.resize(in_pieces ? 0 : case_particles);
  const CheckpointInfo info = read_body(bytes, header, at, store, missing, ignored, fail);
  if (!in_pieces) return info;
  std::size_t listed = 0;
  for (const json& piece : info.pieces) listed += piece.at("particles").get<std::size_t>();
  if (listed != case_particles)
    fail(fmt::format("{} particles in its pieces, where the case has {} (bed.counts): the checkpoint was written for "
                     "another bed",
                     listed, case_particles));
  std::vector<std::string> piece_missing, piece_ignored;  // the same fields as the file's
  std::vector<std::uint32_t> all;
  std::vector<double> rows;
  for (std::size_t k = std::size_t(rank); k < info.pieces.size(); k += std::size_t(ranks)) {
    const fs::path piece = file.parent_path() / info.pieces[k].at("file").get<std::string>();
    const std::string piece_bytes = read_input_file(piece);
    if (stored_checksum(piece_bytes) != info.pieces[k].at("checksum").get<std::uint64_t>())
      fail(fmt::format("its piece {} with another checksum than it lists (a piece of another checkpoint)",
                       piece.string()));
    ParticleStore part = store.same_fields();
    part.resize(info.pieces[k].at("particles").get<std::size_t>());
    parse_checkpoint(piece_bytes, piece.string(), part, piece_missing, piece_ignored);
    all.resize(part.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint32_t(i);
    rows.clear();  // pack_rows() appends
    part.pack_rows(all, rows);
    store.append_rows(rows);
  }
  return info;
}

}  // namespace grainflow
