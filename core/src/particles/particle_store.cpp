#include "particle_store.hpp"

#include <algorithm>
#include <stdexcept>

namespace grainflow {

void ParticleStore::check_new_name(const std::string& name) const {
  if (find(name)) throw std::invalid_argument("particle field \"" + name + "\" is registered twice");
}

ParticleStore::FieldId ParticleStore::add_field(const FieldSpec& spec) {
  check_new_name(spec.name);
  Field f{spec, buffers_.size(), 0, false};
  for (int c = 0; c < spec.components; ++c)
    buffers_.push_back(Buffer{1, {spec.initial_value}, std::vector<double>(size_, spec.initial_value)});
  fields_.push_back(std::move(f));
  return fields_.size() - 1;
}

std::vector<ParticleStore::FieldId> ParticleStore::add_interleaved_fields(const std::vector<FieldSpec>& specs) {
  if (specs.empty()) return {};
  Buffer rows;
  rows.width = 0;
  std::vector<FieldId> ids;
  for (const auto& spec : specs) {
    check_new_name(spec.name);  // also against the fields of this call added before it
    fields_.push_back(Field{spec, buffers_.size(), rows.width, true});
    ids.push_back(fields_.size() - 1);
    rows.width += std::size_t(spec.components);
    rows.initial.insert(rows.initial.end(), std::size_t(spec.components), spec.initial_value);
  }
  rows.values.resize(size_ * rows.width);
  for (std::size_t i = 0; i < size_; ++i) std::copy(rows.initial.begin(), rows.initial.end(), rows.values.begin() + i * rows.width);
  buffers_.push_back(std::move(rows));
  return ids;
}

std::optional<ParticleStore::FieldId> ParticleStore::find(const std::string& name) const {
  for (std::size_t i = 0; i < fields_.size(); ++i)
    if (fields_[i].spec.name == name) return i;
  return std::nullopt;
}

double* ParticleStore::component(FieldId field, int c) {
  const Field& f = fields_[field];
  if (f.interleaved) throw std::logic_error("ParticleStore::component: field \"" + f.spec.name + "\" is interleaved");
  return buffers_[f.buffer + std::size_t(c)].values.data();
}

const double* ParticleStore::component(FieldId field, int c) const {
  return const_cast<ParticleStore*>(this)->component(field, c);
}

ParticleStore::Column ParticleStore::column(FieldId field, int c) {
  const Field& f = fields_[field];
  if (!f.interleaved) return {buffers_[f.buffer + std::size_t(c)].values.data(), 1};
  Buffer& b = buffers_[f.buffer];
  return {b.values.data() + f.offset + std::size_t(c), b.width};
}

ParticleStore::ConstColumn ParticleStore::column(FieldId field, int c) const {
  const Column column = const_cast<ParticleStore*>(this)->column(field, c);
  return {column.data, column.stride};
}

ParticleStore::Column ParticleStore::rows(FieldId field) {
  const Field& f = fields_[field];
  if (!f.interleaved) throw std::logic_error("ParticleStore::rows: field \"" + f.spec.name + "\" is not interleaved");
  Buffer& b = buffers_[f.buffer];
  return {b.values.data() + f.offset, b.width};
}

void ParticleStore::resize(std::size_t count) {
  for (auto& b : buffers_) {
    b.values.resize(count * b.width);
    for (std::size_t i = size_; i < count; ++i) std::copy(b.initial.begin(), b.initial.end(), b.values.begin() + i * b.width);
  }
  size_ = count;
}

void ParticleStore::permute(std::span<const std::uint32_t> order) {
  if (order.size() != size_) throw std::logic_error("ParticleStore::permute: wrong permutation size");
  // In place, cycle by cycle (new row i is old row order[i]): one row of scratch per buffer
  // instead of a copy of the widest buffer. Between two neighbour-list builds the particles
  // move little, so the cycles are short and stay within the caches.
  std::vector<std::uint8_t> placed(size_);
  std::vector<double> held;
  for (auto& b : buffers_) {
    const std::size_t w = b.width;
    double* values = b.values.data();
    std::fill(placed.begin(), placed.end(), 0);
    held.resize(w);
    for (std::size_t start = 0; start < size_; ++start) {
      if (placed[start] || order[start] == start) continue;
      std::copy_n(values + start * w, w, held.begin());
      std::size_t i = start;
      for (std::size_t from = order[i]; from != start; i = from, from = order[i]) {
        std::copy_n(values + from * w, w, values + i * w);
        placed[i] = 1;
      }
      std::copy_n(held.begin(), w, values + i * w);
      placed[i] = 1;
    }
  }
}

std::size_t ParticleStore::row_width() const {
  std::size_t width = 0;
  for (const auto& b : buffers_) width += b.width;
  return width;
}

void ParticleStore::pack_rows(std::span<const std::uint32_t> indices, std::vector<double>& out) const {
  const std::size_t width = row_width();
  std::size_t at = out.size();
  out.resize(at + indices.size() * width);
  for (const std::uint32_t i : indices)
    for (const auto& b : buffers_) {
      std::copy_n(b.values.begin() + std::ptrdiff_t(i * b.width), b.width, out.begin() + std::ptrdiff_t(at));
      at += b.width;
    }
}

void ParticleStore::append_rows(std::span<const double> rows) {
  const std::size_t width = row_width();
  if (width == 0 || rows.size() % width != 0) throw std::logic_error("ParticleStore::append_rows: not whole rows");
  const std::size_t first = size_, added = rows.size() / width;
  resize(first + added);
  std::size_t at = 0;
  for (std::size_t k = 0; k < added; ++k)
    for (auto& b : buffers_) {
      std::copy_n(rows.begin() + std::ptrdiff_t(at), b.width, b.values.begin() + std::ptrdiff_t((first + k) * b.width));
      at += b.width;
    }
}

ParticleStore ParticleStore::same_fields() const {
  ParticleStore empty;
  empty.fields_ = fields_;
  for (const Buffer& b : buffers_) empty.buffers_.push_back(Buffer{b.width, b.initial, {}});
  return empty;
}

void ParticleStore::select(std::span<const std::uint32_t> kept) {
  for (auto& b : buffers_) {
    std::vector<double> values(kept.size() * b.width);
    for (std::size_t k = 0; k < kept.size(); ++k)
      std::copy_n(b.values.begin() + std::ptrdiff_t(kept[k] * b.width), b.width,
                  values.begin() + std::ptrdiff_t(k * b.width));
    b.values = std::move(values);
  }
  size_ = kept.size();
}

std::size_t ParticleStore::bytes() const {
  std::size_t total = 0;
  for (const auto& b : buffers_) total += b.values.capacity() * sizeof(double);
  return total;
}

}  // namespace grainflow
