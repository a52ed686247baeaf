#pragma once
// The case's observers (plugin kind "observer"), built and called together: their columns
// of series.csv side by side, their summaries under their names, their states in
// checkpoints by name.

#include "case.hpp"

#include <grainflow/model_context.hpp>
#include <grainflow/observer.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace grainflow {

class ObserverSet {
 public:
  /// Builds every observer of the case with `context` (its name set per observer). Throws
  /// InputError for an observer's bad parameters, two observers of one name, a name that
  /// summary.json's own entries use, or a column two of them (or the core) would write.
  ObserverSet(const ResolvedCase& resolved, ModelContext context, const std::vector<std::string>& core_columns,
              const std::vector<std::string>& core_summary_keys);

  bool empty() const { return observers_.empty(); }
  /// Whether one of them reads the force on each patch.
  bool uses_patch_forces() const;
  /// Every observer's columns, in the case's order.
  const std::vector<std::string>& columns() const { return columns_; }

  void start(const ObserverView& view);
  void after_step(const ObserverView& view);
  void append_row(const ObserverView& view, std::vector<double>& values);
  /// Adds each observer's summary to `summary` under its name.
  void add_summaries(const ObserverView& view, nlohmann::json& summary) const;
  /// {name: state} for checkpoints.
  nlohmann::json save_state() const;
  /// Restores each observer's state from a checkpoint's {name: state}; an observer the
  /// checkpoint has no state for starts measuring now (logged, naming `file`).
  void restore_state(const nlohmann::json& states, const ObserverView& view, const std::filesystem::path& file);

 private:
  struct Entry {
    std::string name;
    ModelPtr<Observer> model;
  };
  std::vector<Entry> observers_;
  std::vector<std::string> columns_;
};

}  // namespace grainflow
