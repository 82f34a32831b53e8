// Spin images (Lazebnik, Schmid & Ponce 2005; thesis 5.1.4, fig. 5.8): a soft
// histogram of intensity over distance from the centre, rotation invariant by construction.
#include <cmath>

#include "register/region_descriptors.hpp"

namespace mrnav::reg {
namespace {

class SpinImage final : public DescriptorExtractor {
 public:
  std::string_view name() const override { return "spin"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    constexpr int kDistanceBins = 10, kIntensityBins = 10;
    constexpr double kIntensityRange = 2.5;  // normalised intensities in [-2.5, 2.5] standard deviations
    const double mid = (kPatchSize - 1) / 2.0;
    const double alpha = 1.0 / kDistanceBins, beta = 2 * kIntensityRange / kIntensityBins;  // soft widths = bin widths
    return describe_patches(image, features, kDistanceBins * kIntensityBins, false, [&](const cv::Mat& patch, auto& row) {
      row.setZero();
      double wd[kDistanceBins], wi[kIntensityBins];
      for (int v = 0; v < kPatchSize; ++v)
        for (int u = 0; u < kPatchSize; ++u) {
          const double d = std::hypot(u - mid, v - mid) / mid;
          if (d > 1) continue;
          const double i = std::clamp(static_cast<double>(patch.at<float>(v, u)), -kIntensityRange, kIntensityRange);
          for (int k = 0; k < kDistanceBins; ++k) {
            const double e = (d - (k + 0.5) * alpha) / alpha;
            wd[k] = std::exp(-0.5 * e * e);
          }
          for (int l = 0; l < kIntensityBins; ++l) {
            const double e = (i - (-kIntensityRange + (l + 0.5) * beta)) / beta;
            wi[l] = std::exp(-0.5 * e * e);
          }
          for (int k = 0; k < kDistanceBins; ++k)
            for (int l = 0; l < kIntensityBins; ++l) row(k * kIntensityBins + l) += static_cast<float>(wd[k] * wi[l]);
        }
      // Each distance ring's histogram sums to its area: normalise per ring, then overall
      // (Lazebnik: rings of different size weigh alike).
      for (int k = 0; k < kDistanceBins; ++k) {
        auto seg = row.segment(k * kIntensityBins, kIntensityBins);
        const float s = seg.sum();
        if (s > 0) seg /= s;
      }
      row.array() -= row.mean();
      return unit_normalise(row);
    });
  }
};

}  // namespace

std::unique_ptr<DescriptorExtractor> make_spin_image_descriptor() { return std::make_unique<SpinImage>(); }

}  // namespace mrnav::reg
