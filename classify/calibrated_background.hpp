#pragma once
// Segmentation against a calibration image of the empty scene (thesis
// 6.2.2): in a fixed setup with constant illumination, a background image
// (or the mean of n frames) is captured once; each frame is subtracted from
// it and the difference thresholded at a fixed level, only inside a region
// of interest: the inner part of the glass tube, so the shadows that passing
// objects cast on the tube walls are not segmented.
//
// The difference is made unit-free by the calibration's mean inside the ROI,
//   d = (B - F) / mean_roi(B),
// the object's attenuation as a share of the white background: the same
// threshold then holds for 8- and 16-bit frames, and a slow illumination
// drift of a few percent shifts d by only that share of the background.

#include <array>
#include <cstddef>

#include "classify/connected_components.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

// A pixel rectangle of a 2D image, inclusive bounds.
struct PixelRect {
  std::size_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::size_t pixels() const { return (x1 - x0 + 1) * (y1 - y0 + 1); }
  std::array<int, 4> as_array() const;
};

// The lumen of a tube running along x through a calibration image: the
// longest band of rows whose mean (over the central 80 % of the columns) is
// at least 85 % of the brightest row's, shrunk by `margin_px` on both sides
// to skip the walls' shadows. All columns. Throws mrnav::Error(kInvalidInput)
// for a 3D image or when no band remains.
PixelRect find_tube_lumen(const Volume<float>& calibration, std::size_t margin_px);

class CalibratedBackground {
 public:
  // Throws kInvalidInput for a 3D or empty calibration, a ROI outside it, or a
  // calibration that is not brighter than zero inside the ROI.
  CalibratedBackground(Volume<float> calibration, PixelRect roi);

  const Volume<float>& calibration() const { return calibration_; }
  const PixelRect& roi() const { return roi_; }
  double level() const { return level_; }  // mean of the calibration inside the ROI

  // d at linear pixel index i (the frame's dims must match; unchecked).
  float difference(const Volume<float>& frame, std::size_t i) const {
    return (calibration_.voxels()[i] - frame.voxels()[i]) * inverse_level_;
  }
  // d of every pixel (0 outside the ROI), for display. Throws kInvalidInput for other dims.
  Volume<float> difference_image(const Volume<float>& frame) const;
  // 1 where d > threshold inside the ROI, one pass over the ROI's rows.
  // Throws kInvalidInput when the frame's dims differ from the calibration's.
  Mask threshold(const Volume<float>& frame, double threshold, std::size_t* foreground = nullptr) const;

 private:
  Volume<float> calibration_;
  PixelRect roi_;
  double level_ = 0.0;
  float inverse_level_ = 0.0f;
};

}  // namespace mrnav::classify
