// Intensity-based regions (Tuytelaars & Van Gool 2000; thesis 5.1.3, fig. 5.5).
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "register/region_detectors.hpp"

namespace mrnav::reg {

bool region_feature(const cv::Mat& mask, const cv::Rect& roi, Feature& out) {
  const cv::Moments m = cv::moments(mask, true);
  if (m.m00 < 8) return false;
  const double cx = m.m10 / m.m00, cy = m.m01 / m.m00;
  Eigen::Matrix2d cov;
  cov << m.mu20 / m.m00, m.mu11 / m.m00, m.mu11 / m.m00, m.mu02 / m.m00;
  const double det = cov.determinant();
  if (!(det > 0)) return false;
  out.position_px = {roi.x + cx, roi.y + cy};
  out.shape = cov;
  out.scale_px = std::sqrt(std::sqrt(det));
  return true;
}

namespace {

class IbrDetector final : public Detector {
 public:
  explicit IbrDetector(const DetectorOptions& o) : o_(o) {}
  std::string_view name() const override { return "ibr"; }

  // The regions of the extrema of `smooth` in windows of (2 radius + 1)^2, appended to `out`.
  static void regions_at_scale(const cv::Mat& smooth, int extremum_radius, Features& out) {
    constexpr int kRays = 32;
    constexpr double kMinContrast = 0.5;  // grey levels above (below) its window's mean: not a plateau
    constexpr double kD = 2.0;            // f's regulariser (grey levels): no division by a flat start
    const int window = 2 * extremum_radius + 1;
    cv::Mat maxf, minf, meanf;
    cv::dilate(smooth, maxf, cv::Mat::ones(window, window, CV_8U));
    cv::erode(smooth, minf, cv::Mat::ones(window, window, CV_8U));
    cv::blur(smooth, meanf, cv::Size(window, window));
    const double t_max = std::max(8.0, std::min(smooth.cols, smooth.rows) / 6.0);
    auto at = [&](double x, double y) {
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      const double fx = x - x0, fy = y - y0;
      const float* r0 = smooth.ptr<float>(y0);
      const float* r1 = smooth.ptr<float>(std::min(y0 + 1, smooth.rows - 1));
      const int x1 = std::min(x0 + 1, smooth.cols - 1);
      return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
    };
    for (int y = extremum_radius; y < smooth.rows - extremum_radius; ++y)
      for (int x = extremum_radius; x < smooth.cols - extremum_radius; ++x) {
        const float v = smooth.at<float>(y, x);
        const bool is_max = v >= maxf.at<float>(y, x), is_min = v <= minf.at<float>(y, x);
        if (is_max == is_min) continue;  // neither, or a flat window
        if (std::abs(v - meanf.at<float>(y, x)) < kMinContrast) continue;
        std::vector<cv::Point> border;
        double strength = 0;
        int clipped = 0;
        for (int k = 0; k < kRays; ++k) {
          const double a = 2 * M_PI * k / kRays, dx = std::cos(a), dy = std::sin(a);
          double sum = 0, best_f = -1, best_t = 0;
          bool left = false;
          for (int t = 1; t <= static_cast<int>(t_max); ++t) {
            const double px = x + t * dx, py = y + t * dy;
            if (px < 0 || py < 0 || px > smooth.cols - 1 || py > smooth.rows - 1) {
              left = true;
              break;
            }
            const double d = std::abs(at(px, py) - v);
            sum += d;
            const double f = d / std::max(sum / t, kD);
            if (t >= 2 && f > best_f) {
              best_f = f;
              best_t = t;
            }
          }
          if (left) ++clipped;
          if (best_f < 0) {
            best_t = 1;
            best_f = 0;
          }
          strength += best_f;
          border.emplace_back(static_cast<int>(std::lround(x + best_t * dx)), static_cast<int>(std::lround(y + best_t * dy)));
        }
        if (clipped > kRays / 4) continue;  // the region runs out of the image
        const cv::Rect box = cv::boundingRect(border);
        cv::Mat mask = cv::Mat::zeros(box.height + 1, box.width + 1, CV_8U);
        std::vector<cv::Point> local;
        for (const auto& p : border) local.emplace_back(p.x - box.x, p.y - box.y);
        cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{local}, cv::Scalar(1));
        Feature f;
        if (!region_feature(mask, box, f)) continue;
        f.response = strength / kRays;
        out.push_back(f);
      }
  }

  Features detect(const cv::Mat& image) const override {
    if (image.empty() || image.type() != CV_8UC1)
      throw Error(ErrorCode::kInvalidInput, "ibr detector: expects a non-empty 8-bit single-channel image");
    // Extrema in scale space (Tuytelaars & Van Gool; thesis 5.1.3): the image smoothed at
    // sigma 1.5, 3, 6, ... while the extremum window (about 5.3 sigma wide) fits 8 times
    // into the image. A coarse extremum is a blob's centre where fine texture on top of it
    // makes many small extrema; each casts its rays on its own smoothed image.
    cv::Mat image_f;
    image.convertTo(image_f, CV_32F);
    Features out;
    const auto window_radius = [](double sigma) { return static_cast<int>(std::lround(8.0 / 3.0 * sigma)); };  // 4 at 1.5
    for (double sigma = 1.5;; sigma *= 2) {  // the finest scale always
      cv::Mat smooth;
      cv::GaussianBlur(image_f, smooth, cv::Size(), sigma);
      regions_at_scale(smooth, window_radius(sigma), out);
      if (2 * window_radius(2 * sigma) + 1 > std::min(image.cols, image.rows) / 8) break;
    }
    // Strongest first, then the regions of extrema whose border coincides with a kept one are dropped.
    std::sort(out.begin(), out.end(), [](const Feature& a, const Feature& b) { return a.response > b.response; });
    Features kept;
    for (const Feature& f : out) {
      if (f.scale_px < o_.min_scale_px) continue;
      const bool dup = std::any_of(kept.begin(), kept.end(), [&](const Feature& k) {
        return (k.position_px - f.position_px).norm() < 0.25 * k.scale_px && std::abs(std::log(k.scale_px / f.scale_px)) < 0.1;
      });
      if (dup) continue;
      kept.push_back(f);
      if (static_cast<int>(kept.size()) >= o_.max_features) break;
    }
    return kept;
  }

 private:
  DetectorOptions o_;
};

}  // namespace

std::unique_ptr<Detector> make_ibr_detector(const DetectorOptions& options) { return std::make_unique<IbrDetector>(options); }

}  // namespace mrnav::reg
