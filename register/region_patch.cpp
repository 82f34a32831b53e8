// The normalised patch shared by the region descriptors, and the inverted-contrast copies.
#include <opencv2/core.hpp>

#include "register/region_descriptors.hpp"

namespace mrnav::reg {
namespace {

// The inscribed disc: statistics over it do not change when the patch rotates.
const cv::Mat& disc_mask() {
  static const cv::Mat mask = [] {
    cv::Mat m(kPatchSize, kPatchSize, CV_8U);
    const double c = (kPatchSize - 1) / 2.0;
    for (int v = 0; v < kPatchSize; ++v)
      for (int u = 0; u < kPatchSize; ++u) m.at<uchar>(v, u) = (u - c) * (u - c) + (v - c) * (v - c) <= c * c ? 1 : 0;
    return m;
  }();
  return mask;
}

class InvertedCopies final : public DescriptorExtractor {
 public:
  explicit InvertedCopies(std::unique_ptr<DescriptorExtractor> inner)
      : inner_(std::move(inner)), name_(std::string(inner_->name()) + "+inverted") {}
  std::string_view name() const override { return name_; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    Features direct = features, inverted = features;
    // What the region gives in a modality of opposite contrast: gradients turn by pi.
    for (Feature& f : inverted)
      if (f.has_orientation()) f.orientation_rad = wrap(f.orientation_rad + M_PI);
    cv::Mat negative;
    cv::bitwise_not(image, negative);  // 255 - I for CV_8U
    const DescriptorMatrix a = inner_->compute(image, direct);
    const DescriptorMatrix b = inner_->compute(negative, inverted);
    DescriptorMatrix out(a.rows() + b.rows(), a.cols());
    if (a.rows() > 0) out.topRows(a.rows()) = a;
    if (b.rows() > 0) out.bottomRows(b.rows()) = b;
    features = std::move(direct);
    features.insert(features.end(), inverted.begin(), inverted.end());
    return out;
  }

 private:
  static double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }
  std::unique_ptr<DescriptorExtractor> inner_;
  std::string name_;
};

}  // namespace

bool normalised_patch(const PatchSampler& sampler, const Feature& f, double angle_rad, cv::Mat& patch) {
  patch = sampler.sample(f, angle_rad, kPatchRadiusInScales, kPatchSize);
  cv::Scalar mean, dev;
  cv::meanStdDev(patch, mean, dev, disc_mask());
  if (dev[0] <= 1e-6) return false;
  patch = (patch - mean[0]) / dev[0];
  return true;
}

std::unique_ptr<DescriptorExtractor> make_inverted_copies(std::unique_ptr<DescriptorExtractor> inner) {
  return std::make_unique<InvertedCopies>(std::move(inner));
}

}  // namespace mrnav::reg
