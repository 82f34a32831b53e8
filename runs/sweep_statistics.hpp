#pragma once
// What a sweep reports per point: the spread of a metric over its runs.

#include <cstddef>
#include <limits>
#include <vector>

#include "core/json.hpp"

namespace mrnav::runs {

struct Summary {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  std::size_t n = 0;  // the values counted (NaN values, runs without the metric, are not)
  double mean = kNone, sd = kNone, min = kNone, p5 = kNone, p50 = kNone, p95 = kNone, max = kNone;
};

// sd is the sample standard deviation (n - 1; none for one value); percentiles interpolate
// linearly between order statistics (numpy's default: at rank (n - 1) q).
Summary summarize(std::vector<double> values);

// {"n", "mean", "sd", "min", "p5", "p50", "p95", "max"}; a value that does not exist is null.
json::Json summary_json(const Summary& s);

}  // namespace mrnav::runs
