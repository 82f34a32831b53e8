#pragma once
// Calibrating the capsule localiser on labelled frames of the setup it will
// serve (the phantom and sequence of a navigation run, or a scanner's own
// calibration scans): train the SVM on the frames' objects, then measure the
// position bias of the artifact centroid against the known capsule centres
// (readout misregistration, the lobes' asymmetry, a 2D slice beside the
// capsule) and correct it. The report says how well both worked on the
// training frames.

#include <Eigen/Core>
#include <vector>

#include "core/json.hpp"
#include "mri/capsule_localizer.hpp"

namespace mrnav::mri {

struct CalibrationOptions {
  CapsuleTrainingOptions training;
  // A capsule detection within this distance of a listed centre is a hit (for the bias and the rates).
  double match_radius_m = 20e-3;
};

struct LocalizerCalibration {
  CapsuleLocalizer localizer;  // the trained model with the bias correction set
  Eigen::Vector3d bias_m = Eigen::Vector3d::Zero();  // median per axis of centroid - centre
  json::Json report;  // training report, hits, false detections, error before/after the bias correction
};

// Throws mrnav::Error(kInvalidInput) when no capsule artifact is segmented in any frame.
LocalizerCalibration calibrate_capsule_localizer(const classify::Pipeline& pipeline,
                                                 const std::vector<LabelledVolume>& frames,
                                                 const CalibrationOptions& options = {});

}  // namespace mrnav::mri
