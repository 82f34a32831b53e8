#include "tools/picture_orientation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace mrnav::tools {
namespace {

// The patient direction of an LPS vector: its largest component's letter, and the second one's
// when that is over a third of it (an oblique plane, as consoles write "LA").
std::string letters(const Eigen::Vector3d& d) {
  static const char* kPlus[] = {"L", "P", "S"};
  static const char* kMinus[] = {"R", "A", "I"};
  int a = 0, b = 1;
  for (int k = 0; k < 3; ++k)
    if (std::abs(d[k]) > std::abs(d[a])) a = k;
  b = a == 0 ? 1 : 0;
  for (int k = 0; k < 3; ++k)
    if (k != a && std::abs(d[k]) > std::abs(d[b])) b = k;
  std::string s = d[a] >= 0 ? kPlus[a] : kMinus[a];
  if (std::abs(d[b]) > std::abs(d[a]) / 3.0) s += d[b] >= 0 ? kPlus[b] : kMinus[b];
  return s;
}

int dominant(const Eigen::Vector3d& d) {
  int a = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(d[k]) > std::abs(d[a])) a = k;
  return a;
}

}  // namespace

PictureOrientation console_orientation(const VolumeGeometry& g) {
  const Eigen::Vector3d across = g.direction.col(0), down = g.direction.col(1);
  // The wanted direction of the picture's right edge and bottom edge, by the plane (its normal).
  Eigen::Vector3d right, bottom;
  switch (dominant(g.slice_normal())) {
    case 2:  // axial: L to the right, P at the bottom
      right = Eigen::Vector3d::UnitX(), bottom = Eigen::Vector3d::UnitY();
      break;
    case 1:  // coronal: L to the right, I at the bottom
      right = Eigen::Vector3d::UnitX(), bottom = -Eigen::Vector3d::UnitZ();
      break;
    default:  // sagittal: P to the right, I at the bottom
      right = Eigen::Vector3d::UnitY(), bottom = -Eigen::Vector3d::UnitZ();
      break;
  }
  PictureOrientation o;
  // Each picture axis is compared with the wanted direction of its own edge, or with the other
  // edge's when the plane is stored with its axes swapped.
  const bool swapped = std::abs(across.dot(right)) < std::abs(across.dot(bottom));
  o.flip_columns = across.dot(swapped ? bottom : right) < 0.0;
  o.flip_rows = down.dot(swapped ? right : bottom) < 0.0;
  const Eigen::Vector3d r = o.flip_columns ? -across : across, b = o.flip_rows ? -down : down;
  o.right = letters(r), o.left = letters(-r), o.bottom = letters(b), o.top = letters(-b);
  return o;
}

void orient(cv::Mat& picture, const PictureOrientation& o) {
  if (o.flip_columns && o.flip_rows) cv::flip(picture, picture, -1);
  else if (o.flip_columns) cv::flip(picture, picture, 1);
  else if (o.flip_rows) cv::flip(picture, picture, 0);
}

void draw_orientation_and_scale(cv::Mat& bgr, const PictureOrientation& o, double mm_per_px, int margin_px) {
  const cv::Scalar colour(0, 220, 255);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double size = 0.5;
  const auto put = [&](const std::string& text, cv::Point at) {
    int base = 0;
    const cv::Size t = cv::getTextSize(text, font, size, 1, &base);
    at.x = std::clamp(at.x - t.width / 2, 2, std::max(2, bgr.cols - t.width - 2));
    at.y = std::clamp(at.y + t.height / 2, t.height + 2, std::max(t.height + 2, bgr.rows - 2));
    cv::putText(bgr, text, at, font, size, colour, 1, cv::LINE_AA);
  };
  put(o.top, {bgr.cols / 2, 10 + margin_px});
  put(o.bottom, {bgr.cols / 2, bgr.rows - 10 - margin_px});
  put(o.left, {10, bgr.rows / 2});
  put(o.right, {bgr.cols - 10, bgr.rows / 2});
  draw_scale_bar(bgr, mm_per_px, margin_px);
}

std::string scale_bar_label(double bar_mm) {
  char label[32];
  if (bar_mm < 1e-3) std::snprintf(label, sizeof label, "%g nm", bar_mm * 1e6);
  else if (bar_mm < 1.0) std::snprintf(label, sizeof label, "%g um", bar_mm * 1e3);
  else std::snprintf(label, sizeof label, "%g mm", bar_mm);
  return label;
}

void draw_scale_bar(cv::Mat& bgr, double mm_per_px, int margin_px) {
  if (!(mm_per_px > 0.0) || !std::isfinite(mm_per_px)) return;
  const cv::Scalar colour(0, 220, 255);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // The longest of 1, 2, 5 x 10^n mm that fits in a fifth of the width.
  const double most_mm = 0.2 * bgr.cols * mm_per_px;
  double bar_mm = std::pow(10.0, std::floor(std::log10(most_mm)));
  for (const double f : {5.0, 2.0})
    if (bar_mm * f <= most_mm) {
      bar_mm *= f;
      break;
    }
  const int bar_px = static_cast<int>(std::lround(bar_mm / mm_per_px));
  const int y = bgr.rows - 12 - margin_px, x1 = bgr.cols - 14, x0 = x1 - bar_px;
  cv::line(bgr, {x0, y}, {x1, y}, colour, 2);
  const std::string label = scale_bar_label(bar_mm);
  int base = 0;
  const cv::Size t = cv::getTextSize(label, font, 0.4, 1, &base);
  cv::putText(bgr, label, {x1 - t.width, y - 5}, font, 0.4, colour, 1, cv::LINE_AA);
}

}  // namespace mrnav::tools
