// GLOH (Mikolajczyk & Schmid, PAMI 2005; thesis 5.1.4): SIFT on a log-polar grid.
#include <array>
#include <cmath>

#include "core/error.hpp"
#include "register/gloh_pca.hpp"
#include "register/region_descriptors.hpp"

namespace mrnav::reg {

Eigen::VectorXf gloh272(const cv::Mat& patch) {
  constexpr int kOrientations = 16;
  constexpr double kR1 = 6, kR2 = 11, kR3 = 15;  // the paper's radii on a 41-px patch
  const double mid = (kPatchSize - 1) / 2.0;
  const double weight_sigma = kR3;  // wide Gaussian: the outer ring keeps most of its weight
  Eigen::VectorXf h = Eigen::VectorXf::Zero(kGlohRawLength);
  for (int v = 1; v < kPatchSize - 1; ++v)
    for (int u = 1; u < kPatchSize - 1; ++u) {
      const double du = u - mid, dv = v - mid, r = std::hypot(du, dv);
      if (r > kR3) continue;
      const double gx = patch.at<float>(v, u + 1) - patch.at<float>(v, u - 1);
      const double gy = patch.at<float>(v + 1, u) - patch.at<float>(v - 1, u);
      const double mag = std::hypot(gx, gy) * std::exp(-r * r / (2 * weight_sigma * weight_sigma));
      if (mag == 0) continue;
      int sector = 0;
      if (r >= kR1) {
        double a = std::atan2(dv, du);
        if (a < 0) a += 2 * M_PI;
        sector = 1 + (r >= kR2 ? 8 : 0) + static_cast<int>(a / (2 * M_PI) * 8) % 8;
      }
      // Orientation by linear interpolation between the two nearest of 16 bins.
      double o = std::atan2(gy, gx);
      if (o < 0) o += 2 * M_PI;
      const double ob = o / (2 * M_PI) * kOrientations;
      const int o0 = static_cast<int>(std::floor(ob)) % kOrientations;
      const double w1 = ob - std::floor(ob);
      h(sector * kOrientations + o0) += static_cast<float>(mag * (1 - w1));
      h(sector * kOrientations + (o0 + 1) % kOrientations) += static_cast<float>(mag * w1);
    }
  // SIFT's illumination normalisation: unit norm, clip at 0.2, unit norm.
  const float n = h.norm();
  if (!(n > 0)) return h;
  h /= n;
  h = h.cwiseMin(0.2f);
  const float n2 = h.norm();
  if (n2 > 0) h /= n2;
  return h;
}

namespace {

class GlohDescriptor final : public DescriptorExtractor {
 public:
  explicit GlohDescriptor(bool project) : project_(project) {}
  std::string_view name() const override { return project_ ? "gloh" : "gloh272"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    const GlohPca& pca = gloh_pca();
    if (project_ && !pca.valid())
      throw Error(ErrorCode::kUnavailable, "gloh: no PCA basis in this build (run `mrnav register-learn-gloh`), use gloh272");
    return describe_patches(image, features, project_ ? kGlohLength : kGlohRawLength, true, [&](const cv::Mat& p, auto& row) {
      const Eigen::VectorXf raw = gloh272(p);
      if (!(raw.squaredNorm() > 0)) return false;
      if (!project_) {
        row = raw.transpose();
        return true;
      }
      row = (pca.basis.transpose() * (raw - pca.mean)).transpose();
      return unit_normalise(row);
    });
  }

 private:
  bool project_;
};

}  // namespace

std::unique_ptr<DescriptorExtractor> make_gloh_descriptor(bool project_to_128) { return std::make_unique<GlohDescriptor>(project_to_128); }

}  // namespace mrnav::reg
