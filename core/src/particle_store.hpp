#pragma once
// The particle store: every per-particle quantity of the real particles as a structure of
// arrays. The core registers its own fields (position, velocity, bulk density, ...) and
// the plugins register their history fields; the store sorts them together, and snapshots
// and checkpoints write all of them.

#include <grainflow/constitutive.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace grainflow {

class ParticleStore {
 public:
  using FieldId = std::size_t;

  struct Field {
    FieldSpec spec;
    std::vector<std::vector<double>> components;
  };

  /// Adds a field; its values are spec.initial_value. Throws std::invalid_argument if a
  /// field of that name exists already.
  FieldId add_field(const FieldSpec& spec);
  std::optional<FieldId> find(const std::string& name) const;

  double* component(FieldId field, int c) { return fields_[field].components[c].data(); }
  const double* component(FieldId field, int c) const { return fields_[field].components[c].data(); }
  const Field& field(FieldId id) const { return fields_[id]; }
  std::size_t field_count() const { return fields_.size(); }

  std::size_t size() const { return size_; }
  /// Number of particles; new ones take each field's initial value.
  void resize(std::size_t count);
  /// Reorders the particles: new particle i is old particle order[i].
  void permute(std::span<const std::uint32_t> order);

  /// Bytes the fields hold.
  std::size_t bytes() const;

 private:
  std::vector<Field> fields_;
  std::size_t size_ = 0;
  std::vector<double> scratch_;
};

}  // namespace grainflow
