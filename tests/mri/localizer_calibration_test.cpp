// Localiser calibration: trained on labelled frames, it finds their capsules,
// and the bias it measures is the offset between where the labels say the
// capsules are and where their artifacts lie.

#include "mri/localizer_calibration.hpp"

#include <gtest/gtest.h>

#include "classify/pipeline.hpp"
#include "core/error.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::mri {
namespace {

TEST(LocalizerCalibration, MeasuresAndCorrectsAKnownLabelOffset) {
  MRNAV_SKIP_UNDER_ASAN("simulated calibration frames run 40 s; LocalizerCalibration.RefusesFramesWithoutCapsules covers the code");
  // Synthetic scenes whose labels are moved by a known offset: the calibration must report that
  // offset back (with the sign of centroid - label) and remove it from the detections.
  std::vector<LabelledVolume> frames = synthetic_training_set(24, 11);
  const Eigen::Vector3d offset(1.0e-3, -0.8e-3, 0.5e-3);  // the labelled voxel stays inside each artifact
  std::size_t capsules = 0;
  for (LabelledVolume& f : frames)
    for (Eigen::Vector3d& c : f.capsule_centers_patient_m) c += offset, ++capsules;
  ASSERT_GT(capsules, 10u);
  CalibrationOptions options;
  options.training.grid.log2_c_step = 4;
  options.training.grid.log2_gamma_step = 4;
  const LocalizerCalibration cal =
      calibrate_capsule_localizer(classify::pipeline_from_name_or_file("capsule-mri"), frames, options);
  // The synthetic artifacts are centred on their capsules to within a fraction of a voxel (1 mm
  // voxels here); the median over the hits is that close to -offset.
  EXPECT_NEAR(cal.bias_m.x(), -offset.x(), 0.3e-3);
  EXPECT_NEAR(cal.bias_m.y(), -offset.y(), 0.3e-3);
  EXPECT_NEAR(cal.bias_m.z(), -offset.z(), 0.3e-3);
  const auto& after = cal.report.at("after_bias_correction");
  EXPECT_GE(after.at("capsules_detected").get<double>(), 0.9 * static_cast<double>(capsules));
  EXPECT_LT(after.at("error_mean_mm").get<double>(), 1.0);
  EXPECT_EQ(cal.localizer.position_bias(), cal.bias_m);
}

TEST(LocalizerCalibration, RefusesFramesWithoutCapsules) {
  std::vector<LabelledVolume> frames = synthetic_training_set(6, 3);
  for (LabelledVolume& f : frames) f.capsule_centers_patient_m.clear();
  EXPECT_THROW(calibrate_capsule_localizer(classify::pipeline_from_name_or_file("capsule-mri"), frames), Error);
}

}  // namespace
}  // namespace mrnav::mri
