#include "particle_store.hpp"

#include <stdexcept>

namespace grainflow {

ParticleStore::FieldId ParticleStore::add_field(const FieldSpec& spec) {
  if (find(spec.name)) throw std::invalid_argument("particle field \"" + spec.name + "\" is registered twice");
  Field f;
  f.spec = spec;
  f.components.assign(std::size_t(spec.components), std::vector<double>(size_, spec.initial_value));
  fields_.push_back(std::move(f));
  return fields_.size() - 1;
}

std::optional<ParticleStore::FieldId> ParticleStore::find(const std::string& name) const {
  for (std::size_t i = 0; i < fields_.size(); ++i)
    if (fields_[i].spec.name == name) return i;
  return std::nullopt;
}

void ParticleStore::resize(std::size_t count) {
  for (auto& f : fields_)
    for (auto& c : f.components) c.resize(count, f.spec.initial_value);
  size_ = count;
}

void ParticleStore::permute(std::span<const std::uint32_t> order) {
  if (order.size() != size_) throw std::logic_error("ParticleStore::permute: wrong permutation size");
  scratch_.resize(size_);
  for (auto& f : fields_) {
    for (auto& c : f.components) {
      for (std::size_t i = 0; i < size_; ++i) scratch_[i] = c[order[i]];
      std::copy(scratch_.begin(), scratch_.end(), c.begin());
    }
  }
}

std::size_t ParticleStore::bytes() const {
  std::size_t total = 0;
  for (const auto& f : fields_)
    for (const auto& c : f.components) total += c.capacity() * sizeof(double);
  return total;
}

}  // namespace grainflow
