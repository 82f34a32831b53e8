#pragma once
// Canny edges (thesis 4.2.2, edge-based segmentation) through OpenCV, on
// float images without an 8-bit detour: the gradient is OpenCV's 3x3 Sobel
// derivative of the image values, so the thresholds are in image units per
// pixel times the Sobel gain of 4 (a step of height h gives a gradient of
// magnitude 4h on both sides of it). Hysteresis: pixels above `high` start
// edges, pixels above `low` connected to them continue them. A volume is
// processed slice by slice in-plane.

#include "classify/connected_components.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

struct CannyOptions {
  double low = 0.0;
  double high = 0.0;
  bool l2_gradient = true;  // |g| = sqrt(gx^2 + gy^2); false: |gx| + |gy| (OpenCV's default)
};

// A mask with 1 on edge pixels. Throws mrnav::Error(kInvalidInput) for an
// empty image, non-finite values, or thresholds with low < 0 or high < low.
Mask canny_edges(const Volume<float>& image, const CannyOptions& options);

}  // namespace mrnav::classify
