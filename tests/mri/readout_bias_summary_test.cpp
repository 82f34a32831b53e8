// The readout bias `mrnav train --simulated` stores with a model (sim::localization_errors ->
// sim::readout_bias_from_errors): the offset along the readout in pixels and as a frequency
// (px x pixel bandwidth, median over hits), so that a retrained model keeps the bandwidth scaling
// CapsuleLocalizer::readout_bias_px applies. The hits here are one synthetic capsule whose label is
// moved by known offsets along the readout, at known bandwidths: every figure is hand-computable.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "mri/capsule_localizer.hpp"
#include "sim/training_volumes.hpp"

namespace mrnav::sim {
namespace {

TEST(ReadoutBiasSummary, MedianHzMeanPxAndTheBandwidthScalingOfARetrainedModel) {
  const mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  // The first synthetic scene in which the built-in model finds exactly one capsule.
  mri::LabelledVolume scene;
  std::vector<mri::CapsuleDetection> found;
  for (mri::LabelledVolume& candidate : mri::synthetic_training_set(8, 1)) {
    found.clear();
    for (const mri::CapsuleDetection& d : localizer.localize(candidate.volume))
      if (d.object_class == "capsule") found.push_back(d);
    if (found.size() == 1) {
      scene = std::move(candidate);
      break;
    }
  }
  ASSERT_EQ(found.size(), 1u);
  const VolumeGeometry& g = scene.volume.geometry();
  const Eigen::Vector3d read = g.direction.col(0);
  const double voxel_m = g.spacing_m[0];

  // offset (px) at bandwidth (Hz/px): +0.5 @ 100, +1 @ 200, -3 @ 400 -> Hz*px 50, 200, -1200.
  const double offsets_px[] = {0.5, 1.0, -3.0}, bandwidths[] = {100.0, 200.0, 400.0};
  std::vector<SimulatedVolume> volumes;
  for (int i = 0; i < 3; ++i) {
    SimulatedVolume v;
    v.labelled.name = "gre" + std::to_string(i);
    v.labelled.volume = scene.volume;
    v.labelled.capsule_centers_patient_m = {found[0].centroid_patient_m - offsets_px[i] * voxel_m * read};
    v.source.acquisition.kind = TrainingAcquisition::Kind::kGre3d;
    v.read_axis = read;
    v.bandwidth_Hz_per_px = bandwidths[i];
    volumes.push_back(std::move(v));
  }
  const json::Json errors = localization_errors(localizer, volumes);
  ASSERT_TRUE(errors.contains("gre"));
  const json::Json& e = errors["gre"];
  EXPECT_EQ(e["detected"].get<int>(), 3);
  // Exact up to the centroid round trip through patient coordinates (1e-9 px).
  EXPECT_NEAR(e["read_bias_px"].get<double>(), (0.5 + 1.0 - 3.0) / 3.0, 1e-9);
  EXPECT_NEAR(e["read_bias_hz"].get<double>(), 50.0, 1e-6);  // the median of 50, 200, -1200
  EXPECT_NEAR(e["read_bias_hz_mean"].get<double>(), (50.0 + 200.0 - 1200.0) / 3.0, 1e-6);
  EXPECT_EQ(e["read_bandwidths_Hz_per_px"], json::Json({100, 200, 400}));

  const json::Json bias = readout_bias_from_errors(errors);
  ASSERT_TRUE(bias.contains("gre"));
  EXPECT_FALSE(bias.contains("se"));  // no SE hits: nothing stored, the localiser then corrects nothing
  EXPECT_EQ(bias["gre"]["hits"].get<int>(), 3);
  EXPECT_EQ(bias["gre"]["hz"], e["read_bias_hz"]);
  EXPECT_EQ(bias["gre"]["px"], e["read_bias_px"]);
  EXPECT_NE(bias["gre"]["hz_note"].get<std::string>().find("100/200/400 Hz/px"), std::string::npos);

  // A model carrying this report scales with the bandwidth: hz / BW, not the mean px.
  classify::SvmClassifier model = localizer.model();
  json::Json report = model.training_report();
  report["readout_bias"] = bias;
  model.set_training_report(report);
  const mri::CapsuleLocalizer retrained(localizer.pipeline(), model);
  ASSERT_TRUE(retrained.readout_bias_px("gre", 250.0).has_value());
  EXPECT_NEAR(*retrained.readout_bias_px("gre", 250.0), 50.0 / 250.0, 1e-9);
  EXPECT_NEAR(*retrained.readout_bias_px("gre", 100.0), 0.5, 1e-9);
  EXPECT_FALSE(retrained.readout_bias_px("se", 250.0).has_value());
}

}  // namespace
}  // namespace mrnav::sim
