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

/// The frame's place: the plotting area is kWidth - kLeft - kRight by kFrameHeight; below it
/// each figure takes what its labels, legend and caption need.
constexpr double kWidth = 720, kLeft = 80, kRight = 20, kTop = 40, kFrameHeight = 290;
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
  // A value within a ten-thousandth of a step of a tick counts as on it: a run that ends at
  // t = 1.000002 s gets an axis to 1, not to the next step.
  constexpr double kSlack = 1e-4;
  const double raw = (hi - lo) / 5;
  const double power = std::pow(10, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw * (1 - kSlack)) {
      step = m * power;
      break;
    }
  Scale s;
  s.lo = std::floor(lo / step + kSlack) * step;
  s.hi = std::ceil(hi / step - kSlack) * step;
  for (double t = s.lo; t <= s.hi + 1e-9 * step; t += step) s.ticks.push_back(std::abs(t) < 1e-12 * step ? 0 : t);
  return s;
}

/// About how wide a line of `characters` is at font-size 12 (sans-serif averages 6-7 px).
double text_width_px(std::size_t characters) { return 6.5 * double(characters); }

/// One plot: a frame, a y axis with its ticks and label, and what the caller draws in it,
/// with `bottom_px` below the frame for the x axis, a legend and captions.
class Plot {
 public:
  Plot(const std::string& title, const std::string& y_label, Scale y_scale, double bottom_px)
      : y_(std::move(y_scale)), height_(kTop + kFrameHeight + bottom_px) {
    svg_ << fmt::format(R"svg(<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{:.0f}" font-family="sans-serif" font-size="12">)svg",
                        kWidth, height_)
         << "\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
         << fmt::format(R"svg(<text x="{}" y="22" font-size="14">{}</text>)svg", kLeft, escaped(title)) << "\n";
    for (double t : y_.ticks) {
      const double py = y(t);
      svg_ << fmt::format(R"svg(<line x1="{}" y1="{:.1f}" x2="{}" y2="{:.1f}" stroke="#ddd"/>)svg", kLeft, py, kWidth - kRight,
                          py)
           << fmt::format(R"svg(<text x="{}" y="{:.1f}" text-anchor="end">{:.4g}</text>)svg", kLeft - 6, py + 4, t) << "\n";
    }
    svg_ << fmt::format(R"svg(<text transform="translate(18,{:.0f}) rotate(-90)" text-anchor="middle">{}</text>)svg",
                        kTop + kFrameHeight / 2, escaped(y_label))
         << "\n"
         << fmt::format(R"svg(<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black"/>)svg", kLeft, kTop,
                        kWidth - kLeft - kRight, kFrameHeight)
         << "\n";
  }
  double y(double v) const { return kTop + (y_.hi - v) / (y_.hi - y_.lo) * kFrameHeight; }
  /// The bottom of the figure, where its last caption line sits.
  double height() const { return height_; }
  std::ostringstream& out() { return svg_; }
  void write(const std::filesystem::path& file) {
    svg_ << "</svg>\n";
    write_file_atomically(file, svg_.str());
  }

 private:
  Scale y_;
  double height_;
  std::ostringstream svg_;
};

/// A grey caption line at the figure's foot, `line_from_bottom` lines up (0: the last).
std::string caption(const Plot& plot, int line_from_bottom, const std::string& text) {
  return fmt::format(R"svg(<text x="{}" y="{:.0f}" fill="#555">{}</text>)svg", kLeft, plot.height() - 8 - 16 * line_from_bottom,
                     escaped(text)) +
         "\n";
}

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

void write_metric_figure(const std::filesystem::path& file, const StudyMetric& metric, const FigureVariants& variants,
                         const std::vector<std::vector<double>>& values) {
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
  // The variants' names slant down to the left of their place (30 degrees): the longest sets
  // how much room they take below the frame; two caption lines follow.
  std::size_t longest = 0;
  for (const std::string& name : variants.names) longest = std::max(longest, name.size());
  Plot plot(metric.name + " (" + metric.summary_key + ")", metric.unit.empty() ? metric.name : metric.name + " [" + metric.unit + "]",
            scale_of(lo, hi), 24 + 0.5 * text_width_px(longest) + 2 * 16 + 8);
  auto& svg = plot.out();
  const double slot = (kWidth - kLeft - kRight) / double(variants.names.size());
  if (metric.reference) {
    const double band = metric.band.value_or(0);
    svg << fmt::format(R"svg(<rect x="{}" y="{:.1f}" width="{}" height="{:.1f}" fill="#2ca02c" fill-opacity="0.15"/>)svg", kLeft,
                       plot.y(*metric.reference + band), kWidth - kLeft - kRight,
                       std::max(1.0, plot.y(*metric.reference - band) - plot.y(*metric.reference + band)))
        << fmt::format(R"svg(<line x1="{}" y1="{:.1f}" x2="{}" y2="{:.1f}" stroke="#2ca02c" stroke-dasharray="6,4"/>)svg", kLeft,
                       plot.y(*metric.reference), kWidth - kRight, plot.y(*metric.reference))
        << "\n";
  }
  for (std::size_t k = 0; k < variants.names.size(); ++k) {
    const double x = kLeft + (double(k) + 0.5) * slot;
    svg << fmt::format(R"svg(<text transform="translate({:.1f},{}) rotate(-30)" text-anchor="end">{}</text>)svg", x + 4,
                       kTop + kFrameHeight + 16, escaped(variants.names[k]))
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
  svg << caption(plot, 1, "variants: " + variants.axes)
      << caption(plot, 0, std::string("grey: replicates; square: their mean, bar: its standard error") +
                              (metric.reference ? "; green: the reference and its band" : ""));
  plot.write(file);
}

void write_series_band_figure(const std::filesystem::path& file, const std::string& column, const std::string& unit,
                              const FigureVariants& variants,
                              const std::vector<std::vector<std::vector<std::pair<double, double>>>>& series) {
  // Each variant on the time grid of its first replicate (the rows of one case fall on the
  // same output times); the band is mean +- one standard deviation over the replicates.
  struct Band {
    std::vector<double> t, mean, deviation;
  };
  std::vector<Band> bands(variants.names.size());
  double t_hi = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t k = 0; k < variants.names.size(); ++k) {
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
  // The legend: as many columns as its longest entry allows, then the caption.
  const auto legend_entry = [&](std::size_t k) {
    return fmt::format("{} (n = {})", variants.names[k], series[k].size());
  };
  std::size_t longest = 0;
  for (std::size_t k = 0; k < bands.size(); ++k) longest = std::max(longest, legend_entry(k).size());
  const double column_width = text_width_px(longest) + 16;
  const std::size_t columns = std::max<std::size_t>(1, std::size_t((kWidth - kLeft - kRight) / column_width));
  const std::size_t rows = (bands.size() + columns - 1) / columns;
  Plot plot(column + " per variant", unit.empty() ? column : column + " [" + unit + "]", scale_of(lo, hi),
            44 + 16 * double(rows) + 2 * 16 + 8);
  auto& svg = plot.out();
  const Scale t_scale = scale_of(0, t_hi);
  const auto x_of = [&](double t) { return kLeft + t / t_scale.hi * (kWidth - kLeft - kRight); };
  for (double t : t_scale.ticks)
    svg << fmt::format(R"svg(<text x="{:.1f}" y="{}" text-anchor="middle">{:.4g}</text>)svg", x_of(t), kTop + kFrameHeight + 16, t)
        << "\n";
  svg << fmt::format(R"svg(<text x="{:.0f}" y="{}" text-anchor="middle">t [s]</text>)svg", (kLeft + kWidth - kRight) / 2,
                     kTop + kFrameHeight + 34)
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
        << fmt::format(R"svg(<text x="{:.0f}" y="{}" fill="{}">{}</text>)svg", kLeft + column_width * double(k % columns),
                       kTop + kFrameHeight + 56 + 16 * double(k / columns), kColours[k % 8], escaped(legend_entry(k)))
        << "\n";
  }
  svg << caption(plot, 1, "variants: " + variants.axes)
      << caption(plot, 0, "line: the mean over the replicates; band: one standard deviation either side");
  plot.write(file);
}

}  // namespace grainflow
