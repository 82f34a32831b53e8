// Generalised moment invariants (thesis 5.1.4: moments of the intensity
// pattern "originally proposed for color images" by Mindru, Moons and Van Gool,
// computed on derivatives as in Mikolajczyk & Schmid 2005): on the feature's
// normalised patch (affine shape, scale and SIFT-method orientation removed),
//   M^a_pq = 1/|D| sum_{(x, y) in D} x^p y^q [I_d(x, y)]^a
// over the disc D with x, y in [-1, 1], for the derivatives d = x, y, orders
// 1 <= p + q <= 2 and degrees a = 1, 2: 2 x 5 x 2 = 20 values. The geometry is
// made invariant by the patch normalisation; the photometric part by the
// patch's zero mean and unit variance (I_d of a I + b is a I_d, undone there).
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "register/region_descriptors.hpp"

namespace mrnav::reg {
namespace {

class GeneralizedMoments final : public DescriptorExtractor {
 public:
  static constexpr int kLength = 20;

  GeneralizedMoments() {
    const double c = (kPatchSize - 1) / 2.0;
    for (int v = 0; v < kPatchSize; ++v)
      for (int u = 0; u < kPatchSize; ++u) {
        const double x = (u - c) / c, y = (v - c) / c;
        if (x * x + y * y <= 1.0) disc_.push_back({u, v, x, y});
      }
  }
  std::string_view name() const override { return "generalized-moments"; }

  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    return describe_patches(image, features, kLength, true, [&](const cv::Mat& patch, auto& row) {
      cv::Mat gx, gy;
      // Central differences (the patch spans 2 c samples over the disc's diameter).
      cv::Sobel(patch, gx, CV_32F, 1, 0, 1, 0.5);
      cv::Sobel(patch, gy, CV_32F, 0, 1, 1, 0.5);
      double m[kLength] = {};
      for (const Sample& s : disc_) {
        const double monomial[5] = {s.x, s.y, s.x * s.x, s.x * s.y, s.y * s.y};  // (p, q) = 10, 01, 20, 11, 02
        const double d[2] = {gx.at<float>(s.v, s.u), gy.at<float>(s.v, s.u)};
        for (int k = 0; k < 2; ++k)
          for (int j = 0; j < 5; ++j) {
            m[k * 10 + j] += monomial[j] * d[k];             // degree 1
            m[k * 10 + 5 + j] += monomial[j] * d[k] * d[k];  // degree 2
          }
      }
      for (int i = 0; i < kLength; ++i) row(i) = static_cast<float>(m[i] / static_cast<double>(disc_.size()));
      return unit_normalise(row);
    });
  }

 private:
  struct Sample {
    int u, v;     // patch pixel
    double x, y;  // its disc coordinates in [-1, 1]
  };
  std::vector<Sample> disc_;
};

}  // namespace

std::unique_ptr<DescriptorExtractor> make_generalized_moment_descriptor() { return std::make_unique<GeneralizedMoments>(); }

}  // namespace mrnav::reg
