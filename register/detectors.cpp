#include "register/detectors.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <random>

#include "core/error.hpp"
#include "core/text.hpp"
#include "register/region_detectors.hpp"
#include "register/surf.hpp"

#ifdef MRNAV_HAVE_VLFEAT
extern "C" {
#include <vl/covdet.h>
}
#endif

namespace mrnav::reg {

Feature Feature::circle(double x, double y, double sigma, double response) {
  Feature f;
  f.position_px = {x, y};
  f.scale_px = sigma;
  f.shape = Eigen::Matrix2d::Identity() * sigma * sigma;
  f.response = response;
  return f;
}

namespace {

void require_u8(const cv::Mat& image, std::string_view who) {
  if (image.empty() || image.type() != CV_8UC1)
    throw Error(ErrorCode::kInvalidInput, std::string(who) + " detector: expects a non-empty 8-bit single-channel image");
}

Features keep_strongest(Features f, const DetectorOptions& o) {
  f.erase(std::remove_if(f.begin(), f.end(), [&](const Feature& x) { return x.scale_px < o.min_scale_px; }), f.end());
  if (static_cast<int>(f.size()) > o.max_features) {
    std::nth_element(f.begin(), f.begin() + o.max_features, f.end(),
                     [](const Feature& a, const Feature& b) { return a.response > b.response; });
    f.resize(static_cast<std::size_t>(o.max_features));
  }
  return f;
}

class SiftDetector final : public Detector {
 public:
  explicit SiftDetector(const DetectorOptions& o) : o_(o) {}
  std::string_view name() const override { return "sift"; }
  Features detect(const cv::Mat& image) const override {
    require_u8(image, name());
    std::vector<cv::KeyPoint> kps;
    cv::SIFT::create(o_.max_features)->detect(image, kps);
    Features out;
    out.reserve(kps.size());
    for (const auto& k : kps) {
      Feature f = Feature::circle(k.pt.x, k.pt.y, k.size / 2.0, k.response);  // OpenCV's size is 2 sigma
      f.orientation_rad = k.angle * M_PI / 180.0;  // OpenCV: image coordinates, y down, degrees
      out.push_back(f);
    }
    return keep_strongest(std::move(out), o_);
  }

 private:
  DetectorOptions o_;
};

class MserDetector final : public Detector {
 public:
  explicit MserDetector(const DetectorOptions& o) : o_(o) {}
  std::string_view name() const override { return "mser"; }
  Features detect(const cv::Mat& image) const override {
    require_u8(image, name());
    const int area = image.rows * image.cols;
    auto mser = cv::MSER::create(5, 30, std::max(60, area / 10));
    std::vector<std::vector<cv::Point>> regions;
    std::vector<cv::Rect> boxes;
    mser->detectRegions(image, regions, boxes);
    Features out;
    for (const auto& region : regions) {
      if (region.size() < 10) continue;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& p : region) mean += Eigen::Vector2d(p.x, p.y);
      mean /= static_cast<double>(region.size());
      Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
      for (const auto& p : region) {
        const Eigen::Vector2d d = Eigen::Vector2d(p.x, p.y) - mean;
        cov += d * d.transpose();
      }
      cov /= static_cast<double>(region.size());
      const double det = cov.determinant();
      if (!(det > 0.0)) continue;
      // The region's ellipse is {d^T (4 cov)^-1 d <= 1}; one scale unit is half its
      // equivalent radius, so a descriptor window of 6 sigma covers 3x the region (Mikolajczyk).
      Feature f;
      f.position_px = mean;
      f.scale_px = std::sqrt(std::sqrt(det));
      f.shape = cov;
      // Larger stable regions first; MSER gives no strength of its own.
      f.response = static_cast<double>(region.size());
      out.push_back(f);
    }
    return keep_strongest(std::move(out), o_);
  }

 private:
  DetectorOptions o_;
};

class RandomDetector final : public Detector {
 public:
  explicit RandomDetector(const DetectorOptions& o) : o_(o) {}
  std::string_view name() const override { return "random"; }
  Features detect(const cv::Mat& image) const override {
    require_u8(image, name());
    std::mt19937 rng(o_.random_seed);
    const double max_sigma = std::max(2.0, std::min(image.cols, image.rows) / 24.0);
    std::uniform_real_distribution<double> log_sigma(std::log(1.6), std::log(max_sigma));
    Features out;
    for (int i = 0; i < o_.max_features; ++i) {
      const double sigma = std::exp(log_sigma(rng));
      const double margin = std::min(3.0 * sigma, std::min(image.cols, image.rows) / 4.0);
      std::uniform_real_distribution<double> x(margin, image.cols - 1 - margin), y(margin, image.rows - 1 - margin);
      out.push_back(Feature::circle(x(rng), y(rng), sigma, 1.0));
    }
    return out;
  }

 private:
  DetectorOptions o_;
};

#ifdef MRNAV_HAVE_VLFEAT
class CovdetDetector final : public Detector {
 public:
  CovdetDetector(std::string name, VlCovDetMethod method, bool affine, const DetectorOptions& o)
      : name_(std::move(name)), method_(method), affine_(affine), o_(o) {}
  std::string_view name() const override { return name_; }
  Features detect(const cv::Mat& image) const override {
    require_u8(image, name());
    cv::Mat f32;
    image.convertTo(f32, CV_32F, 1.0 / 255.0);
    if (!f32.isContinuous()) f32 = f32.clone();
    VlCovDet* det = vl_covdet_new(method_);
    if (det == nullptr) throw Error(ErrorCode::kInternal, name_ + ": vl_covdet_new failed");
    struct Guard {
      VlCovDet* d;
      ~Guard() { vl_covdet_delete(d); }
    } guard{det};
    vl_covdet_set_first_octave(det, 0);
    if (vl_covdet_put_image(det, f32.ptr<float>(), static_cast<vl_size>(f32.cols), static_cast<vl_size>(f32.rows)) != VL_ERR_OK)
      throw Error(ErrorCode::kInternal, name_ + ": vl_covdet_put_image failed");
    vl_covdet_detect(det);
    vl_covdet_drop_features_outside(det, 1.0);  // margin in units of the feature scale
    if (affine_) vl_covdet_extract_affine_shape(det);
    const vl_size n = vl_covdet_get_num_features(det);
    const auto* feats = static_cast<const VlCovDetFeature*>(vl_covdet_get_features(det));
    Features out;
    out.reserve(n);
    for (vl_size i = 0; i < n; ++i) {
      const VlFrameOrientedEllipse& fr = feats[i].frame;
      Eigen::Matrix2d a;
      a << fr.a11, fr.a12, fr.a21, fr.a22;  // maps the unit circle onto the feature's ellipse
      Feature f;
      f.position_px = {fr.x, fr.y};
      f.shape = a * a.transpose();
      f.scale_px = std::sqrt(std::abs(a.determinant()));
      f.response = std::abs(feats[i].peakScore);
      if (f.scale_px > 0 && std::isfinite(f.scale_px)) out.push_back(f);
    }
    return keep_strongest(std::move(out), o_);
  }

 private:
  std::string name_;
  VlCovDetMethod method_;
  bool affine_;
  DetectorOptions o_;
};
#endif

}  // namespace

std::vector<std::string> detector_names() {
  std::vector<std::string> names = {"sift", "surf", "mser", "ibr", "salient", "random"};
#ifdef MRNAV_HAVE_VLFEAT
  for (const char* n : {"hessian-laplace", "hesaff", "harris-laplace", "haraff"}) names.emplace_back(n);
#endif
  return names;
}

std::unique_ptr<Detector> make_detector(std::string_view name, const DetectorOptions& options) {
  if (name == "sift" || name == "dog") return std::make_unique<SiftDetector>(options);
  if (name == "mser") return std::make_unique<MserDetector>(options);
  if (name == "surf") return make_surf_detector(options);
  if (name == "random") return std::make_unique<RandomDetector>(options);
  if (name == "ibr") return make_ibr_detector(options);
  if (name == "salient") return make_salient_detector(options);
  const bool covdet = name == "hessian-laplace" || name == "hesaff" || name == "harris-laplace" || name == "haraff";
#ifdef MRNAV_HAVE_VLFEAT
  if (name == "hessian-laplace") return std::make_unique<CovdetDetector>("hessian-laplace", VL_COVDET_METHOD_HESSIAN_LAPLACE, false, options);
  if (name == "hesaff") return std::make_unique<CovdetDetector>("hesaff", VL_COVDET_METHOD_HESSIAN_LAPLACE, true, options);
  if (name == "harris-laplace") return std::make_unique<CovdetDetector>("harris-laplace", VL_COVDET_METHOD_HARRIS_LAPLACE, false, options);
  if (name == "haraff") return std::make_unique<CovdetDetector>("haraff", VL_COVDET_METHOD_HARRIS_LAPLACE, true, options);
#endif
  if (covdet) throw Error(ErrorCode::kUnavailable, "detector '" + std::string(name) + "' needs VLFeat (libvlfeat-dev), absent from this build");
  const std::string known = join(detector_names(), ", ");
  throw Error(ErrorCode::kInvalidInput, "unknown detector '" + std::string(name) + "' (known: " + known + ")");
}

Features detect_union(const std::vector<std::unique_ptr<Detector>>& detectors, const cv::Mat& image) {
  Features all;
  for (std::size_t i = 0; i < detectors.size(); ++i) {
    Features f = detectors[i]->detect(image);
    for (auto& x : f) x.detector = static_cast<int>(i);
    all.insert(all.end(), f.begin(), f.end());
  }
  return all;
}

}  // namespace mrnav::reg
