#pragma once
// The particle store: every per-particle quantity of the real particles. The core registers
// its own fields (position, velocity, bulk density, ...) and the plugins register their
// history fields; the store sorts them together, and snapshots and checkpoints write all
// of them.
//
// Two layouts. A field added with add_field() keeps each component in an array of its
// own (structure of arrays: what the vectorised loops over particles want). Fields added
// together with add_interleaved_fields() share one row per particle, their components one
// after the other: what a pass that reads many values of one particle wants, since a row
// is one memory stream where separate arrays are many (the constitutive pass reads F and
// the law's history this way; docs/performance.md, "Cost per particle").

#include <grainflow/constitutive.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace grainflow {

/// One component of a field: the value of particle i is at data[i * stride].
template <class T>
struct StridedColumn {
  T* data = nullptr;
  std::size_t stride = 1;
  T& operator[](std::size_t i) const { return data[i * stride]; }
  /// Rows of an interleaved field: particle i's components, contiguous.
  T* row(std::size_t i) const { return data + i * stride; }
};

class ParticleStore {
 public:
  using FieldId = std::size_t;
  using Column = StridedColumn<double>;
  using ConstColumn = StridedColumn<const double>;

  struct Field {
    FieldSpec spec;
    std::size_t buffer = 0;  ///< first buffer: one per component, or the shared rows
    std::size_t offset = 0;  ///< interleaved: position of component 0 in the row
    bool interleaved = false;
  };

  /// Adds a field with one array per component, valued spec.initial_value. Throws
  /// std::invalid_argument if a field of that name exists already.
  FieldId add_field(const FieldSpec& spec);
  /// Adds fields that share one row per particle, in this order; returns their ids.
  std::vector<FieldId> add_interleaved_fields(const std::vector<FieldSpec>& specs);
  std::optional<FieldId> find(const std::string& name) const;

  /// Component c of a field added with add_field(), as a contiguous array. Throws
  /// std::logic_error for an interleaved field: use column() or rows().
  double* component(FieldId field, int c);
  const double* component(FieldId field, int c) const;
  /// Component c of any field.
  Column column(FieldId field, int c);
  ConstColumn column(FieldId field, int c) const;
  /// An interleaved field: particle i's components start at data[i * stride]. Throws
  /// std::logic_error for a field with one array per component.
  Column rows(FieldId field);

  const Field& field(FieldId id) const { return fields_[id]; }
  std::size_t field_count() const { return fields_.size(); }

  std::size_t size() const { return size_; }
  /// Number of particles; new ones take each field's initial value.
  void resize(std::size_t count);
  /// Reorders the particles: new particle i is old particle order[i].
  void permute(std::span<const std::uint32_t> order);

  // Particles moving between ranks (core/src/parallel): a particle as one row of every
  // field's values, buffer by buffer.
  /// Values per particle over all fields.
  std::size_t row_width() const;
  /// Appends the rows of the particles `indices` (row_width() values each) to `out`.
  void pack_rows(std::span<const std::uint32_t> indices, std::vector<double>& out) const;
  /// Appends particles from rows that pack_rows() wrote on a store with the same fields.
  void append_rows(std::span<const double> rows);
  /// Keeps the particles `kept` only, in that order: new particle k is old particle kept[k].
  void select(std::span<const std::uint32_t> kept);
  /// A store with the same fields (names, layout, initial values) and no particles.
  ParticleStore same_fields() const;

  /// Bytes the fields hold.
  std::size_t bytes() const;

 private:
  /// `width` values per particle; `initial` holds one row of initial values.
  struct Buffer {
    std::size_t width = 1;
    std::vector<double> initial;
    std::vector<double> values;
  };
  void check_new_name(const std::string& name) const;
  std::vector<Field> fields_;
  std::vector<Buffer> buffers_;
  std::size_t size_ = 0;
};

}  // namespace grainflow
