#pragma once
// Colour images from OpenCV and RGB -> HSV conversion (thesis 4.2.1,
// preprocessing: hue separates a stained or coloured object from its
// background independently of the illumination level).
//
// The planes are ColorImage (color_image.hpp).
//
// HSV follows OpenCV's definitions (cv::cvtColor, COLOR_RGB2HSV on float
// data) with R, G, B in [0, 1]:
//   V = max(R, G, B)                                     in [0, 1]
//   S = (V - min(R, G, B)) / V, 0 when V = 0             in [0, 1]
//   H = 60 (G - B) / (V - min)        when V = R
//       120 + 60 (B - R) / (V - min)  when V = G
//       240 + 60 (R - G) / (V - min)  when V = B, plus 360 when negative,
//       0 for grey pixels (S = 0)                         in [0, 360) degrees
// (8-bit OpenCV output would halve H to 0..180 and stretch S, V to 0..255;
// mrnav keeps the float ranges above for every input depth.)

#include "classify/color_image.hpp"
#include "core/opencv_adapt.hpp"

namespace mrnav::classify {

enum class ChannelOrder { kRgb, kBgr };  // kBgr: as cv::imread delivers colour images

// A 3-channel 8-bit, 16-bit or float image to R, G, B planes in [0, 1]
// (8-bit / 255, 16-bit / 65535, float as given). The planes' pixel size is the
// image's pixel width on image_plane_geometry (1 mm when unknown). Throws mrnav::Error(kInvalidInput) for an empty
// image, another channel count or depth, or float values outside [0, 1].
ColorImage color_image_from_mat(const Image2D& image, ChannelOrder order);

// R, G, B planes in [0, 1] to an 8-bit BGR image (for PNG and video output; rounded, saturated).
Image2D color_image_to_bgr8(const ColorImage& rgb);

// Per-pixel RGB -> HSV with the definitions above (through cv::cvtColor).
// Throws mrnav::Error(kInvalidInput) for planes of different dims or more than one slice.
ColorImage rgb_to_hsv(const ColorImage& rgb);

}  // namespace mrnav::classify
