// Thresholds against hand-computed histograms and against direct,
// unoptimised evaluations of each criterion at every split.

#include "classify/threshold.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "classify/histogram.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

// Bins of width 1 over [0, 6]: two groups {0.5: 4, 1.5: 6} and {4.5: 5, 5.5: 5}.
IntensityHistogram two_groups() { return histogram_from_counts({4, 6, 0, 0, 5, 5}, 0.0, 6.0); }

TEST(Otsu, HandComputedTwoGroups) {
  const ThresholdResult r = otsu_threshold(two_groups());
  // w0 = w1 = 0.5, mu0 = (4*0.5 + 6*1.5)/10 = 1.1, mu1 = (5*4.5 + 5*5.5)/10 = 5.0:
  // between-class variance 0.25 * 3.9^2 = 3.8025; splits 1..3 tie, the first wins.
  EXPECT_EQ(r.split_bin, 1u);
  EXPECT_DOUBLE_EQ(r.threshold, 2.0);
  EXPECT_NEAR(r.criterion, 3.8025, 1e-12);
}

TEST(Kapur, HandComputedTwoGroups) {
  const ThresholdResult r = kapur_threshold(two_groups());
  // Split after bin 1: H0 of (0.4, 0.6) + H1 of (0.5, 0.5), in nats.
  const double expected = -(0.4 * std::log(0.4) + 0.6 * std::log(0.6)) + std::log(2.0);
  EXPECT_EQ(r.split_bin, 1u);
  EXPECT_DOUBLE_EQ(r.threshold, 2.0);
  EXPECT_NEAR(r.criterion, expected, 1e-12);
}

// Direct criteria: within-class variance (Otsu's minimised form) and summed class entropy.
double within_class_variance(const IntensityHistogram& h, std::size_t k) {
  double total = 0.0;
  for (int c = 0; c < 2; ++c) {
    double w = 0.0, s = 0.0;
    for (std::size_t b = 0; b < h.bins(); ++b) {
      if ((b <= k) == (c == 0)) {
        w += h.counts[b];
        s += h.counts[b] * h.bin_center(b);
      }
    }
    if (w == 0.0) return 1e300;
    const double mu = s / w;
    for (std::size_t b = 0; b < h.bins(); ++b) {
      if ((b <= k) == (c == 0)) total += h.counts[b] * (h.bin_center(b) - mu) * (h.bin_center(b) - mu);
    }
  }
  return total / h.total;
}

double class_entropy(const IntensityHistogram& h, std::size_t k) {
  double p0 = 0.0;
  for (std::size_t b = 0; b <= k; ++b) p0 += h.counts[b] / h.total;
  const double p1 = 1.0 - p0;
  if (p0 <= 0.0 || p1 <= 1e-15) return -1e300;
  double e = 0.0;
  for (std::size_t b = 0; b < h.bins(); ++b) {
    const double p = h.counts[b] / h.total;
    if (p <= 0.0) continue;
    const double q = p / (b <= k ? p0 : p1);
    e -= q * std::log(q);
  }
  return e;
}

TEST(Thresholds, AgreeWithBruteForceOnRandomBimodalHistograms) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::normal_distribution<float> a(30.0f + trial, 8.0f), b(150.0f, 20.0f + trial);
    std::vector<float> values;
    for (int i = 0; i < 3000; ++i) values.push_back(a(rng));
    for (int i = 0; i < 1000 + 100 * trial; ++i) values.push_back(b(rng));
    const IntensityHistogram h = make_histogram(values, 64, "test");
    std::size_t best_otsu = 0, best_kapur = 0;
    for (std::size_t k = 0; k + 1 < h.bins(); ++k) {
      if (within_class_variance(h, k) < within_class_variance(h, best_otsu) - 1e-9) best_otsu = k;
      if (class_entropy(h, k) > class_entropy(h, best_kapur) + 1e-12) best_kapur = k;
    }
    EXPECT_EQ(otsu_threshold(h).split_bin, best_otsu) << "trial " << trial;
    EXPECT_EQ(kapur_threshold(h).split_bin, best_kapur) << "trial " << trial;
    // Both separate the two modes.
    EXPECT_GT(otsu_threshold(h).threshold, 40.0 + trial);
    EXPECT_LT(otsu_threshold(h).threshold, 140.0);
  }
}

TEST(Histogram, RefusesEmptyConstantAndNaN) {
  const std::vector<float> empty, constant(100, 3.0f);
  std::vector<float> with_nan(10, 1.0f);
  with_nan[3] = std::nanf("");
  for (const std::vector<float>* v : {&empty, &constant, static_cast<const std::vector<float>*>(&with_nan)}) {
    try {
      make_histogram(*v, 16, "img");
      FAIL() << "accepted a bad image";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find("img"), std::string::npos);
    }
  }
}

TEST(Histogram, BinsCoverTheRangeAndKeepTheMaximum) {
  const std::vector<float> v{0.0f, 1.0f, 2.0f, 10.0f};
  const IntensityHistogram h = make_histogram(v, 10, "img");
  EXPECT_EQ(h.counts.front(), 1.0);
  EXPECT_EQ(h.counts.back(), 1.0);  // the maximum falls in the last bin, not past it
  EXPECT_EQ(h.total, 4.0);
  EXPECT_EQ(fixed_threshold(h, 5.0).split_bin, 5u);
}

}  // namespace
}  // namespace mrnav::classify
