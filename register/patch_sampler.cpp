#include "register/patch_sampler.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace mrnav::reg {
namespace {

// The feature's shape with unit determinant: maps the normalised frame to the image.
Eigen::Matrix2d normalised_shape_root(const Feature& f) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(f.shape);
  Eigen::Vector2d ev = es.eigenvalues().cwiseMax(1e-12);
  Eigen::Matrix2d root = es.eigenvectors() * ev.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
  const double det = root.determinant();
  return det > 0 ? Eigen::Matrix2d(root / std::sqrt(det)) : Eigen::Matrix2d::Identity();
}

// The patch's linear frame (unit step): patch axes -> image directions, with the
// patch x axis along the image direction angle_rad.
Eigen::Matrix2d patch_frame(const Feature& f, double angle_rad) {
  const Eigen::Matrix2d ln = normalised_shape_root(f);
  const Eigen::Vector2d dir = ln.inverse() * Eigen::Vector2d(std::cos(angle_rad), std::sin(angle_rad));
  const double a = std::atan2(dir.y(), dir.x());
  Eigen::Matrix2d rot;
  rot << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return ln * rot;
}

}  // namespace

PatchSampler::PatchSampler(const cv::Mat& image) {
  cv::Mat base;
  image.convertTo(base, CV_32F);
  levels_.push_back(base);
  while (levels_.back().cols >= 32 && levels_.back().rows >= 32 && levels_.size() < 8) {
    cv::Mat down;
    cv::pyrDown(levels_.back(), down);
    levels_.push_back(down);
  }
}

cv::Mat PatchSampler::sample(const Feature& f, double angle_rad, double radius_in_scales, int size) const {
  const double radius_px = radius_in_scales * f.scale_px;
  const double step_px = 2.0 * radius_px / size;  // image pixels per patch pixel
  const int level = std::clamp(static_cast<int>(std::floor(std::log2(std::max(step_px, 1.0)))), 0,
                               static_cast<int>(levels_.size()) - 1);
  const double k = std::ldexp(1.0, level);
  // patch (u, v) -> image p = c + step * frame * (u - mid, v - mid) -> level (p + 0.5) / k - 0.5
  const Eigen::Matrix2d lin = patch_frame(f, angle_rad) * (step_px / k);
  const double mid = (size - 1) / 2.0;
  const Eigen::Vector2d c = (f.position_px + Eigen::Vector2d(0.5, 0.5)) / k - Eigen::Vector2d(0.5, 0.5);
  const Eigen::Vector2d t = c - lin * Eigen::Vector2d(mid, mid);
  cv::Matx23d m(lin(0, 0), lin(0, 1), t.x(), lin(1, 0), lin(1, 1), t.y());
  cv::Mat patch;
  cv::warpAffine(levels_[static_cast<std::size_t>(level)], patch, m, cv::Size(size, size),
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
  return patch;
}

Features assign_orientations(const PatchSampler& sampler, const Features& features) {
  constexpr int kSize = 33;
  constexpr int kBins = 36;
  // The histogram window: Gaussian of 1.5 sigma, sampled out to 3 x 1.5 sigma (Lowe).
  constexpr double kRadiusInScales = 4.5;
  const double weight_sigma = kSize / 6.0;  // 1.5 sigma in patch pixels
  Features out;
  out.reserve(features.size() * 5 / 4);
  for (const Feature& f : features) {
    if (f.has_orientation()) {
      out.push_back(f);
      continue;
    }
    const cv::Mat p = sampler.sample(f, 0.0, kRadiusInScales, kSize);
    const Eigen::Matrix2d frame = patch_frame(f, 0.0);
    double hist[kBins] = {};
    const double mid = (kSize - 1) / 2.0;
    for (int v = 1; v < kSize - 1; ++v)
      for (int u = 1; u < kSize - 1; ++u) {
        const double du = u - mid, dv = v - mid;
        const double r2 = du * du + dv * dv;
        if (r2 > mid * mid) continue;
        const double gx = p.at<float>(v, u + 1) - p.at<float>(v, u - 1);
        const double gy = p.at<float>(v + 1, u) - p.at<float>(v - 1, u);
        const double mag = std::hypot(gx, gy);
        if (mag == 0) continue;
        double ang = std::atan2(gy, gx);
        if (ang < 0) ang += 2 * M_PI;
        const int bin = static_cast<int>(std::lround(ang / (2 * M_PI) * kBins)) % kBins;
        hist[bin] += mag * std::exp(-r2 / (2 * weight_sigma * weight_sigma));
      }
    double smooth[kBins];
    for (int i = 0; i < kBins; ++i)
      smooth[i] = (hist[(i + kBins - 2) % kBins] + hist[(i + 2) % kBins]) / 16.0 +
                  (hist[(i + kBins - 1) % kBins] + hist[(i + 1) % kBins]) * 4.0 / 16.0 + hist[i] * 6.0 / 16.0;
    const double peak = *std::max_element(smooth, smooth + kBins);
    if (peak <= 0) continue;  // a flat neighbourhood has no orientation and is no feature
    for (int i = 0; i < kBins; ++i) {
      const double l = smooth[(i + kBins - 1) % kBins], c = smooth[i], r = smooth[(i + 1) % kBins];
      if (c < 0.8 * peak || c <= l || c <= r) continue;
      const double offset = 0.5 * (l - r) / (l - 2 * c + r);
      // The peak direction, from the patch's (shape-normalised) axes back to the image frame.
      Feature g = f;
      const double a = (i + offset) * 2 * M_PI / kBins;
      const Eigen::Vector2d d = frame * Eigen::Vector2d(std::cos(a), std::sin(a));
      g.orientation_rad = std::atan2(d.y(), d.x());
      out.push_back(g);
    }
  }
  return out;
}

}  // namespace mrnav::reg
