// Preprocessing filters: the Gaussian keeps the mean and shrinks white noise
// by the closed-form factor; the median removes impulses.

#include "classify/filters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace mrnav::classify {
namespace {

TEST(GaussianFilter, NoiseVarianceShrinksAsTheKernelEnergy) {
  VolumeGeometry g;
  g.dims = {64, 64, 64};
  g.spacing_m = Eigen::Vector3d::Constant(1e-3);
  Volume<float> v(g);
  std::mt19937 rng(1);
  std::normal_distribution<float> n(100.0f, 10.0f);
  for (float& x : v.voxels()) x = n(rng);
  const double sigma_vox = 1.5;
  const Volume<float> s = gaussian_filter(v, sigma_vox * 1e-3);
  // Interior only: within 5 voxels (the kernel radius) of a face, replicated
  // edges correlate the samples and raise the variance.
  double mean = 0, var = 0, count = 0;
  for (std::size_t k = 5; k < 59; ++k)
    for (std::size_t j = 5; j < 59; ++j)
      for (std::size_t i = 5; i < 59; ++i, ++count) mean += s(i, j, k);
  mean /= count;
  for (std::size_t k = 5; k < 59; ++k)
    for (std::size_t j = 5; j < 59; ++j)
      for (std::size_t i = 5; i < 59; ++i) var += (s(i, j, k) - mean) * (s(i, j, k) - mean);
  var /= count;
  // Separable unit-sum kernel: variance factor = (sum_t w_t^2)^3 ~ (1 / (2 sqrt(pi) sigma))^3.
  const double factor = std::pow(1.0 / (2.0 * std::sqrt(std::numbers::pi) * sigma_vox), 3);
  EXPECT_NEAR(mean, 100.0, 0.1);
  // Correlated samples: the variance estimate scatters by a few %; 10 %.
  EXPECT_NEAR(var / (100.0 * factor), 1.0, 0.10);
}

TEST(MedianFilter, RemovesIsolatedImpulsesIn2DAnd3D) {
  for (std::size_t nz : {std::size_t{1}, std::size_t{9}}) {
    VolumeGeometry g;
    g.dims = {9, 9, nz};
    Volume<float> v(g, 5.0f);
    v(4, 4, nz / 2) = 1000.0f;
    const Volume<float> m = median_filter(v, 1);
    EXPECT_FLOAT_EQ(m(4, 4, nz / 2), 5.0f);
    EXPECT_FLOAT_EQ(median_filter(v, 0)(4, 4, nz / 2), 1000.0f);
  }
}

}  // namespace
}  // namespace mrnav::classify
