#include "runs/sweep_statistics.hpp"

#include <algorithm>
#include <cmath>

namespace mrnav::runs {

Summary summarize(std::vector<double> values) {
  std::erase_if(values, [](double v) { return std::isnan(v); });
  Summary s;
  s.n = values.size();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(s.n);
  if (s.n > 1) {
    double ss = 0;
    for (double v : values) ss += (v - s.mean) * (v - s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  }
  const auto quantile = [&](double q) {
    const double h = static_cast<double>(s.n - 1) * q;
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, s.n - 1);
    return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
  };
  s.min = values.front();
  s.max = values.back();
  s.p5 = quantile(0.05);
  s.p50 = quantile(0.5);
  s.p95 = quantile(0.95);
  return s;
}

json::Json summary_json(const Summary& s) {
  const auto value = [](double v) { return std::isnan(v) ? json::Json(nullptr) : json::Json(v); };
  return {{"n", s.n},           {"mean", value(s.mean)}, {"sd", value(s.sd)},   {"min", value(s.min)},
          {"p5", value(s.p5)},  {"p50", value(s.p50)},   {"p95", value(s.p95)}, {"max", value(s.max)}};
}

}  // namespace mrnav::runs
