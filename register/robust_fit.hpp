#pragma once
// Robust model fitting on matched feature positions: RANSAC (inlier count),
// MSAC (truncated squared error) and MLESAC (Gaussian-inlier / uniform-outlier
// likelihood with the mixing weight by EM), then a least-squares refit on the
// consensus set. No consistent set large enough is a reported failure, never
// a transform.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "register/transform_model.hpp"

namespace mrnav::reg {

enum class RobustMethod { kRansac, kMsac, kMlesac };
std::string_view to_string(RobustMethod method);
RobustMethod parse_robust_method(std::string_view name);

struct RobustFitOptions {
  ModelKind model = ModelKind::kSra;
  RobustMethod method = RobustMethod::kMsac;
  double threshold_px = 3.0;   // inlier: transfer error |T(target) - base| below this
  int max_iterations = 10000;
  double confidence = 0.999;   // adaptive stop: P(an all-inlier sample was drawn)
  // Fewest distinct inliers (positions, not duplicated orientations) for success;
  // a random consensus this large is improbable (see docs/register.md).
  int min_inliers = 10;
  // The base extent of the inliers must span at least this many pixels in
  // both directions of their spread (a cluster in one spot fixes no scale).
  double min_spread_px = 10.0;
  // s_x, s_y (or the linear part's singular values) outside [1/max, max] are refused.
  double max_scale_ratio = 50.0;
  // Second stage: the consensus set is fitted again, robustly, at this fraction
  // of the threshold, and the transform comes from the tighter set. Two nearly
  // tied consistent sets (true matches at ~0.7 px, a biased set gathering near
  // misses at 2-3 px: seen on Oxford graf 1-3) are told apart this way. 0 disables.
  double fine_threshold_fraction = 0.5;
  double outlier_area_px2 = 0.0;  // MLESAC outlier density 1/area; 0 = the base extent of the points
  unsigned seed = 1;
};

struct RobustFitResult {
  bool found = false;
  std::string failure;  // why not, when !found
  Eigen::Matrix3d T_base_target = Eigen::Matrix3d::Identity();
  std::vector<int> inliers;       // indices into the input correspondences
  int distinct_inliers = 0;
  double rms_residual_px = 0.0;   // of the inliers, after the refit
  int iterations = 0;
};

RobustFitResult fit_robust(const Points& target, const Points& base, const RobustFitOptions& options = {});

}  // namespace mrnav::reg
