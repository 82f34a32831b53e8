#include "register/descriptors.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>

#include "core/error.hpp"
#include "core/text.hpp"
#include "register/patch_sampler.hpp"
#include "register/region_descriptors.hpp"
#include "register/surf.hpp"

namespace mrnav::reg {
namespace {

// OpenCV's SIFT reads the pyramid level from KeyPoint::octave (octave | layer << 8,
// sigma = 1.6 * 2^(octave + layer / 3)); pack it from the feature's scale so that
// features of any detector are described from the right level.
int packed_octave(double sigma, int max_octave) {
  const double l = std::log2(std::max(sigma, 1e-3) / 1.6);
  int octave = static_cast<int>(std::floor(l));
  int layer = static_cast<int>(std::lround(3.0 * (l - octave)));
  if (layer == 3) {
    ++octave;
    layer = 0;
  }
  if (octave > max_octave) {
    octave = max_octave;
    layer = 2;
  }
  if (octave < -1) {
    octave = -1;
    layer = 0;
  }
  return (octave & 255) | (layer << 8);
}

class SiftDescriptor final : public DescriptorExtractor {
 public:
  std::string_view name() const override { return "sift"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    std::vector<cv::KeyPoint> kps;
    kps.reserve(features.size());
    // The coarsest octave keeps at least 16 pixels across.
    const int max_octave = std::max(0, static_cast<int>(std::floor(std::log2(std::min(image.cols, image.rows) / 16.0))));
    for (std::size_t i = 0; i < features.size(); ++i) {
      const Feature& f = features[i];
      double deg = f.orientation_rad * 180.0 / M_PI;
      deg = std::fmod(deg + 720.0, 360.0);
      cv::KeyPoint k(static_cast<float>(f.position_px.x()), static_cast<float>(f.position_px.y()),
                     static_cast<float>(2.0 * f.scale_px), static_cast<float>(deg), static_cast<float>(f.response),
                     packed_octave(f.scale_px, max_octave), static_cast<int>(i));
      kps.push_back(k);
    }
    cv::Mat desc;
    if (!kps.empty()) cv::SIFT::create()->compute(image, kps, desc);
    Features kept;
    DescriptorMatrix out(static_cast<Eigen::Index>(kps.size()), 128);
    for (std::size_t r = 0; r < kps.size(); ++r) {
      kept.push_back(features[static_cast<std::size_t>(kps[r].class_id)]);
      const float* d = desc.ptr<float>(static_cast<int>(r));
      // Unit norm: the Euclidean ratio test then compares like with like.
      double n = 0;
      for (int c = 0; c < 128; ++c) n += d[c] * d[c];
      const float inv = n > 0 ? static_cast<float>(1.0 / std::sqrt(n)) : 0.0f;
      for (int c = 0; c < 128; ++c) out(static_cast<Eigen::Index>(r), c) = d[c] * inv;
    }
    features = std::move(kept);
    return out;
  }
};

class NccDescriptor final : public DescriptorExtractor {
 public:
  std::string_view name() const override { return "ncc"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    constexpr int kSize = 15;
    const PatchSampler sampler(image);
    Features kept;
    DescriptorMatrix out(static_cast<Eigen::Index>(features.size()), kSize * kSize);
    Eigen::Index row = 0;
    for (const Feature& f : features) {
      const cv::Mat p = sampler.sample(f, f.orientation_rad, 5.0, kSize);
      cv::Scalar mean, dev;
      cv::meanStdDev(p, mean, dev);
      if (dev[0] <= 1e-6) continue;  // a flat patch correlates with nothing
      const double scale = 1.0 / (dev[0] * kSize);
      for (int v = 0; v < kSize; ++v)
        for (int u = 0; u < kSize; ++u) out(row, v * kSize + u) = static_cast<float>((p.at<float>(v, u) - mean[0]) * scale);
      kept.push_back(f);
      ++row;
    }
    out.conservativeResize(row, kSize * kSize);
    features = std::move(kept);
    return out;
  }
};

}  // namespace

DescribedFeatures sift_detect_and_describe(const cv::Mat& image, int max_features, double min_scale_px) {
  if (image.empty() || image.type() != CV_8UC1)
    throw Error(ErrorCode::kInvalidInput, "sift detector: expects a non-empty 8-bit single-channel image");
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  cv::SIFT::create(max_features)->detectAndCompute(image, cv::noArray(), kps, desc);
  DescribedFeatures out;
  out.descriptors.resize(static_cast<Eigen::Index>(kps.size()), 128);
  Eigen::Index row = 0;
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const auto& k = kps[i];
    if (k.size / 2.0 < min_scale_px) continue;
    Feature f = Feature::circle(k.pt.x, k.pt.y, k.size / 2.0, k.response);  // OpenCV's size is 2 sigma
    f.orientation_rad = k.angle * M_PI / 180.0;
    out.features.push_back(f);
    const float* d = desc.ptr<float>(static_cast<int>(i));
    double n = 0;
    for (int c = 0; c < 128; ++c) n += d[c] * d[c];
    const float inv = n > 0 ? static_cast<float>(1.0 / std::sqrt(n)) : 0.0f;
    for (int c = 0; c < 128; ++c) out.descriptors(row, c) = d[c] * inv;
    ++row;
  }
  out.descriptors.conservativeResize(row, 128);
  return out;
}

std::vector<std::string> descriptor_names() {
  return {"sift",   "surf64",    "surf128", "ncc",    "gloh",   "gloh272", "shape-context", "shape-context4",
          "spin",   "steerable", "complex", "moments", "generalized-moments"};
}

std::unique_ptr<DescriptorExtractor> make_descriptor(std::string_view name) {
  constexpr std::string_view kInverted = "+inverted";
  if (name.size() > kInverted.size() && name.substr(name.size() - kInverted.size()) == kInverted)
    return make_inverted_copies(make_descriptor(name.substr(0, name.size() - kInverted.size())));
  if (name == "gloh") return make_gloh_descriptor(true);
  if (name == "gloh272") return make_gloh_descriptor(false);
  if (name == "shape-context") return make_shape_context_descriptor(false);
  if (name == "shape-context4") return make_shape_context_descriptor(true);
  if (name == "spin") return make_spin_image_descriptor();
  if (name == "steerable") return make_steerable_descriptor();
  if (name == "complex") return make_complex_filter_descriptor();
  if (name == "moments") return make_moment_invariant_descriptor();
  if (name == "generalized-moments") return make_generalized_moment_descriptor();
  if (name == "sift") return std::make_unique<SiftDescriptor>();
  if (name == "ncc") return std::make_unique<NccDescriptor>();
  if (name == "surf64" || name == "surf") return make_surf_descriptor(false);
  if (name == "surf128") return make_surf_descriptor(true);
  const std::string known = join(descriptor_names(), ", ");
  throw Error(ErrorCode::kInvalidInput, "unknown descriptor '" + std::string(name) + "' (known: " + known + ", each also as NAME+inverted)");
}

}  // namespace mrnav::reg
