#pragma once
// When the run proper writes its rows of series.csv, its particle snapshots, its grids and
// its checkpoints (case section "output"): at whole multiples of each interval, so that a
// run continued from a checkpoint keeps the schedule of the run it continues, and at the
// listed times.

#include <nlohmann/json.hpp>

#include <cstddef>
#include <vector>

namespace grainflow {

class OutputSchedule {
 public:
  /// From the validated "output" section, for a run from start_s to end_s.
  OutputSchedule(const nlohmann::json& output, double start_s, double end_s);

  /// Whether the state at the start is a grid time (written unless the folder holds it).
  bool grid_at_start() const;
  /// Called once at the start: the grid index written there, if any.
  std::size_t take_grid_at_start() { return grid_at_++; }

  /// After a step that reached t: whether a row is due (and the schedule moves on).
  bool row_due(double t);
  bool snapshot_due(double t);
  /// Indices of the grids due by t, in order.
  std::vector<std::size_t> grids_due(double t);
  bool checkpoint_due(double t);

 private:
  double start_s_, end_s_;
  double row_interval_s_, snapshot_interval_s_, checkpoint_interval_s_;
  double next_row_s_, next_snapshot_s_, next_checkpoint_s_;
  std::vector<double> snapshot_times_s_, grid_times_s_;
  std::size_t snapshot_at_ = 0, grid_at_ = 0;
};

}  // namespace grainflow
