#pragma once
// The registration of thesis fig. 5.1: features in both scans, matching,
// prior-knowledge windows, robust fitting of the model, area-based refinement.
// Detector profiles are tried in ranked order until one yields enough
// consistent matches (automatic profile selection, 5.2.2).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "register/area_refine.hpp"
#include "register/detectors.hpp"
#include "register/matching.hpp"
#include "register/prior_window.hpp"
#include "register/robust_fit.hpp"
#include "register/scan.hpp"

namespace mrnav::reg {

struct RegistrationOptions {
  // Each profile is a union of detectors (eq. 5.15); tried in order, the first
  // reaching fit.min_inliers wins (at most all profiles: i_max = their count).
  std::vector<std::vector<std::string>> detector_profiles = {{"sift"}};
  std::string descriptor = "sift";
  DetectorOptions detection;
  MatchOptions matching;
  PriorWindow prior;
  RobustFitOptions fit;
  bool refine = true;
  AreaRefineOptions refinement;
  bool level_afm = true;  // row-median alignment and the eq. 7.1 ground for AFM scans
};

// The profiles `mrnav register --detectors auto` tries, best first.
std::vector<std::vector<std::string>> ranked_detector_profiles();

struct StageTimings {
  double preprocess_s = 0, detect_s = 0, describe_s = 0, match_s = 0, fit_s = 0, refine_s = 0, total_s = 0;
};

struct InlierPair {
  Eigen::Vector2d target_px;
  Eigen::Vector2d base_px;
};

struct RegistrationResult {
  bool found = false;
  std::string failure;  // why no registration, when !found
  ModelKind model = ModelKind::kSra;
  Eigen::Matrix3d T_base_target = Eigen::Matrix3d::Identity();  // final: target pixels -> base pixels
  Eigen::Matrix3d T_feature = Eigen::Matrix3d::Identity();      // after the feature step
  std::vector<InlierPair> inliers;  // may repeat a position (a feature with several orientations)
  std::vector<InlierPair> rejected;  // the other matches in the prior window: not consistent with the fit
  int distinct_inliers = 0;         // inliers at distinct positions
  double e_consistency_px = 0.0;  // rms |T(target) - base| of the inliers under the final T
  std::string profile;            // the detectors that succeeded, joined by '+'
  int profiles_tried = 0;
  int base_features = 0, target_features = 0, matches = 0, matches_after_prior = 0;
  AreaRefineResult refinement;
  StageTimings timings;
};

// An image prepared for registration: CV_8U for the features, CV_32F in [0, 1]
// for the area step (robust 0.5 % / 99.5 % range). Throws kInvalidInput for a
// constant image (no structure to register), naming `what`.
struct PreparedImage {
  cv::Mat u8;
  cv::Mat f32;
};
PreparedImage prepare_image(const cv::Mat& values_f32, const std::string& what);

// Two images (any CV_32F range).
RegistrationResult register_images(const cv::Mat& base_f32, const cv::Mat& target_f32, const RegistrationOptions& options);
// Two scans: AFM ones levelled first (options.level_afm).
RegistrationResult register_scans(const Scan& base, const Scan& target, const RegistrationOptions& options);
// The levelled values register_scans uses for an AFM scan (others unchanged).
cv::Mat levelled_values(const Scan& scan, bool level_afm);

}  // namespace mrnav::reg
