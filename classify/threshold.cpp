#include "classify/threshold.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace mrnav::classify {
namespace {

ThresholdResult at_split(const IntensityHistogram& h, std::size_t split, double criterion) {
  return {h.min_value + static_cast<double>(split + 1) * h.bin_width(), split, criterion};
}

}  // namespace

ThresholdResult otsu_threshold(const IntensityHistogram& h) {
  const std::size_t n = h.bins();
  double sum_all = 0.0;
  for (std::size_t b = 0; b < n; ++b) sum_all += h.counts[b] * h.bin_center(b);
  double w0 = 0.0, sum0 = 0.0, best = -1.0;
  std::size_t best_split = 0;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    w0 += h.counts[k];
    sum0 += h.counts[k] * h.bin_center(k);
    const double w1 = h.total - w0;
    if (w0 <= 0.0 || w1 <= 0.0) continue;
    const double mu0 = sum0 / w0, mu1 = (sum_all - sum0) / w1;
    const double between = (w0 / h.total) * (w1 / h.total) * (mu0 - mu1) * (mu0 - mu1);
    if (between > best) {
      best = between;
      best_split = k;
    }
  }
  return at_split(h, best_split, best);
}

ThresholdResult kapur_threshold(const IntensityHistogram& h) {
  const std::size_t n = h.bins();
  // With P_c = sum p_b and S_c = sum p_b ln p_b over a class:
  // H_c = ln P_c - S_c / P_c. Prefix sums make each split O(1).
  std::vector<double> p(n), prefix_p(n + 1, 0.0), prefix_s(n + 1, 0.0);
  for (std::size_t b = 0; b < n; ++b) {
    p[b] = h.counts[b] / h.total;
    prefix_p[b + 1] = prefix_p[b] + p[b];
    prefix_s[b + 1] = prefix_s[b] + (p[b] > 0.0 ? p[b] * std::log(p[b]) : 0.0);
  }
  double best = -std::numeric_limits<double>::infinity();
  std::size_t best_split = 0;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double p0 = prefix_p[k + 1], p1 = 1.0 - p0;
    if (p0 <= 0.0 || p1 <= 1e-15) continue;
    const double s0 = prefix_s[k + 1], s1 = prefix_s[n] - s0;
    const double entropy = (std::log(p0) - s0 / p0) + (std::log(p1) - s1 / p1);
    if (entropy > best) {
      best = entropy;
      best_split = k;
    }
  }
  return at_split(h, best_split, best);
}

RobustLevel robust_level(const IntensityHistogram& h) {
  const std::size_t n = h.bins();
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t b = 0; b < n; ++b) prefix[b + 1] = prefix[b] + h.counts[b];
  const double w = h.bin_width();
  // The share of values below x, linear within each bin.
  const auto below = [&](double x) {
    const double t = (x - h.min_value) / w;
    if (t <= 0.0) return 0.0;
    if (t >= static_cast<double>(n)) return 1.0;
    const auto b = static_cast<std::size_t>(t);
    return (prefix[b] + (t - static_cast<double>(b)) * h.counts[b]) / h.total;
  };
  // Bisection on a monotone function of x over [lo, hi] for the value `target`.
  const auto solve = [](auto f, double lo, double hi, double target) {
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (f(mid) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  RobustLevel r;
  r.median = solve(below, h.min_value, h.max_value, 0.5);
  const double mad = solve([&](double d) { return below(r.median + d) - below(r.median - d); }, 0.0, h.max_value - h.min_value, 0.5);
  r.sigma = 1.4826 * mad;
  return r;
}

ThresholdResult fixed_threshold(const IntensityHistogram& h, double threshold) {
  ThresholdResult r;
  r.threshold = threshold;
  r.split_bin = h.bin_of(threshold);
  return r;
}

}  // namespace mrnav::classify
