#include "classify/filters.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace mrnav::classify {
namespace {

std::size_t clamp_index(std::ptrdiff_t i, std::size_t n) {
  return static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(i, 0, static_cast<std::ptrdiff_t>(n) - 1));
}

// Convolves along one axis with a symmetric kernel (weights[0] at the centre).
void convolve_axis(const Volume<float>& in, Volume<float>& out, int axis, const std::vector<double>& weights) {
  const auto& d = in.dims();
  const std::size_t stride = axis == 0 ? 1 : axis == 1 ? d[0] : d[0] * d[1];
  const std::size_t n = d[static_cast<std::size_t>(axis)];
  const auto r = static_cast<std::ptrdiff_t>(weights.size()) - 1;
  const float* src = in.voxels().data();
  float* dst = out.voxels().data();
  for (std::size_t k = 0; k < d[2]; ++k) {
    for (std::size_t j = 0; j < d[1]; ++j) {
      for (std::size_t i = 0; i < d[0]; ++i) {
        const std::size_t base = in.linear_index(i, j, k);
        const std::size_t pos = axis == 0 ? i : axis == 1 ? j : k;
        const std::size_t line_start = base - pos * stride;
        double s = weights[0] * src[base];
        for (std::ptrdiff_t t = 1; t <= r; ++t) {
          const auto p = static_cast<std::ptrdiff_t>(pos);
          s += weights[static_cast<std::size_t>(t)] *
               (src[line_start + clamp_index(p - t, n) * stride] + src[line_start + clamp_index(p + t, n) * stride]);
        }
        dst[base] = static_cast<float>(s);
      }
    }
  }
}

std::vector<double> gaussian_weights(double sigma_voxels) {
  const auto radius = static_cast<std::size_t>(std::ceil(3.0 * sigma_voxels));
  std::vector<double> w(radius + 1);
  double sum = 0.0;
  for (std::size_t t = 0; t <= radius; ++t) {
    w[t] = std::exp(-0.5 * static_cast<double>(t * t) / (sigma_voxels * sigma_voxels));
    sum += t == 0 ? w[t] : 2.0 * w[t];
  }
  for (double& v : w) v /= sum;
  return w;
}

}  // namespace

Volume<float> gaussian_filter(const Volume<float>& image, double sigma_m) {
  Volume<float> a = image;
  if (!(sigma_m > 0.0)) return a;
  Volume<float> b = image;
  const int axes = image.dims()[2] > 1 ? 3 : 2;
  for (int axis = 0; axis < axes; ++axis) {
    if (image.dims()[static_cast<std::size_t>(axis)] < 2) continue;
    convolve_axis(a, b, axis, gaussian_weights(sigma_m / image.geometry().spacing_m[axis]));
    std::swap(a, b);
  }
  return a;
}

Volume<float> gaussian_filter_voxels(const Volume<float>& image, double sigma_voxels) {
  Volume<float> a = image;
  if (!(sigma_voxels > 0.0)) return a;
  const std::vector<double> half = gaussian_weights(sigma_voxels);
  const auto& d = image.dims();
  if (d[2] == 1 && d[0] >= 2 && d[1] >= 2) {
    // One slice: OpenCV's separable filter (SIMD, float accumulation) with the
    // same truncated kernel and replicated edges; the frame-rate path of SEM images.
    const auto r = static_cast<int>(half.size()) - 1;
    cv::Mat kernel(2 * r + 1, 1, CV_32F);
    for (int t = -r; t <= r; ++t) kernel.at<float>(t + r) = static_cast<float>(half[static_cast<std::size_t>(std::abs(t))]);
    const cv::Mat src(static_cast<int>(d[1]), static_cast<int>(d[0]), CV_32F, const_cast<float*>(image.voxels().data()));
    cv::Mat dst(static_cast<int>(d[1]), static_cast<int>(d[0]), CV_32F, a.voxels().data());
    cv::sepFilter2D(src, dst, CV_32F, kernel, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
    return a;
  }
  Volume<float> b = image;
  const int axes = d[2] > 1 ? 3 : 2;
  for (int axis = 0; axis < axes; ++axis) {
    if (d[static_cast<std::size_t>(axis)] < 2) continue;
    convolve_axis(a, b, axis, half);
    std::swap(a, b);
  }
  return a;
}

Volume<float> median_filter(const Volume<float>& image, std::size_t radius_voxels) {
  Volume<float> out = image;
  if (radius_voxels == 0) return out;
  const auto& d = image.dims();
  const auto r = static_cast<std::ptrdiff_t>(radius_voxels);
  const std::ptrdiff_t rz = d[2] > 1 ? r : 0;
  std::vector<float> window;
  for (std::size_t k = 0; k < d[2]; ++k) {
    for (std::size_t j = 0; j < d[1]; ++j) {
      for (std::size_t i = 0; i < d[0]; ++i) {
        window.clear();
        for (std::ptrdiff_t dk = -rz; dk <= rz; ++dk) {
          for (std::ptrdiff_t dj = -r; dj <= r; ++dj) {
            for (std::ptrdiff_t di = -r; di <= r; ++di) {
              window.push_back(image(clamp_index(static_cast<std::ptrdiff_t>(i) + di, d[0]),
                                     clamp_index(static_cast<std::ptrdiff_t>(j) + dj, d[1]),
                                     clamp_index(static_cast<std::ptrdiff_t>(k) + dk, d[2])));
            }
          }
        }
        auto mid = window.begin() + static_cast<std::ptrdiff_t>(window.size() / 2);
        std::nth_element(window.begin(), mid, window.end());
        out(i, j, k) = *mid;
      }
    }
  }
  return out;
}

}  // namespace mrnav::classify
