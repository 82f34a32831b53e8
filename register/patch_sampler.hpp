#pragma once
// Samples a feature's neighbourhood as a small square patch, normalised for
// the feature's scale, affine shape and orientation, from a Gaussian pyramid
// so that large features are not aliased. Orientation assignment and the NCC
// descriptor share it.

#include <vector>

#include "core/opencv_adapt.hpp"
#include "register/feature.hpp"

namespace mrnav::reg {

class PatchSampler {
 public:
  // image: one channel, any depth (kept as CV_32F).
  explicit PatchSampler(const cv::Mat& image);
  // A size x size CV_32F patch covering +-radius_in_scales * scale_px around
  // the feature, along its shape, rotated by `angle_rad` (an image-frame angle;
  // 0 samples the unrotated neighbourhood).
  cv::Mat sample(const Feature& feature, double angle_rad, double radius_in_scales, int size) const;

 private:
  std::vector<cv::Mat> levels_;  // level k is the image reduced by 2^k
};

// Sets the SIFT dominant orientation (thesis 5.1.4: 36-bin histogram of
// Gaussian-weighted gradients, every peak above 80 % of the highest gives a
// feature) on features that have none; features with one are kept as they are.
Features assign_orientations(const PatchSampler& sampler, const Features& features);

}  // namespace mrnav::reg
