// The study's figures, as SVG (any browser, Inkscape or a paper's pipeline reads them):
// each metric against the variants with the replicates, their mean and its standard error,
// and the reference band; and one column of series.csv over time as a band per variant
// (mean +- one standard deviation over the replicates).
#include "study_figures.hpp"

#include "output_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace grainflow {

namespace {

constexpr double kWidth = 720, kHeight = 420, kLeft = 80, kRight = 20, kTop = 40, kBottom = 90;
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

/// A value range with round tick marks (1, 2 or 5 times a power of ten).
struct Scale {
  double lo = 0, hi = 1;
  std::vector<double> ticks;
};

Scale scale_of(double lo, double hi) {
  if (!(hi > lo)) {
    const double pad = lo == 0 ? 1 : 0.1 * std::abs(lo);
    lo -= pad;
    hi += pad;
  }
  const double raw = (hi - lo) / 5;
  const double power = std::pow(10, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw) {
      step = m * power;
      break;
    }
  Scale s;
  s.lo = std::floor(lo / step) * step;
  s.hi = std::ceil(hi / step) * step;
  for (double t = s.lo; t <= s.hi + 1e-9 * step; t += step) s.ticks.push_back(std::abs(t) < 1e-12 * step ? 0 : t);
  return s;
}

/// One plot: a frame, a y axis with its ticks and label, and what the caller draws in it.
class Plot {
 public:
  Plot(const std::string& title, const std::string& y_label, Scale y_scale) : y_(std::move(y_scale)) {
    svg_ << fmt::format(R"svg(<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" font-family="sans-serif" font-size="12">)svg",
                        kWidth, kHeight)
         << "\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
         << fmt::format(R"svg(<text x="{}" y="22" font-size="14">{}</text>)svg", kLeft, escaped(title)) << "\n";
    for (double t : y_.ticks) {
      const double py = y(t);
      svg_ << fmt::format(R"svg(<line x1="{}" y1="{:.1f}" x2="{}" y2="{:.1f}" stroke="#ddd"/>)svg", kLeft, py, kWidth - kRight,
                          py)
           << fmt::format(R"svg(<text x="{}" y="{:.1f}" text-anchor="end">{:.4g}</text>)svg", kLeft - 6, py + 4, t) << "\n";
    }
    svg_ << fmt::format(R"svg(<text transform="translate(18,{:.0f}) rotate(-90)" text-anchor="middle">{}</text>)svg",
                        kTop + (kHeight - kTop - kBottom) / 2, escaped(y_label))
         << "\n"
         << fmt::format(R"svg(<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black"/>)svg", kLeft, kTop,
                        kWidth - kLeft - kRight, kHeight - kTop - kBottom)
         << "\n";
  }
  double y(double v) const { return kTop + (y_.hi - v) / (y_.hi - y_.lo) * (kHeight - kTop - kBottom); }
  std::ostringstream& out() { return svg_; }
  void write(const std::filesystem::path& file) {
    svg_ << "</svg>\n";
    write_file_atomically(file, svg_.str());
  }

 private:
  Scale y_;
  std::ostringstream svg_;
};

double mean_of(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / double(v.size());
  return m;
}

double deviation_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

}  // namespace

void write_metric_figure(const std::filesystem::path& file, const StudyMetric& metric,
                         const std::vector<std::string>& variants, const std::vector<std::vector<double>>& values) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& list : values)
    for (double v : list) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (metric.reference) {
    const double band = metric.band.value_or(0);
    lo = std::min(lo, *metric.reference - band);
    hi = std::max(hi, *metric.reference + band);
  }
  if (!std::isfinite(lo)) return;  // nothing finished
  Plot plot(metric.name + " (" + metric.summary_key + ")", metric.unit.empty() ? metric.name : metric.name + " [" + metric.unit + "]",
            scale_of(lo, hi));
  auto& svg = plot.out();
  const double slot = (kWidth - kLeft - kRight) / double(variants.size());
  if (metric.reference) {
    const double band = metric.band.value_or(0);
    svg << fmt::format(R"svg(<rect x="{}" y="{:.1f}" width="{}" height="{:.1f}" fill="#2ca02c" fill-opacity="0.15"/>)svg", kLeft,
                       plot.y(*metric.reference + band), kWidth - kLeft - kRight,
                       std::max(1.0, plot.y(*metric.reference - band) - plot.y(*metric.reference + band)))
        << fmt::format(R"svg(<line x1="{}" y1="{:.1f}" x2="{}" y2="{:.1f}" stroke="#2ca02c" stroke-dasharray="6,4"/>)svg", kLeft,
                       plot.y(*metric.reference), kWidth - kRight, plot.y(*metric.reference))
        << "\n";
  }
  for (std::size_t k = 0; k < variants.size(); ++k) {
    const double x = kLeft + (double(k) + 0.5) * slot;
    svg << fmt::format(R"svg(<text transform="translate({:.1f},{}) rotate(30)">{}</text>)svg", x - 10, kHeight - kBottom + 16,
                       escaped(variants[k]))
        << "\n";
    const auto& list = values[k];
    for (std::size_t r = 0; r < list.size(); ++r)
      svg << fmt::format(R"svg(<circle cx="{:.1f}" cy="{:.1f}" r="3" fill="#999"/>)svg",
                         x - 12 + 24 * (double(r) + 0.5) / double(list.size()), plot.y(list[r]))
          << "\n";
    if (list.empty()) continue;
    const double mean = mean_of(list), error = deviation_of(list) / std::sqrt(double(list.size()));
    svg << fmt::format(R"svg(<line x1="{0:.1f}" y1="{1:.1f}" x2="{0:.1f}" y2="{2:.1f}" stroke="black" stroke-width="1.5"/>)svg", x,
                       plot.y(mean - error), plot.y(mean + error))
        << fmt::format(R"svg(<rect x="{:.1f}" y="{:.1f}" width="8" height="8" fill="{}"/>)svg", x - 4, plot.y(mean) - 4,
                       kColours[k % 8])
        << "\n";
  }
  svg << fmt::format(R"svg(<text x="{}" y="{}" fill="#555">grey: replicates; square: their mean, bar: its standard error{}</text>)svg",
                     kLeft, kHeight - 8, metric.reference ? "; green: the reference and its band" : "")
      << "\n";
  plot.write(file);
}

void write_series_band_figure(const std::filesystem::path& file, const std::string& column, const std::string& unit,
                              const std::vector<std::string>& variants,
                              const std::vector<std::vector<std::vector<std::pair<double, double>>>>& series) {
  // Each variant on the time grid of its first replicate (the rows of one case fall on the
  // same output times); the band is mean +- one standard deviation over the replicates.
  struct Band {
    std::vector<double> t, mean, deviation;
  };
  std::vector<Band> bands(variants.size());
  double t_hi = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t k = 0; k < variants.size(); ++k) {
    if (series[k].empty()) continue;
    const auto& grid = series[k].front();
    for (std::size_t i = 0; i < grid.size(); ++i) {
      std::vector<double> at;
      for (const auto& replicate : series[k])
        if (i < replicate.size() && std::abs(replicate[i].first - grid[i].first) < 1e-9 + 1e-6 * std::abs(grid[i].first))
          at.push_back(replicate[i].second);
      if (at.empty()) continue;
      bands[k].t.push_back(grid[i].first);
      bands[k].mean.push_back(mean_of(at));
      bands[k].deviation.push_back(deviation_of(at));
      lo = std::min(lo, bands[k].mean.back() - bands[k].deviation.back());
      hi = std::max(hi, bands[k].mean.back() + bands[k].deviation.back());
      t_hi = std::max(t_hi, grid[i].first);
    }
  }
  if (!std::isfinite(lo) || t_hi <= 0) return;
  Plot plot(column + " against time, per variant", unit.empty() ? column : column + " [" + unit + "]", scale_of(lo, hi));
  auto& svg = plot.out();
  const Scale t_scale = scale_of(0, t_hi);
  const auto x_of = [&](double t) { return kLeft + t / t_scale.hi * (kWidth - kLeft - kRight); };
  for (double t : t_scale.ticks)
    svg << fmt::format(R"svg(<text x="{:.1f}" y="{}" text-anchor="middle">{:.4g}</text>)svg", x_of(t), kHeight - kBottom + 16, t)
        << "\n";
  svg << fmt::format(R"svg(<text x="{:.0f}" y="{}" text-anchor="middle">t [s]</text>)svg", (kLeft + kWidth - kRight) / 2,
                     kHeight - kBottom + 34)
      << "\n";
  for (std::size_t k = 0; k < bands.size(); ++k) {
    const Band& b = bands[k];
    if (b.t.empty()) continue;
    std::string upper, lower, middle;
    for (std::size_t i = 0; i < b.t.size(); ++i) {
      upper += fmt::format("{:.1f},{:.1f} ", x_of(b.t[i]), plot.y(b.mean[i] + b.deviation[i]));
      middle += fmt::format("{:.1f},{:.1f} ", x_of(b.t[i]), plot.y(b.mean[i]));
    }
    for (std::size_t i = b.t.size(); i-- > 0;)
      lower += fmt::format("{:.1f},{:.1f} ", x_of(b.t[i]), plot.y(b.mean[i] - b.deviation[i]));
    svg << fmt::format(R"svg(<polygon points="{}{}" fill="{}" fill-opacity="0.2" stroke="none"/>)svg", upper, lower, kColours[k % 8])
        << "\n"
        << fmt::format(R"svg(<polyline points="{}" fill="none" stroke="{}" stroke-width="1.2"/>)svg", middle, kColours[k % 8])
        << "\n"
        << fmt::format(R"svg(<text x="{}" y="{}" fill="{}">{} (n = {})</text>)svg", kLeft + 10 + 150 * double(k % 4),
                       kHeight - kBottom + 52 + 16 * double(k / 4), kColours[k % 8], escaped(variants[k]),
                       series[k].size())
        << "\n";
  }
  plot.write(file);
}

}  // namespace grainflow
