#pragma once
// The detector-combination selection of thesis 5.2.2 and the evaluation of
// ch. 7 on a user's own image pairs with known transforms:
//  1. every candidate detector's inter-modal repeatability on every pair (fig. 7.8);
//  2. detectors outside [min, max] features per megapixel are dropped;
//  3. the rest ranked by mean repeatability; 2-combinations of the top ones
//     ranked by  (rep_a + rep_b) / 2 * (1 - inter-detector repeatability), the
//     second factor the dissimilarity: two detectors that find the same regions
//     add nothing to each other's union (eq. 5.15);
//  4. matching scores of the best combinations (and of the best single
//     detector) with the chosen descriptor; the highest mean matching score wins
//     (total correct matches break ties);
//  5. for the winner: matching score / correct matches per descriptor (7.9/7.10),
//     recall vs 1-precision with and without the prior windows (7.17-7.23),
//     e_rms after the features and after MI, NMI, CC refinement (7.24).
// Per-pair work runs in parallel; every number is a function of the inputs
// and the seed alone (the random detector's, RANSAC's), whatever the thread count.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "register/repeatability.hpp"

namespace mrnav::reg {

struct StudyPair {
  std::string name;
  cv::Mat base_f32, target_f32;  // any range; prepared as register_images does
  Eigen::Matrix3d T_base_target = Eigen::Matrix3d::Identity();  // truth: target pixels -> base pixels
};

struct StudyOptions {
  std::vector<std::string> detectors;  // empty: every built-in detector but "random"
  std::string descriptor = "sift";     // for the selection (step 4)
  std::vector<std::string> descriptors = {"sift", "gloh", "surf64", "shape-context", "ncc", "spin", "steerable", "complex", "moments"};
  double min_features_per_mpx = 10, max_features_per_mpx = 20000;
  int max_features = 4000;        // per detector and image, as `mrnav register`
  int combination_candidates = 4; // top detectors whose pairs are formed
  int matched_combinations = 3;   // best-ranked pairs whose matching score is computed
  bool evaluate = true;           // step 5
  unsigned seed = 1;
  int threads = 0;                // 0: hardware concurrency
};

struct DetectorStudy {
  std::string name;
  std::vector<double> repeatability;      // per pair
  std::vector<double> features_per_mpx;   // per pair, mean of base and target
  double mean_repeatability = 0, mean_features_per_mpx = 0;
  bool kept = false;                      // inside the density window
};

struct CombinationStudy {
  std::vector<std::string> detectors;
  double inter_repeatability = 0;  // mean over pairs and both images
  double rank_score = 0;
  bool matched = false;
  std::vector<double> matching_score;  // per pair (when matched)
  std::vector<int> correct_matches;
  double mean_matching_score = 0;
  int total_correct = 0;
};

struct DescriptorStudy {
  std::string name;
  std::vector<double> matching_score;
  std::vector<int> correct_matches;
  double mean_matching_score = 0;
  int total_correct = 0;
};

struct RecallCurve {
  std::string label;
  std::vector<RecallPrecisionPoint> points;  // mean over pairs at each ratio threshold
};

struct ErmsStudy {
  std::vector<double> feature, mi, nmi, cc;  // per pair, px; +inf where no registration was found
};

struct StudyResult {
  std::vector<std::string> pair_names;
  std::vector<DetectorStudy> detectors;       // in the order given
  std::vector<std::string> ranking;           // kept detectors, best first
  std::vector<CombinationStudy> combinations; // ranked
  std::vector<std::string> chosen;            // the selected detector union
  std::string descriptor;
  std::vector<DescriptorStudy> descriptors;   // on the chosen union
  std::vector<RecallCurve> recall;            // without / with the prior windows
  ErmsStudy erms;
};

// Throws mrnav::Error kInvalidInput for no pairs, no detector left in the window.
StudyResult run_study(const std::vector<StudyPair>& pairs, const StudyOptions& options);

// The synthetic pairs of thesis 7.2.3 (rotated, scaled, shifted target with the
// modality effects of fig. 7.11), `count` of them from `seed`.
std::vector<StudyPair> synthetic_study_pairs(int count, unsigned seed, int size_px = 400);

}  // namespace mrnav::reg
