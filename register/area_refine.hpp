#pragma once
// Area-based refinement (thesis 5.1.6, 5.3.1, 7.3.4): maximise MI, NMI
// (eq. 5.14) or the correlation coefficient between the base and the
// transformed target over their overlap, by downhill simplex started at the
// feature-based transform, optionally with the penalties of fig. 5.16:
//   R1 inverted Gaussian around the start, R2 a flat zone with a soft border.
// Histograms are filled by linear splatting of the interpolated base
// intensities (a partial-volume-like estimate), so the cost is continuous in
// the parameters rather than piecewise constant.

#include <Eigen/Core>
#include <string>

#include "core/opencv_adapt.hpp"
#include "register/transform_model.hpp"

namespace mrnav::reg {

enum class SimilarityMeasure { kMi, kNmi, kCc };
std::string_view to_string(SimilarityMeasure m);
SimilarityMeasure parse_similarity(std::string_view name);

enum class Regularisation { kNone, kR1, kR2 };
std::string_view to_string(Regularisation r);
Regularisation parse_regularisation(std::string_view name);

struct AreaRefineOptions {
  SimilarityMeasure measure = SimilarityMeasure::kNmi;
  int bins = 32;
  int max_samples = 40000;       // target pixels on a regular grid
  double smooth_sigma_px = 1.0;  // Gaussian pre-smoothing of both images
  int max_evaluations = 800;
  double tolerance_px = 0.01;    // simplex size at convergence, as displacement at the target's radius
  double initial_step_px = 1.0;
  Regularisation regularisation = Regularisation::kNone;
  double regularisation_weight = 0.05;     // penalty height in units of the measure
  double regularisation_sigma_px = 10.0;   // R1 width; R2 border softness
  double regularisation_zone_px = 5.0;     // R2 flat half-width per parameter
  // A refined transform moving any target corner further than this from the
  // start is refused (the start is kept): the refinement polishes, it does not search.
  double max_shift_px = 15.0;
  double min_overlap_fraction = 0.05;  // of the target samples
};

struct AreaRefineResult {
  Eigen::Matrix3d T_base_target = Eigen::Matrix3d::Identity();
  bool improved = false;       // false: the start was kept
  std::string termination;     // Nelder-Mead's, or why the result was refused
  double initial_measure = 0.0;
  double final_measure = 0.0;
  int evaluations = 0;
  double overlap_fraction = 0.0;
};

// base_f32, target_f32: CV_32F single-channel images. Homographies are not refined
// (returned as they came, termination says so).
AreaRefineResult refine_area(const cv::Mat& base_f32, const cv::Mat& target_f32, ModelKind model,
                             const Eigen::Matrix3d& T_start, const AreaRefineOptions& options = {});

// The measure of T on the pair (same sampling as refine_area), for tests and reports.
double similarity_at(const cv::Mat& base_f32, const cv::Mat& target_f32, const Eigen::Matrix3d& T,
                     const AreaRefineOptions& options = {});

}  // namespace mrnav::reg
