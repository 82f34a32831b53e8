#include "classify/threshold.hpp"

#include <cmath>
#include <limits>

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

ThresholdResult fixed_threshold(const IntensityHistogram& h, double threshold) {
  ThresholdResult r;
  r.threshold = threshold;
  r.split_bin = h.bin_of(threshold);
  return r;
}

}  // namespace mrnav::classify
