#include "checkpoint.hpp"

#include "input_error.hpp"

#include <grainflow/version.hpp>

#include <fmt/format.h>

#include <cstring>
#include <fstream>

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

void write_checkpoint(const fs::path& file, const ParticleStore& store, const CheckpointInfo& info) {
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
  json fields = json::array();
  for (std::size_t f = 0; f < store.field_count(); ++f)
    fields.push_back({{"name", store.field(f).spec.name}, {"components", store.field(f).spec.components}});
  header["fields"] = fields;
  const std::string text = header.dump();

  const fs::path partial = file.string() + ".partial";
  {
    std::ofstream out(partial, std::ios::binary);
    if (!out) throw std::runtime_error("cannot write " + partial.string());
    Fnv1a sum;
    const auto put = [&](const void* data, std::size_t bytes) {
      out.write(static_cast<const char*>(data), std::streamsize(bytes));
      sum.add(data, bytes);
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
    out.write(reinterpret_cast<const char*>(&sum.hash), sizeof sum.hash);
    if (!out) throw std::runtime_error("error while writing " + partial.string());
  }
  fs::rename(partial, file);  // a reader never sees half a checkpoint
}

CheckpointInfo read_checkpoint(const fs::path& file, ParticleStore& store, std::vector<std::string>& missing,
                               std::vector<std::string>& ignored) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot be read", file.string()));
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("{}: expected a grainflow checkpoint, found {}", file.string(), what));
  };
  if (bytes.size() < kMagic.size() + 16 || bytes.compare(0, kMagic.size(), kMagic) != 0)
    fail("a file without the checkpoint signature");
  Fnv1a sum;
  sum.add(bytes.data(), bytes.size() - 8);
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (stored != sum.hash) fail("a checksum mismatch (the file is damaged or truncated)");
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data() + kMagic.size(), 8);
  std::size_t at = kMagic.size() + 8;
  if (at + length > bytes.size() - 8) fail("a header longer than the file");
  const json header = json::parse(bytes.substr(at, length));
  at += length;

  CheckpointInfo info;
  info.clock.time_s = header.at("time_s");
  info.clock.steps = header.at("steps");
  info.clock.first_time_step_s = header.at("first_time_step_s");
  info.clock.last_time_step_s = header.at("last_time_step_s");
  // Leapfrog's pending update of rho_b and F; checkpoints from before the leapfrog have none.
  info.clock.lagged_update_time_step_s = header.value("lagged_update_time_step_s", 0.0);
  info.removed_walls = header.at("removed_walls").get<std::vector<std::string>>();
  info.plugins = header.at("plugins");
  info.particle_mass_kg = header.at("particle_mass_kg");
  info.dimensions = header.value("dimensions", 3);  // checkpoints from before the 2-D mode are 3-D
  // Each observer's state by its name; a checkpoint from before the observers has none.
  info.observers = header.value("observers", json::object());
  const std::size_t n = header.at("particles");
  store.resize(n);

  std::vector<bool> loaded(store.field_count(), false);
  for (const auto& f : header.at("fields")) {
    const std::string name = f.at("name");
    const int components = f.at("components");
    const std::size_t bytes_needed = std::size_t(components) * n * sizeof(double);
    if (at + bytes_needed > bytes.size() - 8) fail("field data shorter than its header says");
    const auto id = store.find(name);
    if (id && store.field(*id).spec.components == components) {
      for (int c = 0; c < components; ++c) {
        const ParticleStore::Column column = store.column(*id, c);
        const char* values = bytes.data() + at + std::size_t(c) * n * sizeof(double);
        for (std::size_t i = 0; i < n; ++i) std::memcpy(&column[i], values + i * sizeof(double), sizeof(double));
      }
      loaded[*id] = true;
    } else {
      ignored.push_back(name);
    }
    at += bytes_needed;
  }
  for (std::size_t f = 0; f < store.field_count(); ++f)
    if (!loaded[f]) missing.push_back(store.field(f).spec.name);
  const std::size_t air_values = header.value("air_state_values", std::size_t(0));
  if (at + air_values * sizeof(double) != bytes.size() - 8) fail("data of another length than its header says");
  info.air_state.resize(air_values);
  std::memcpy(info.air_state.data(), bytes.data() + at, air_values * sizeof(double));
  return info;
}

}  // namespace grainflow
