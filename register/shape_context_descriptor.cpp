// Shape context (Belongie et al. 2002; the edge-orientation variant of
// Mikolajczyk & Schmid 2005; thesis 5.1.4): where the edges of the region lie.
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "register/region_descriptors.hpp"

namespace mrnav::reg {
namespace {

class ShapeContext final : public DescriptorExtractor {
 public:
  explicit ShapeContext(bool per_orientation) : per_orientation_(per_orientation) {}
  std::string_view name() const override { return per_orientation_ ? "shape-context4" : "shape-context"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    constexpr int kRings = 3, kSectors = 12;
    constexpr double kInner = 2.0, kOuter = (kPatchSize - 1) / 2.0;  // patch pixels
    const int length = kRings * kSectors * (per_orientation_ ? 4 : 1);
    const double mid = (kPatchSize - 1) / 2.0;
    return describe_patches(image, features, length, true, [&](const cv::Mat& patch, auto& row) {
      // Canny on the unit-variance patch: its thresholds are in standard deviations
      // per pixel (x 32 for the 16-bit Sobel of the patch scaled by 8), so a I + b
      // gives the same edges.
      cv::Mat scaled, dx, dy, edges;
      patch.convertTo(scaled, CV_32F, 8.0);
      cv::Sobel(scaled, dx, CV_16S, 1, 0, 3);
      cv::Sobel(scaled, dy, CV_16S, 0, 1, 3);
      cv::Canny(dx, dy, edges, 0.25 * 32, 0.5 * 32, true);
      row.setZero();
      for (int v = 0; v < kPatchSize; ++v)
        for (int u = 0; u < kPatchSize; ++u) {
          if (!edges.at<uchar>(v, u)) continue;
          const double du = u - mid, dv = v - mid, r = std::hypot(du, dv);
          if (r < kInner || r > kOuter) continue;
          const int ring = std::min(kRings - 1, static_cast<int>(std::log(r / kInner) / std::log(kOuter / kInner) * kRings));
          double a = std::atan2(dv, du);
          if (a < 0) a += 2 * M_PI;
          const int sector = static_cast<int>(a / (2 * M_PI) * kSectors) % kSectors;
          const double gx = dx.at<short>(v, u), gy = dy.at<short>(v, u);
          int bin = ring * kSectors + sector;
          if (per_orientation_) {
            double e = std::atan2(gy, gx);  // edge normal, modulo pi: 0, 45, 90, 135 deg
            if (e < 0) e += M_PI;
            bin += kRings * kSectors * (static_cast<int>(std::lround(e / (M_PI / 4))) % 4);
          }
          row(bin) += static_cast<float>(std::hypot(gx, gy));
        }
      return unit_normalise(row);
    });
  }

 private:
  bool per_orientation_;
};

}  // namespace

std::unique_ptr<DescriptorExtractor> make_shape_context_descriptor(bool per_orientation) {
  return std::make_unique<ShapeContext>(per_orientation);
}

}  // namespace mrnav::reg
