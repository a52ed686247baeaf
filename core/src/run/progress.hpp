#pragma once
// Progress of a long run: a bar on a terminal, a log line every few seconds otherwise.

#include <string>

namespace grainflow {

class Progress {
 public:
  /// `end_s` <= 0: no known end (settling), so no bar and no ETA.
  Progress(std::string label, double start_s, double end_s, double log_interval_s);
  void update(double t_s, std::uint64_t steps, double time_step_s, const std::string& extra = {});
  void finish();

 private:
  std::string label_;
  double start_s_, end_s_, log_interval_s_;
  bool terminal_;
  double wall_start_, last_print_;
  std::uint64_t steps_at_start_ = 0;
  bool first_ = true;
  bool drawn_ = false;
};

}  // namespace grainflow
