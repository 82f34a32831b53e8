#pragma once
// Fused views of a registered pair in the base frame (thesis 5.1.7):
// colour-channel fusion (base in red, target in green: agreement shows
// yellow) and a checkerboard of alternating tiles.

#include <Eigen/Core>

#include "core/opencv_adapt.hpp"

namespace mrnav::reg {

// The target resampled onto the base grid (bilinear), CV_32F, and the mask
// (CV_8U 255) of base pixels the target covers.
cv::Mat warp_to_base(const cv::Mat& target_f32, const Eigen::Matrix3d& T_base_target, cv::Size base_size, cv::Mat* coverage = nullptr);

// Both inputs CV_32F in [0, 1]; CV_8UC3 (BGR, for imwrite).
cv::Mat colour_fusion(const cv::Mat& base_f32, const cv::Mat& warped_target_f32, const cv::Mat& coverage);
// Multiresolution fusion (thesis 5.1.7): Laplacian pyramids of both, the larger
// magnitude coefficient kept at each level, the coarsest levels averaged; outside
// the target's coverage the base alone. CV_8U, one monochrome fused scan.
cv::Mat pyramid_fusion(const cv::Mat& base_f32, const cv::Mat& warped_target_f32, const cv::Mat& coverage, int levels = 5);
// CV_8U: base and warped target in alternating tiles where the target covers the base.
cv::Mat checkerboard(const cv::Mat& base_f32, const cv::Mat& warped_target_f32, const cv::Mat& coverage, int tile_px = 32);

}  // namespace mrnav::reg
