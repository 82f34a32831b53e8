#pragma once
// The detector/descriptor evaluation protocol of Mikolajczyk et al. (IJCV 2005;
// thesis 7.3.1): with a known transform, two regions correspond when the
// overlap error of their ellipses (one mapped by the local affine approximation
// of the transform) is below 50 % after both are scaled so that the base
// region has a radius of 30 px. Repeatability = correspondences / the smaller
// feature count in the common part; matching score = correct matches / the same;
// recall vs 1 - precision (eq. 7.4/7.5) over the distance-ratio threshold.

#include <Eigen/Core>
#include <vector>

#include "register/feature.hpp"
#include "register/matching.hpp"
#include "register/transfer_error.hpp"

namespace mrnav::reg {

struct OverlapOptions {
  double max_overlap_error = 0.5;
  double normalised_radius_px = 30.0;
  // Regions are measured at this many scale units (3 sigma: the region a SIFT-like
  // descriptor is computed over is about this size; the normalisation makes the
  // choice matter only through the relative size of the two ellipses).
  double region_in_scales = 3.0;
};

// 1 - |A n B| / |A u B| for ellipses {x : (x - ca)^T Sa^-1 (x - ca) <= 1} (shapes
// in pixels^2, same frame), after scaling both about their centres by the factor
// that gives A the normalised radius. Numerical, on a 100 x 100 grid over the union's box.
// Matching score and recall count a correct match once per position on each side.
double ellipse_overlap_error(const Eigen::Vector2d& ca, const Eigen::Matrix2d& sa, const Eigen::Vector2d& cb,
                             const Eigen::Matrix2d& sb, double normalised_radius_px = 30.0);

struct RepeatabilityResult {
  int base_in_common = 0;    // base features whose centre maps into the target
  int target_in_common = 0;  // target features whose centre maps into the base
  int correspondences = 0;   // one-to-one, overlap error below the maximum
  double repeatability = 0;  // correspondences / min(base_in_common, target_in_common)
};

// T_base_target maps target pixels to base pixels (the ground truth).
RepeatabilityResult repeatability(const Features& base, const Features& target, const Eigen::Matrix3d& T_base_target,
                                  ImageSize base_size, ImageSize target_size, const OverlapOptions& options = {});

// Whether a match joins corresponding regions.
bool is_correct_match(const Match& m, const Features& base, const Features& target, const Eigen::Matrix3d& T_base_target,
                      const OverlapOptions& options = {});

struct MatchingScore {
  int correct = 0;
  int matches = 0;
  double score = 0;  // correct / min(features in common)
};
MatchingScore matching_score(const std::vector<Match>& matches, const Features& base, const Features& target,
                             const Eigen::Matrix3d& T_base_target, ImageSize base_size, ImageSize target_size,
                             const OverlapOptions& options = {});

struct RecallPrecisionPoint {
  double ratio_threshold = 0;
  double recall = 0;              // correct matches / correspondences (eq. 7.4)
  double one_minus_precision = 0; // false / all matches (eq. 7.5)
};
// `matches` unfiltered (ratio 1): each threshold keeps those with ratio < threshold.
std::vector<RecallPrecisionPoint> recall_precision(const std::vector<Match>& matches, const Features& base, const Features& target,
                                                   const Eigen::Matrix3d& T_base_target, int correspondences,
                                                   const std::vector<double>& ratio_thresholds, const OverlapOptions& options = {});

}  // namespace mrnav::reg
