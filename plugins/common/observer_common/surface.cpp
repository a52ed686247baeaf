#include "surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace grainflow {

SurfaceProfile surface_profile(std::span<const double> x, std::span<const double> z, double x_min, double x_max,
                               double z_min, double z_max, double column_width_m, const RankReduction& ranks) {
  const int columns = std::max(1, int(std::ceil((x_max - x_min) / column_width_m)));
  std::vector<double> top(std::size_t(columns), -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (z[i] < z_min || z[i] >= z_max || x[i] < x_min || x[i] >= x_max) continue;
    const int c = std::min(columns - 1, int((x[i] - x_min) / column_width_m));
    top[std::size_t(c)] = std::max(top[std::size_t(c)], z[i]);
  }
  ranks.max(top);
  SurfaceProfile p;
  for (int c = 0; c < columns; ++c)
    if (std::isfinite(top[std::size_t(c)])) {
      p.x_m.push_back(x_min + (c + 0.5) * column_width_m);
      p.top_m.push_back(top[std::size_t(c)]);
    }
  return p;
}

double surface_height(const SurfaceProfile& profile, double x, double column_width_m) {
  for (std::size_t k = 0; k < profile.x_m.size(); ++k)
    if (std::abs(profile.x_m[k] - x) <= 0.5 * column_width_m) return profile.top_m[k];
  return -std::numeric_limits<double>::infinity();
}

namespace {

double flank_angle(const std::vector<double>& xs, const std::vector<double>& zs) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (xs.size() < 3) return nan;
  const auto [lo, hi] = std::minmax_element(zs.begin(), zs.end());
  const double bottom = *lo + 0.2 * (*hi - *lo), top = *lo + 0.8 * (*hi - *lo);
  double n = 0, sx = 0, sz = 0, sxx = 0, sxz = 0;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    if (zs[k] < bottom || zs[k] > top) continue;
    n += 1;
    sx += xs[k];
    sz += zs[k];
    sxx += xs[k] * xs[k];
    sxz += xs[k] * zs[k];
  }
  if (n < 3) return *hi - *lo > 0 ? nan : 0.0;
  const double denominator = n * sxx - sx * sx;
  if (denominator <= 0) return nan;
  const double slope = (n * sxz - sx * sz) / denominator;
  return std::atan(std::abs(slope)) * 180.0 / std::numbers::pi;
}

}  // namespace

FlankAngles flank_angles(const SurfaceProfile& profile, double split_x_m) {
  std::vector<double> lx, lz, rx, rz;
  for (std::size_t k = 0; k < profile.x_m.size(); ++k) {
    if (profile.x_m[k] < split_x_m) {
      lx.push_back(profile.x_m[k]);
      lz.push_back(profile.top_m[k]);
    } else {
      rx.push_back(profile.x_m[k]);
      rz.push_back(profile.top_m[k]);
    }
  }
  return {flank_angle(lx, lz), flank_angle(rx, rz)};
}

namespace {

/// From a side's outer end inward (step +1 or -1 from `from`, `count` columns): the last
/// column of the outer flank. That is the side's inner end, unless the surface falls on the
/// way by more than a tenth of the side's range of heights (a crater's wall): then the
/// highest column reached before the fall. The walk reads the median of each column and its
/// two neighbours, so that a column one grain low (the noise of a coarse heap) is no fall.
std::size_t end_of_rise(const std::vector<double>& top, std::size_t from, std::ptrdiff_t step, std::size_t count) {
  const auto at = [&](std::size_t n) { return std::size_t(std::ptrdiff_t(from) + step * std::ptrdiff_t(n)); };
  const auto smoothed = [&](std::size_t k) {
    double a = top[k == 0 ? k : k - 1], b = top[k], c = top[k + 1 < top.size() ? k + 1 : k];
    return std::max(std::min(a, b), std::min(std::max(a, b), c));  // median of three
  };
  double lo = smoothed(from), hi = lo;
  for (std::size_t n = 0; n < count; ++n) {
    lo = std::min(lo, smoothed(at(n)));
    hi = std::max(hi, smoothed(at(n)));
  }
  const double drop = 0.1 * (hi - lo);
  std::size_t highest = from;
  for (std::size_t n = 0; n < count; ++n) {
    const std::size_t k = at(n);
    if (smoothed(k) > smoothed(highest)) highest = k;
    if (smoothed(k) < smoothed(highest) - drop) return highest;
  }
  return at(count - 1);
}

}  // namespace

SurfaceProfile outer_flanks(const SurfaceProfile& profile, double split_x_m) {
  // Profile columns are in increasing x: the left side is [0, first_right), the right side
  // [first_right, size).
  const std::size_t size = profile.x_m.size();
  const std::size_t first_right =
      std::size_t(std::lower_bound(profile.x_m.begin(), profile.x_m.end(), split_x_m) - profile.x_m.begin());
  std::size_t left_end = 0, right_begin = size;  // keep [0, left_end) and [right_begin, size)
  if (first_right > 0) left_end = end_of_rise(profile.top_m, 0, 1, first_right) + 1;
  if (first_right < size) right_begin = end_of_rise(profile.top_m, size - 1, -1, size - first_right);
  SurfaceProfile outer;
  for (std::size_t k = 0; k < size; ++k)
    if (k < left_end || k >= right_begin) {
      outer.x_m.push_back(profile.x_m[k]);
      outer.top_m.push_back(profile.top_m[k]);
    }
  return outer;
}

double FlankAngles::mean_deg() const {
  const bool l = std::isfinite(left_deg), r = std::isfinite(right_deg);
  if (l && r) return 0.5 * (left_deg + right_deg);
  if (l) return left_deg;
  if (r) return right_deg;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace grainflow
