// Moment invariants (thesis 5.1.4, eq. 5.6): rotation-invariant combinations
// of the region's central moments, of the intensity and of its derivatives.
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "register/region_descriptors.hpp"

namespace mrnav::reg {
namespace {

class MomentInvariants final : public DescriptorExtractor {
 public:
  MomentInvariants() : disc_(kPatchSize, kPatchSize, CV_32F) {
    const double c = (kPatchSize - 1) / 2.0;
    for (int v = 0; v < kPatchSize; ++v)
      for (int u = 0; u < kPatchSize; ++u) disc_.at<float>(v, u) = (u - c) * (u - c) + (v - c) * (v - c) <= c * c ? 1.f : 0.f;
  }
  std::string_view name() const override { return "moments"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    return describe_patches(image, features, 21, false, [&](const cv::Mat& patch, auto& row) {
      // Three non-negative densities on the disc (the square's corners would turn with the region).
      double lo = 0;
      cv::minMaxLoc(patch, &lo, nullptr, nullptr, nullptr, disc_ > 0);
      cv::Mat intensity = (patch - lo).mul(disc_);
      cv::Mat gx, gy, mag, lap;
      cv::Sobel(patch, gx, CV_32F, 1, 0, 3);
      cv::Sobel(patch, gy, CV_32F, 0, 1, 3);
      cv::magnitude(gx, gy, mag);
      cv::Laplacian(patch, lap, CV_32F, 3);
      lap = cv::abs(lap);
      int c = 0;
      for (const cv::Mat& density : {intensity, cv::Mat(mag.mul(disc_)), cv::Mat(lap.mul(disc_))}) {
        double hu[7];
        cv::HuMoments(cv::moments(density, false), hu);
        // Hu's invariants span many decades: signed log, floored at 1e-12.
        for (double h : hu) row(c++) = static_cast<float>((h < 0 ? -1 : 1) * (12.0 + std::log10(std::max(std::abs(h), 1e-12))));
      }
      return true;
    });
  }

 private:
  cv::Mat disc_;
};

}  // namespace

std::unique_ptr<DescriptorExtractor> make_moment_invariant_descriptor() { return std::make_unique<MomentInvariants>(); }

}  // namespace mrnav::reg
