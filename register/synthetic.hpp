#pragma once
// Synthetic image pairs of thesis 7.2.3: rounded rectangles (width, height,
// curvature 0 % = rectangle .. 100 % = ellipse, intensity in [-1, 1] on a zero
// background) on an equidistant grid, and the modality transforms of fig. 7.11
// (intensity ramp eq. 7.6, grey-level dilation, contrast scaling/inversion,
// noise) applied to the target of a pair with a known geometric transform.

#include <Eigen/Core>

#include "core/opencv_adapt.hpp"

namespace mrnav::reg {

struct SceneOptions {
  int width_px = 512;
  int height_px = 512;
  int objects_per_side = 14;   // 196 objects, the thesis shows 200
  double min_size = 0.3;       // object width/height as a fraction of the grid cell
  double max_size = 0.9;
  double jitter = 0.1;         // random offset of each object in its cell (fraction); 0 = the exact grid
  unsigned seed = 1;
};

// The scene, CV_32F: background 0, objects of intensity in [-1, 1] (|i| >= 0.2),
// anti-aliased by 4 x 4 supersampling.
cv::Mat render_scene(const SceneOptions& options);

struct ModalityEffects {
  double contrast = 1.0;        // object intensities multiplied by this (negative: inverted)
  int dilation_x_px = 0;        // half-widths of the rectangular grey-level dilation
  int dilation_y_px = 0;
  double ramp_intensity = 0.0;  // i_R of eq. 7.6, added as i_R v v^T with v = (0 .. 1)
  double noise_sigma = 0.0;     // additive Gaussian noise, in scene intensity units
  unsigned noise_seed = 2;
};

struct SyntheticPair {
  cv::Mat base;    // CV_32F in [0, 1]
  cv::Mat target;  // CV_32F in [0, 1]
  Eigen::Matrix3d T_base_target = Eigen::Matrix3d::Identity();  // the truth
};

// base = the scene; target(x) = effects(scene)(T x) on a target_width x
// target_height grid: contrast and dilation act on the scene (the sample),
// ramp and noise on the target's own pixels (the sensor); both images are then
// mapped to [0, 1] by their min and max (thesis: "mapped to the positive range").
SyntheticPair make_synthetic_pair(const cv::Mat& scene, const Eigen::Matrix3d& T_base_target, int target_width_px,
                                  int target_height_px, const ModalityEffects& effects);

}  // namespace mrnav::reg
