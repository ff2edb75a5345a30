#pragma once
/// @file
/// Percentiles of a sample: every median, p90, p99 and maximum of rhomp's outputs (runs and studies).

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace rhomp {

/// Percentile p in [0, 1] with linear interpolation between order statistics (NaN if empty).
inline double percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double position = p * static_cast<double>(values.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (position - static_cast<double>(below)) * (values[above] - values[below]);
}

}  // namespace rhomp
