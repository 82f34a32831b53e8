#include "classify/calibrated_background.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace mrnav::classify {

std::array<int, 4> PixelRect::as_array() const {
  return {static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1), static_cast<int>(y1)};
}

PixelRect find_tube_lumen(const Volume<float>& calibration, std::size_t margin_px) {
  const auto& d = calibration.dims();
  if (d[2] != 1 || d[0] == 0 || d[1] == 0) throw Error(ErrorCode::kInvalidInput, "tube lumen: needs a non-empty 2D calibration image");
  const std::size_t c0 = d[0] / 10, c1 = d[0] - d[0] / 10;
  std::vector<double> rows(d[1], 0.0);
  for (std::size_t y = 0; y < d[1]; ++y) {
    const float* row = calibration.slice_data(0) + y * d[0];
    double s = 0.0;
    for (std::size_t x = c0; x < c1; ++x) s += row[x];
    rows[y] = s / static_cast<double>(c1 - c0);
  }
  const double limit = 0.85 * *std::max_element(rows.begin(), rows.end());
  std::size_t best_start = 0, best_length = 0;
  for (std::size_t y = 0; y < d[1];) {
    if (rows[y] < limit) {
      ++y;
      continue;
    }
    std::size_t end = y;
    while (end < d[1] && rows[end] >= limit) ++end;
    if (end - y > best_length) {
      best_length = end - y;
      best_start = y;
    }
    y = end;
  }
  if (best_length <= 2 * margin_px) {
    throw Error(ErrorCode::kInvalidInput, "tube lumen: no bright band of rows wider than twice the margin (" + std::to_string(margin_px) +
                                              " px) in the calibration image");
  }
  return {0, best_start + margin_px, d[0] - 1, best_start + best_length - 1 - margin_px};
}

CalibratedBackground::CalibratedBackground(Volume<float> calibration, PixelRect roi)
    : calibration_(std::move(calibration)), roi_(roi) {
  const auto& d = calibration_.dims();
  if (d[2] != 1 || d[0] == 0 || d[1] == 0) throw Error(ErrorCode::kInvalidInput, "calibrated background: needs a non-empty 2D calibration image");
  if (roi_.x0 > roi_.x1 || roi_.y0 > roi_.y1 || roi_.x1 >= d[0] || roi_.y1 >= d[1]) {
    throw Error(ErrorCode::kInvalidInput, "calibrated background: the region of interest [" + std::to_string(roi_.x0) + ", " +
                                              std::to_string(roi_.y0) + ", " + std::to_string(roi_.x1) + ", " + std::to_string(roi_.y1) +
                                              "] lies outside the " + std::to_string(d[0]) + " x " + std::to_string(d[1]) + " calibration");
  }
  double s = 0.0;
  for (std::size_t y = roi_.y0; y <= roi_.y1; ++y) {
    const float* row = calibration_.slice_data(0) + y * d[0];
    for (std::size_t x = roi_.x0; x <= roi_.x1; ++x) s += row[x];
  }
  level_ = s / static_cast<double>(roi_.pixels());
  if (!(level_ > 0.0)) throw Error(ErrorCode::kInvalidInput, "calibrated background: the calibration is not brighter than 0 inside the ROI");
  inverse_level_ = static_cast<float>(1.0 / level_);
}

Volume<float> CalibratedBackground::difference_image(const Volume<float>& frame) const {
  if (frame.dims() != calibration_.dims()) throw Error(ErrorCode::kInvalidInput, "calibrated background: the frame's dims differ from the calibration's");
  Volume<float> out(frame.geometry(), 0.0f);
  const std::size_t nx = frame.dims()[0];
  for (std::size_t y = roi_.y0; y <= roi_.y1; ++y) {
    for (std::size_t x = roi_.x0; x <= roi_.x1; ++x) out.voxels()[y * nx + x] = difference(frame, y * nx + x);
  }
  return out;
}

Mask CalibratedBackground::threshold(const Volume<float>& frame, double threshold, std::size_t* foreground) const {
  if (frame.dims() != calibration_.dims()) {
    throw Error(ErrorCode::kInvalidInput, "calibrated background: the frame's dims (" + std::to_string(frame.dims()[0]) + " x " +
                                              std::to_string(frame.dims()[1]) + ") differ from the calibration's (" +
                                              std::to_string(calibration_.dims()[0]) + " x " + std::to_string(calibration_.dims()[1]) + ")");
  }
  Mask mask(frame.geometry(), 0);
  const std::size_t nx = frame.dims()[0];
  // B - F > t * level, without a division per pixel.
  const float cut = static_cast<float>(threshold * level_);
  std::size_t count = 0;
  for (std::size_t y = roi_.y0; y <= roi_.y1; ++y) {
    const float* b = calibration_.voxels().data() + y * nx;
    const float* f = frame.voxels().data() + y * nx;
    std::uint8_t* m = mask.voxels().data() + y * nx;
    for (std::size_t x = roi_.x0; x <= roi_.x1; ++x) {
      const std::uint8_t on = (b[x] - f[x]) > cut ? 1 : 0;
      m[x] = on;
      count += on;
    }
  }
  if (foreground) *foreground = count;
  return mask;
}

}  // namespace mrnav::classify
