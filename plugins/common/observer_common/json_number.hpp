#pragma once
// A measurement that has no value (an empty region, a pile not yet formed) is NaN in the code
// and null in summary.json and in a checkpoint's observer state: JSON has no NaN.

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

namespace grainflow {

/// v, or null where v is not finite.
inline nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

/// The number j holds, or NaN where it is null (as number_or_null() wrote a NaN).
inline double number_or_nan(const nlohmann::json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

}  // namespace grainflow
