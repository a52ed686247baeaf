#pragma once
// A mass flow rate as a load cell reports it: the mass that came through over the last
// window of time, from a cumulative mass sampled at the rows of series.csv.

#include <nlohmann/json.hpp>

#include <deque>
#include <utility>

namespace grainflow {

class FlowRateWindow {
 public:
  explicit FlowRateWindow(double window_s) : window_s_(window_s) {}

  /// Measurements start at t with nothing through yet.
  void start(double t_s) {
    history_.clear();
    history_.emplace_back(t_s, 0.0);
  }

  /// The rate at t_s [kg/s] given the mass through so far: (m(t) - m(t - window)) / window,
  /// m(t - window) interpolated between samples (0 before the start).
  double add(double t_s, double mass_kg) {
    history_.emplace_back(t_s, mass_kg);
    while (history_.size() > 2 && history_[1].first <= t_s - window_s_) history_.pop_front();
    double before = 0;
    const double from = t_s - window_s_;
    if (history_.front().first <= from) {
      const auto& [t0, m0] = history_[0];
      const auto& [t1, m1] = history_[1];
      before = t1 > t0 ? m0 + (m1 - m0) * (from - t0) / (t1 - t0) : m0;
    }
    const double rate = (mass_kg - before) / window_s_;
    if (rate > peak_kg_per_s_) {
      peak_kg_per_s_ = rate;
      peak_time_s_ = t_s;
    }
    return rate;
  }

  double peak_kg_per_s() const { return peak_kg_per_s_; }
  double peak_time_s() const { return peak_time_s_; }

  /// For checkpoints: the samples still in the window and the peak.
  nlohmann::json state() const { return {{"history", history_}, {"peak_flow", peak_kg_per_s_}, {"peak_time", peak_time_s_}}; }
  void restore(const nlohmann::json& s) {
    history_.clear();
    for (const auto& h : s.at("history")) history_.emplace_back(h[0].get<double>(), h[1].get<double>());
    peak_kg_per_s_ = s.at("peak_flow");
    peak_time_s_ = s.at("peak_time");
  }

 private:
  double window_s_;
  std::deque<std::pair<double, double>> history_;  ///< (t, mass through)
  double peak_kg_per_s_ = 0, peak_time_s_ = 0;
};

}  // namespace grainflow
