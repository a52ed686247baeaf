#include "progress.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>

namespace grainflow {

namespace {

std::string duration_text(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) return "?";
  const long s = long(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02d}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02d}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

}  // namespace

Progress::Progress(std::string label, double start_s, double end_s, double log_interval_s)
    : label_(std::move(label)),
      start_s_(start_s),
      end_s_(end_s),
      log_interval_s_(log_interval_s),
      terminal_(isatty(STDERR_FILENO) != 0),
      wall_start_(omp_get_wtime()),
      last_print_(wall_start_) {}

void Progress::update(double t_s, std::uint64_t steps, double time_step_s, const std::string& extra) {
  const double now = omp_get_wtime();
  if (first_) {
    steps_at_start_ = steps;
    first_ = false;
  }
  const double interval = terminal_ ? 0.25 : log_interval_s_;
  if (now - last_print_ < interval) return;
  last_print_ = now;
  const double wall = now - wall_start_;
  const double rate = wall > 0 ? double(steps - steps_at_start_) / wall : 0;
  const bool bounded = end_s_ > start_s_;
  const double fraction = bounded ? std::clamp((t_s - start_s_) / (end_s_ - start_s_), 0.0, 1.0) : 0;
  const std::string eta = bounded && fraction > 0 ? duration_text(wall * (1 - fraction) / fraction) : "?";
  std::string text = bounded ? fmt::format("{} t = {:.4f}/{:.4f} s, {:.0f} steps/s, dt = {:.2e} s, ETA {}", label_, t_s,
                                           end_s_, rate, time_step_s, eta)
                             : fmt::format("{} t = {:.4f} s, {:.0f} steps/s, dt = {:.2e} s", label_, t_s, rate,
                                           time_step_s);
  if (!extra.empty()) text += ", " + extra;
  if (terminal_) {
    const int width = 24;
    const int filled = int(fraction * width);
    std::string bar = bounded ? "[" + std::string(filled, '#') + std::string(width - filled, '.') + "] " : "";
    std::fprintf(stderr, "\r\033[K%s%s", bar.c_str(), text.c_str());
    std::fflush(stderr);
    drawn_ = true;
  } else {
    spdlog::info("{}", text);
  }
}

void Progress::finish() {
  if (terminal_ && drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }
}

}  // namespace grainflow
