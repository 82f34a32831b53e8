#include "mri/localizer_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace mrnav::mri {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

struct Matches {
  std::vector<Eigen::Vector3d> offsets_m;  // centroid - centre of each hit
  std::size_t listed = 0, false_detections = 0;
};

// Each listed capsule is hit by the nearest capsule detection within the radius; the capsule
// detections left over are false.
Matches match(const CapsuleLocalizer& localizer, const std::vector<LabelledVolume>& frames, double radius_m) {
  Matches m;
  for (const LabelledVolume& f : frames) {
    std::vector<CapsuleDetection> found;
    for (CapsuleDetection& d : localizer.localize(f.volume))
      if (d.object_class == "capsule") found.push_back(std::move(d));
    std::vector<bool> used(found.size(), false);
    for (const Eigen::Vector3d& c : f.capsule_centers_patient_m) {
      ++m.listed;
      std::size_t best = found.size();
      double best_d = radius_m;
      for (std::size_t i = 0; i < found.size(); ++i) {
        const double d = (found[i].centroid_patient_m - c).norm();
        if (!used[i] && d <= best_d) best = i, best_d = d;
      }
      if (best == found.size()) continue;
      used[best] = true;
      m.offsets_m.push_back(found[best].centroid_patient_m - c);
    }
    m.false_detections += static_cast<std::size_t>(std::count(used.begin(), used.end(), false));
  }
  return m;
}

json::Json match_json(const Matches& m) {
  double sum = 0.0, worst = 0.0;
  for (const Eigen::Vector3d& o : m.offsets_m) sum += o.norm(), worst = std::max(worst, o.norm());
  const double n = static_cast<double>(m.offsets_m.size());
  return {{"capsules_listed", m.listed},
          {"capsules_detected", m.offsets_m.size()},
          {"false_detections", m.false_detections},
          {"error_mean_mm", n > 0 ? 1e3 * sum / n : 0.0},
          {"error_max_mm", 1e3 * worst}};
}

}  // namespace

LocalizerCalibration calibrate_capsule_localizer(const classify::Pipeline& pipeline,
                                                 const std::vector<LabelledVolume>& frames,
                                                 const CalibrationOptions& options) {
  classify::SvmClassifier model = train_capsule_model(pipeline, frames, options.training);
  const json::Json training = model.training_report();
  if (training.value("capsule_objects", 0) == 0)
    throw Error(ErrorCode::kInvalidInput, "localizer calibration: no capsule artifact was segmented in any of the " +
                                              std::to_string(frames.size()) + " frames");
  LocalizerCalibration cal{CapsuleLocalizer(pipeline, std::move(model)), Eigen::Vector3d::Zero(), {}};
  // Detections are far from their capsule before the correction when the bias is large, so the
  // first match uses a radius widened by the frames' own scale; the bias comes from those hits.
  const Matches before = match(cal.localizer, frames, options.match_radius_m * 2.0);
  for (int a = 0; a < 3; ++a) {
    std::vector<double> axis;
    for (const Eigen::Vector3d& o : before.offsets_m) axis.push_back(o[a]);
    cal.bias_m[a] = median(axis);
  }
  cal.localizer.set_position_bias(cal.bias_m);
  const Matches after = match(cal.localizer, frames, options.match_radius_m);
  cal.report = {{"training", training},
                {"frames", frames.size()},
                {"bias_mm", {1e3 * cal.bias_m.x(), 1e3 * cal.bias_m.y(), 1e3 * cal.bias_m.z()}},
                {"before_bias_correction", match_json(before)},
                {"after_bias_correction", match_json(after)}};
  return cal;
}

}  // namespace mrnav::mri
