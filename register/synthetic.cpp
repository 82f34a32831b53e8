#include "register/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

// Inside a rounded rectangle of half sizes (a, b) whose corners are quarter
// ellipses covering `curvature` of each half side.
bool inside_rounded(double x, double y, double a, double b, double curvature) {
  x = std::abs(x);
  y = std::abs(y);
  if (x > a || y > b) return false;
  const double ca = curvature * a, cb = curvature * b;
  const double x0 = a - ca, y0 = b - cb;
  if (x <= x0 || y <= y0 || ca <= 0 || cb <= 0) return true;
  const double u = (x - x0) / ca, v = (y - y0) / cb;
  return u * u + v * v <= 1.0;
}

cv::Mat to_unit_range(const cv::Mat& m) {
  double lo = 0, hi = 0;
  cv::minMaxLoc(m, &lo, &hi);
  cv::Mat out;
  m.convertTo(out, CV_32F, hi > lo ? 1.0 / (hi - lo) : 1.0, hi > lo ? -lo / (hi - lo) : 0.0);
  return out;
}

}  // namespace

cv::Mat render_scene(const SceneOptions& o) {
  if (o.width_px < 16 || o.height_px < 16 || o.objects_per_side < 1)
    throw Error(ErrorCode::kInvalidInput, "render_scene: the scene needs 16x16 pixels and one object at least");
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  cv::Mat scene = cv::Mat::zeros(o.height_px, o.width_px, CV_32F);
  const double cw = static_cast<double>(o.width_px) / o.objects_per_side;
  const double ch = static_cast<double>(o.height_px) / o.objects_per_side;
  constexpr int kSuper = 4;
  for (int gy = 0; gy < o.objects_per_side; ++gy)
    for (int gx = 0; gx < o.objects_per_side; ++gx) {
      const double a = 0.5 * cw * (o.min_size + (o.max_size - o.min_size) * unit(rng));
      const double b = 0.5 * ch * (o.min_size + (o.max_size - o.min_size) * unit(rng));
      const double curvature = 0.95 * unit(rng);
      double intensity = 2.0 * unit(rng) - 1.0;
      if (std::abs(intensity) < 0.2) intensity = intensity < 0 ? -0.2 - 0.8 * unit(rng) : 0.2 + 0.8 * unit(rng);
      const double cx = (gx + 0.5 + o.jitter * (2 * unit(rng) - 1)) * cw;
      const double cy = (gy + 0.5 + o.jitter * (2 * unit(rng) - 1)) * ch;
      const int x0 = std::max(0, static_cast<int>(cx - a - 1)), x1 = std::min(o.width_px - 1, static_cast<int>(cx + a + 1));
      const int y0 = std::max(0, static_cast<int>(cy - b - 1)), y1 = std::min(o.height_px - 1, static_cast<int>(cy + b + 1));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          int hits = 0;
          for (int sy = 0; sy < kSuper; ++sy)
            for (int sx = 0; sx < kSuper; ++sx)
              hits += inside_rounded(x + (sx + 0.5) / kSuper - 0.5 - cx, y + (sy + 0.5) / kSuper - 0.5 - cy, a, b, curvature) ? 1 : 0;
          if (hits > 0) scene.at<float>(y, x) = static_cast<float>(intensity * hits / (kSuper * kSuper));
        }
    }
  return scene;
}

SyntheticPair make_synthetic_pair(const cv::Mat& scene, const Eigen::Matrix3d& T, int tw, int th, const ModalityEffects& e) {
  if (scene.type() != CV_32F) throw Error(ErrorCode::kInvalidInput, "make_synthetic_pair: the scene must be CV_32F");
  SyntheticPair pair;
  pair.T_base_target = T;
  pair.base = to_unit_range(scene);
  cv::Mat sample = scene * e.contrast;
  if (e.dilation_x_px > 0 || e.dilation_y_px > 0)
    cv::dilate(sample, sample, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * e.dilation_x_px + 1, 2 * e.dilation_y_px + 1)));
  cv::Mat target;
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = T(r, c);
  // target(x) = sample(T x): T maps the destination (target) to the source (scene).
  cv::warpPerspective(sample, target, m, cv::Size(tw, th), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, 0.0);
  if (e.ramp_intensity != 0.0) {
    for (int r = 0; r < th; ++r)
      for (int c = 0; c < tw; ++c)
        target.at<float>(r, c) += static_cast<float>(e.ramp_intensity * (th > 1 ? r / (th - 1.0) : 0.0) * (tw > 1 ? c / (tw - 1.0) : 0.0));
  }
  if (e.noise_sigma > 0) {
    std::mt19937 rng(e.noise_seed);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(e.noise_sigma));
    for (int r = 0; r < th; ++r)
      for (int c = 0; c < tw; ++c) target.at<float>(r, c) += noise(rng);
  }
  pair.target = to_unit_range(target);
  return pair;
}

}  // namespace mrnav::reg
