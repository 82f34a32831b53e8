// EM on the histogram recovers a known three-class mixture.

#include "classify/gaussian_mixture.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

struct Truth {
  double weight, mean, sigma;
};

std::vector<float> sample_mixture(const std::vector<Truth>& truth, std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<float> v;
  for (const Truth& t : truth) {
    std::normal_distribution<double> g(t.mean, t.sigma);
    for (std::size_t i = 0; i < static_cast<std::size_t>(t.weight * static_cast<double>(n)); ++i) v.push_back(static_cast<float>(g(rng)));
  }
  return v;
}

class GmmRecovery : public ::testing::TestWithParam<GmmInit> {};

TEST_P(GmmRecovery, RecoversThreeWellSeparatedClasses) {
  const std::vector<Truth> truth{{0.5, 100.0, 20.0}, {0.3, 400.0, 40.0}, {0.2, 1000.0, 60.0}};
  const auto values = sample_mixture(truth, 200000, 11);
  const IntensityHistogram h = make_histogram(values, 1024, "test");
  GmmOptions o;
  o.classes = 3;
  o.init = GetParam();
  const GmmFit fit = fit_gaussian_mixture(h, o);
  ASSERT_TRUE(fit.converged()) << fit.iterations << " iterations";
  ASSERT_EQ(fit.classes.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    SCOPED_TRACE(c);
    // Sampling error of a mean is sigma / sqrt(n_c) < 0.3 % of sigma here, and
    // binning (width ~1.3, Sheppard) moves sigma by < 0.1 %: 3 % of sigma
    // for means and 3 % for sigmas leave room without hiding a wrong class.
    EXPECT_NEAR(fit.classes[c].mean, truth[c].mean, 0.03 * truth[c].sigma);
    EXPECT_NEAR(fit.classes[c].sigma, truth[c].sigma, 0.03 * truth[c].sigma);
    // Binomial sampling of the counts is exact here (fixed counts): 0.005 absolute.
    EXPECT_NEAR(fit.classes[c].weight, truth[c].weight, 0.005);
  }
  // Bins are labelled by the nearest class in posterior: far bins go to their class.
  const auto labels = fit.bin_classes(h);
  EXPECT_EQ(labels[h.bin_of(100.0)], 0u);
  EXPECT_EQ(labels[h.bin_of(400.0)], 1u);
  EXPECT_EQ(labels[h.bin_of(1000.0)], 2u);
}

INSTANTIATE_TEST_SUITE_P(Init, GmmRecovery, ::testing::Values(GmmInit::kUniform, GmmInit::kQuantiles));

TEST(Gmm, UniformInitFindsASmallOutlyingClass) {
  // A capsule-like histogram: air, a large tissue class and a 0.2 % bright rim.
  const std::vector<Truth> truth{{0.3, 20.0, 10.0}, {0.698, 1000.0, 40.0}, {0.002, 1800.0, 60.0}};
  const IntensityHistogram h = make_histogram(sample_mixture(truth, 500000, 3), 1024, "test");
  const GmmFit fit = fit_gaussian_mixture(h, {3, 500, 1e-9, GmmInit::kUniform});
  EXPECT_NEAR(fit.classes[2].mean, 1800.0, 0.1 * 60.0);
  EXPECT_NEAR(fit.classes[2].weight, 0.002, 0.0005);
}

TEST(Gmm, ReportsIterationLimit) {
  const std::vector<Truth> truth{{0.5, 100.0, 20.0}, {0.5, 160.0, 20.0}};
  const IntensityHistogram h = make_histogram(sample_mixture(truth, 20000, 5), 256, "test");
  const GmmFit fit = fit_gaussian_mixture(h, {2, 2, 0.0, GmmInit::kQuantiles});
  EXPECT_EQ(fit.termination, GmmTermination::kMaxIterations);
  EXPECT_EQ(fit.iterations, 2u);
}

TEST(Gmm, RefusesMoreClassesThanOccupiedBins) {
  const IntensityHistogram h = histogram_from_counts({5, 0, 0, 5}, 0.0, 4.0);
  EXPECT_THROW(fit_gaussian_mixture(h, {3}), Error);
  EXPECT_THROW(fit_gaussian_mixture(h, {0}), Error);
}

}  // namespace
}  // namespace mrnav::classify
