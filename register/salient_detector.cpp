// Salient regions (Kadir & Brady 2001; thesis 5.1.3): entropy over scale with
// the inter-scale saliency weight, isotropic (circles; the affine search of
// Kadir et al. 2004 costs a further 2-D search per centre).
#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "register/region_detectors.hpp"

namespace mrnav::reg {
namespace {

class SalientDetector final : public Detector {
 public:
  explicit SalientDetector(const DetectorOptions& o) : o_(o) {}
  std::string_view name() const override { return "salient"; }

  Features detect(const cv::Mat& image) const override {
    if (image.empty() || image.type() != CV_8UC1)
      throw Error(ErrorCode::kInvalidInput, "salient detector: expects a non-empty 8-bit single-channel image");
    constexpr int kBins = 16;  // Kadir & Brady's grey-level histogram
    constexpr int kMinRadius = 3;
    const int max_radius = std::clamp(std::min(image.cols, image.rows) / 8, kMinRadius + 2, 32);
    const int step = std::max(2, std::min(image.cols, image.rows) / 256);  // grid of centres
    cv::Mat smooth;
    cv::GaussianBlur(image, smooth, cv::Size(), 1.0);
    // The histogram bins spread over the image's own grey range, so that scaling the
    // intensities leaves the binned image (and every entropy) as it is.
    double lo = 0, hi = 0;
    cv::minMaxLoc(smooth, &lo, &hi);
    cv::Mat bins(smooth.size(), CV_8U);
    const double span = std::max(1.0, hi - lo + 1e-9);
    for (int y = 0; y < smooth.rows; ++y)
      for (int x = 0; x < smooth.cols; ++x)
        bins.at<uchar>(y, x) = static_cast<uchar>(std::min(kBins - 1, static_cast<int>((smooth.at<uchar>(y, x) - lo) * kBins / span)));
    // Rings: pixel offsets with round(|d|) == r, so that disc(r) = disc(r - 1) + ring(r).
    std::vector<std::vector<cv::Point>> rings(static_cast<std::size_t>(max_radius + 1));
    for (int dy = -max_radius; dy <= max_radius; ++dy)
      for (int dx = -max_radius; dx <= max_radius; ++dx) {
        const int r = static_cast<int>(std::lround(std::hypot(dx, dy)));
        if (r <= max_radius) rings[static_cast<std::size_t>(r)].emplace_back(dx, dy);
      }
    const int max_count = (2 * max_radius + 1) * (2 * max_radius + 1);
    std::vector<double> clogc(static_cast<std::size_t>(max_count + 1), 0.0);
    for (int c = 1; c <= max_count; ++c) clogc[static_cast<std::size_t>(c)] = c * std::log(static_cast<double>(c));

    struct Candidate {
      double saliency;
      int x, y, r;
    };
    std::vector<Candidate> candidates;
    std::vector<double> entropy(static_cast<std::size_t>(max_radius + 1));
    std::vector<std::array<double, kBins>> pdf(static_cast<std::size_t>(max_radius + 1));
    for (int y = max_radius; y < image.rows - max_radius; y += step)
      for (int x = max_radius; x < image.cols - max_radius; x += step) {
        std::array<int, kBins> count{};
        int n = 0;
        double s = 0;  // sum c log c
        for (int r = 0; r <= max_radius; ++r) {
          for (const auto& d : rings[static_cast<std::size_t>(r)]) {
            int& c = count[bins.at<uchar>(y + d.y, x + d.x)];
            s -= clogc[static_cast<std::size_t>(c)];
            ++c;
            s += clogc[static_cast<std::size_t>(c)];
          }
          n += static_cast<int>(rings[static_cast<std::size_t>(r)].size());
          entropy[static_cast<std::size_t>(r)] = std::log(static_cast<double>(n)) - s / n;
          for (int b = 0; b < kBins; ++b) pdf[static_cast<std::size_t>(r)][static_cast<std::size_t>(b)] = static_cast<double>(count[b]) / n;
        }
        for (int r = kMinRadius; r < max_radius; ++r) {
          const double h = entropy[static_cast<std::size_t>(r)];
          if (!(h > entropy[static_cast<std::size_t>(r - 1)] && h >= entropy[static_cast<std::size_t>(r + 1)])) continue;
          // |dp/ds| by the central difference: the histogram's change across the peak scale.
          double change = 0;
          for (int b = 0; b < kBins; ++b)
            change += 0.5 * std::abs(pdf[static_cast<std::size_t>(r + 1)][static_cast<std::size_t>(b)] -
                                     pdf[static_cast<std::size_t>(r - 1)][static_cast<std::size_t>(b)]);
          const double w = static_cast<double>(r) * r / (2.0 * r - 1.0) * change;
          if (h * w > 0) candidates.push_back({h * w, x, y, r});
        }
      }
    // Greedy clustering in (x, y, s): the most salient candidate of each neighbourhood.
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.saliency > b.saliency; });
    // Kept features are bucketed in cells of max_radius / 2 (the largest sigma, hence
    // the largest suppression distance): a candidate looks at the 3 x 3 cells around it.
    const int cell = std::max(1, max_radius / 2);
    const int gx = image.cols / cell + 1, gy = image.rows / cell + 1;
    std::vector<std::vector<int>> grid(static_cast<std::size_t>(gx * gy));
    Features kept;
    for (const Candidate& c : candidates) {
      const double sigma = 0.5 * c.r;  // a disc of radius R has the second moment (R/2)^2 I
      if (sigma < o_.min_scale_px) continue;
      const int cx = c.x / cell, cy = c.y / cell;
      bool near = false;
      for (int y = std::max(0, cy - 1); y <= std::min(gy - 1, cy + 1) && !near; ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(gx - 1, cx + 1) && !near; ++x)
          for (int k : grid[static_cast<std::size_t>(y * gx + x)]) {
            const Feature& f = kept[static_cast<std::size_t>(k)];
            if ((f.position_px - Eigen::Vector2d(c.x, c.y)).norm() < std::max(f.scale_px, sigma) &&
                std::abs(std::log(f.scale_px / sigma)) < std::log(1.5)) {
              near = true;
              break;
            }
          }
      if (near) continue;
      grid[static_cast<std::size_t>(cy * gx + cx)].push_back(static_cast<int>(kept.size()));
      kept.push_back(Feature::circle(c.x, c.y, sigma, c.saliency));
      if (static_cast<int>(kept.size()) >= o_.max_features) break;
    }
    return kept;
  }

 private:
  DetectorOptions o_;
};

}  // namespace

std::unique_ptr<Detector> make_salient_detector(const DetectorOptions& options) { return std::make_unique<SalientDetector>(options); }

}  // namespace mrnav::reg
