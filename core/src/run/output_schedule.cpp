#include "output_schedule.hpp"

#include <algorithm>
#include <cmath>

namespace grainflow {

namespace {

/// The first whole multiple of `interval` after `start` (start itself for no interval).
double next_multiple(double start, double interval) {
  return interval > 0 ? (std::floor(start / interval * (1 + 1e-12)) + 1) * interval : start;
}

std::vector<double> sorted_times(const nlohmann::json& list) {
  std::vector<double> times;
  for (const auto& t : list) times.push_back(t.get<double>());
  std::sort(times.begin(), times.end());
  return times;
}

}  // namespace

OutputSchedule::OutputSchedule(const nlohmann::json& out, double start_s, double end_s)
    : start_s_(start_s),
      end_s_(end_s),
      row_interval_s_(out.at("series_interval_s")),
      snapshot_interval_s_(out.at("snapshot_interval_s")),
      checkpoint_interval_s_(out.at("checkpoint_interval_s")),
      next_row_s_(next_multiple(start_s, row_interval_s_)),
      next_snapshot_s_(next_multiple(start_s, snapshot_interval_s_)),
      next_checkpoint_s_(next_multiple(start_s, checkpoint_interval_s_)),
      snapshot_times_s_(sorted_times(out.at("snapshot_times_s"))),
      grid_times_s_(out.at("grid").at("enabled").get<bool>() ? sorted_times(out.at("grid").at("times_s"))
                                                             : std::vector<double>()) {
  while (snapshot_at_ < snapshot_times_s_.size() && snapshot_times_s_[snapshot_at_] <= start_s) ++snapshot_at_;
  while (grid_at_ < grid_times_s_.size() && grid_times_s_[grid_at_] < start_s) ++grid_at_;
}

bool OutputSchedule::grid_at_start() const {
  return grid_at_ < grid_times_s_.size() && grid_times_s_[grid_at_] <= start_s_;
}

bool OutputSchedule::row_due(double t) {
  if (t < next_row_s_ - 1e-12) return false;
  next_row_s_ += row_interval_s_;
  return true;
}

bool OutputSchedule::snapshot_due(double t) {
  bool due = snapshot_interval_s_ > 0 && t >= next_snapshot_s_ && t < end_s_;
  if (due) next_snapshot_s_ += snapshot_interval_s_;
  while (snapshot_at_ < snapshot_times_s_.size() && t >= snapshot_times_s_[snapshot_at_]) {
    due = true;
    ++snapshot_at_;
  }
  return due;
}

std::vector<std::size_t> OutputSchedule::grids_due(double t) {
  std::vector<std::size_t> due;
  while (grid_at_ < grid_times_s_.size() && t >= grid_times_s_[grid_at_]) due.push_back(grid_at_++);
  return due;
}

bool OutputSchedule::checkpoint_due(double t) {
  if (!(checkpoint_interval_s_ > 0 && t >= next_checkpoint_s_ && t < end_s_)) return false;
  next_checkpoint_s_ += checkpoint_interval_s_;
  return true;
}

}  // namespace grainflow
