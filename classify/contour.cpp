#include "classify/contour.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace mrnav::classify {

std::vector<Eigen::Vector2d> outer_boundary(const Component& component, const VolumeGeometry& geometry) {
  const auto& d = geometry.dims;
  if (d[2] != 1) throw Error(ErrorCode::kInvalidInput, "contour: outer boundaries are defined on 2D (one-slice) images");
  if (component.runs.empty()) return {};
  std::size_t x0 = d[0], y0 = d[1], x1 = 0, y1 = 0;
  for (const VoxelRun& r : component.runs) {
    const std::size_t y = r.start / d[0], x = r.start % d[0];
    x0 = std::min(x0, x);
    x1 = std::max(x1, x + r.length - 1);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  // The component alone in a patch with a one-pixel margin.
  cv::Mat patch = cv::Mat::zeros(static_cast<int>(y1 - y0 + 3), static_cast<int>(x1 - x0 + 3), CV_8U);
  for (const VoxelRun& r : component.runs) {
    const std::size_t y = r.start / d[0], x = r.start % d[0];
    std::uint8_t* row = patch.ptr<std::uint8_t>(static_cast<int>(y - y0 + 1));
    std::fill(row + (x - x0 + 1), row + (x - x0 + 1 + r.length), 1);
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(patch, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) return {};
  // A 4-connected component is one 8-connected region: one outer contour; take the longest to be safe.
  const auto& c = *std::max_element(contours.begin(), contours.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); });
  std::vector<Eigen::Vector2d> out;
  out.reserve(c.size());
  for (const cv::Point& p : c) out.emplace_back(double(p.x) - 1.0 + double(x0), double(p.y) - 1.0 + double(y0));
  return out;
}

double bending_energy_per_length(const Component& component, const VolumeGeometry& geometry, double smoothing) {
  if (!(smoothing > 0.0)) throw Error(ErrorCode::kInvalidInput, "bending energy: smoothing must be > 0");
  const double sigma_px = smoothing * std::sqrt(std::sqrt(static_cast<double>(component.voxel_count) / std::numbers::pi));
  const std::vector<Eigen::Vector2d> chain = outer_boundary(component, geometry);
  if (chain.size() < 3) return 0.0;
  const double sx = geometry.spacing_m[0], sy = geometry.spacing_m[1];
  std::vector<Eigen::Vector2d> p;
  for (const auto& q : chain) p.emplace_back(q.x() * sx, q.y() * sy);
  // Equal arc-length resampling of the closed polygon.
  const std::size_t m = p.size();
  std::vector<double> cum(m + 1, 0.0);
  for (std::size_t i = 0; i < m; ++i) cum[i + 1] = cum[i] + (p[(i + 1) % m] - p[i]).norm();
  const double length = cum[m];
  const double h = 0.25 * std::min(sx, sy);
  const std::size_t n = std::max<std::size_t>(8, static_cast<std::size_t>(std::llround(length / h)));
  const double step = length / static_cast<double>(n);
  std::vector<Eigen::Vector2d> res(n);
  std::size_t seg = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) * step;
    while (seg + 1 < m && cum[seg + 1] <= s) ++seg;
    const double t = cum[seg + 1] > cum[seg] ? (s - cum[seg]) / (cum[seg + 1] - cum[seg]) : 0.0;
    res[i] = p[seg] + t * (p[(seg + 1) % m] - p[seg]);
  }
  // Circular Gaussian smoothing along the arc.
  const double sigma_samples = sigma_px * std::min(sx, sy) / step;
  const auto half = static_cast<std::ptrdiff_t>(std::ceil(4.0 * sigma_samples));
  std::vector<double> kernel(static_cast<std::size_t>(2 * half + 1));
  double ksum = 0.0;
  for (std::ptrdiff_t k = -half; k <= half; ++k) {
    ksum += kernel[static_cast<std::size_t>(k + half)] = std::exp(-0.5 * double(k * k) / (sigma_samples * sigma_samples));
  }
  const auto N = static_cast<std::ptrdiff_t>(n);
  std::vector<Eigen::Vector2d> sm(n, Eigen::Vector2d::Zero());
  for (std::ptrdiff_t i = 0; i < N; ++i) {
    Eigen::Vector2d acc = Eigen::Vector2d::Zero();
    for (std::ptrdiff_t k = -half; k <= half; ++k) acc += kernel[static_cast<std::size_t>(k + half)] * res[static_cast<std::size_t>(((i + k) % N + N) % N)];
    sm[static_cast<std::size_t>(i)] = acc / ksum;
  }
  double energy = 0.0, arc = 0.0;
  for (std::ptrdiff_t i = 0; i < N; ++i) {
    const Eigen::Vector2d& a = sm[static_cast<std::size_t>((i - 1 + N) % N)];
    const Eigen::Vector2d& b = sm[static_cast<std::size_t>(i)];
    const Eigen::Vector2d& c = sm[static_cast<std::size_t>((i + 1) % N)];
    const Eigen::Vector2d d1 = (c - a) / (2.0 * step), d2 = (c - 2.0 * b + a) / (step * step);
    const double speed = d1.norm();
    if (speed <= 0.0) continue;
    const double kappa = (d1.x() * d2.y() - d1.y() * d2.x()) / (speed * speed * speed);
    energy += kappa * kappa * speed * step;
    arc += speed * step;
  }
  return arc > 0.0 ? energy / arc : 0.0;
}

}  // namespace mrnav::classify
