#include "classify/edges.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace mrnav::classify {

Mask canny_edges(const Volume<float>& image, const CannyOptions& o) {
  if (image.voxels().empty()) throw Error(ErrorCode::kInvalidInput, "Canny: empty image");
  if (!(o.low >= 0.0 && o.high >= o.low)) throw Error(ErrorCode::kInvalidInput, "Canny: need 0 <= low <= high");
  for (float v : image.voxels()) {
    if (!std::isfinite(v)) throw Error(ErrorCode::kInvalidInput, "Canny: the image holds a non-finite value");
  }
  const auto& d = image.dims();
  Mask out(image.geometry(), 0);
  const int rows = static_cast<int>(d[1]), cols = static_cast<int>(d[0]);
  for (std::size_t k = 0; k < d[2]; ++k) {
    const cv::Mat slice(rows, cols, CV_32F, const_cast<float*>(image.slice_data(k)));
    cv::Mat gx, gy;
    cv::Sobel(slice, gx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(slice, gy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    // cv::Canny takes 16-bit derivatives: one common scale maps the largest to
    // 2^14, the thresholds follow it (quantisation 2^-14 of the largest gradient).
    double mx = 0.0, my = 0.0;
    cv::minMaxLoc(cv::abs(gx), nullptr, &mx);
    cv::minMaxLoc(cv::abs(gy), nullptr, &my);
    const double largest = std::max(mx, my);
    if (largest <= 0.0) continue;  // a flat slice has no edges
    const double scale = 16384.0 / largest;
    cv::Mat dx, dy, edges;
    gx.convertTo(dx, CV_16S, scale);
    gy.convertTo(dy, CV_16S, scale);
    cv::Canny(dx, dy, edges, o.low * scale, o.high * scale, o.l2_gradient);
    std::uint8_t* m = out.slice_data(k);
    for (int y = 0; y < rows; ++y) {
      const std::uint8_t* e = edges.ptr<std::uint8_t>(y);
      for (int x = 0; x < cols; ++x) m[static_cast<std::size_t>(y) * d[0] + static_cast<std::size_t>(x)] = e[x] ? 1 : 0;
    }
  }
  return out;
}

}  // namespace mrnav::classify
