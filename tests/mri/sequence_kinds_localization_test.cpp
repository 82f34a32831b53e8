// Capsule localisation with the built-in model (trained on GRE, SE and SSFSE) on
// held-out simulator volumes of multi-slice 2D SSFSE and of 3D bSSFP, the kind
// it never saw (sim/training_volumes.hpp), and the capsule-mri guard that
// segments their voids. The figures asserted here are
// the ones docs/classify.md reports; the DISABLED_ measurement below is the
// larger run the table comes from (--gtest_also_run_disabled_tests).

#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>

#include "classify/pipeline.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/training_volumes.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::sim {
namespace {

using Kind = TrainingAcquisition::Kind;

json::Json measure(Kind kind, std::size_t count, std::uint64_t seed) {
  TrainingSetOptions options;
  options.kinds = {kind};
  options.objects = 1;  // one object per volume: every volume can miss or hit
  const std::vector<SimulatedVolume> volumes = simulated_training_set(count, seed, options);
  const mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  const json::Json errors = localization_errors(localizer, volumes);
  std::cout << acquisition_kind_name(kind) << " seed " << seed << ", " << count << " volumes: " << errors.dump() << "\n";
  return errors;
}

TEST(SequenceKinds, NamesRoundTripAndBadNamesAreRejected) {
  for (Kind k : acquisition_kinds_from_list("gre3d,gre2d,se2d,ssfse2d,bssfp3d"))
    EXPECT_EQ(acquisition_kind_from_name(acquisition_kind_name(k)), k);
  EXPECT_EQ(sequence_type(Kind::kSsfse2dMultislice), "ssfse");
  EXPECT_EQ(sequence_type(Kind::kBssfp3d), "bssfp");
  EXPECT_TRUE(is_3d(Kind::kBssfp3d));
  EXPECT_FALSE(is_3d(Kind::kSsfse2dMultislice));
  EXPECT_THROW(acquisition_kinds_from_list("gre3d,epi"), Error);
  EXPECT_THROW(acquisition_kinds_from_list("gre3d,"), Error);
  EXPECT_THROW(acquisition_kinds_from_list(""), Error);
}

TEST(SequenceKinds, AcquisitionsAreWhatTheFieldRuns) {
  // Parameters as built, over the first volumes of a seed (no imaging: the scenes only).
  for (std::size_t n = 0; n < 6; ++n) {
    TrainingSetOptions o;
    o.kinds = {Kind::kSsfse2dMultislice, Kind::kBssfp3d};
    const TrainingScene ts = random_training_scene(2, n, o);
    const mri::BuiltSequence b = mri::build_sequence(ts.acquisition.request.sequence, ts.acquisition.request.params);
    if (ts.acquisition.kind == Kind::kSsfse2dMultislice) {
      EXPECT_EQ(ts.acquisition.slices, 12u);
      EXPECT_GE(b.te_s, 60e-3);
      EXPECT_LE(b.te_s, 120e-3);
    } else {
      EXPECT_EQ(ts.acquisition.request.params.encoding.matrix[2], 20u);
      EXPECT_NEAR(b.te_s, b.tr_s / 2, 1e-9);
      EXPECT_LE(b.tr_s, 8e-3);  // the minimum TR at these bandwidths
    }
  }
}

TEST(SequenceKinds, ShippedModelLocalisesSsfseAndBssfpCapsules) {
  MRNAV_SKIP_UNDER_ASAN("imaging 8 simulator volumes runs ~60 s in Release; the fast-model tests cover the imaging");
  const json::Json ssfse = measure(Kind::kSsfse2dMultislice, 4, 3)["ssfse"];
  const json::Json bssfp = measure(Kind::kBssfp3d, 4, 3)["bssfp"];
  // Measured (fixed seeds, noise and lattice: deterministic up to floating point): SSFSE 3 of 4 found,
  // no false detection, mean 2.31 mm, max 3.13 mm, readout bias -1.77 px (one hit at -2.5 px);
  // bSSFP 1 of 4 found (the model is trained without bSSFP: docs/classify.md), 1.02 mm, and one false
  // detection (the previous, GRE/SE-only model had none here; over the 24 held-out bSSFP volumes the
  // built-in model has 2). Counts may only improve; the error bounds allow 0.4 mm (~1/3 of a 1.25 mm
  // pixel) for a compiler's or library's rounding moving a threshold voxel.
  EXPECT_EQ(ssfse["objects"].get<int>(), 4);
  EXPECT_GE(ssfse["detected"].get<int>(), 3);
  EXPECT_EQ(ssfse["false_detections"].get<int>(), 0);
  EXPECT_LE(ssfse["error_max_mm"].get<double>(), 3.5);
  EXPECT_LT(ssfse["read_bias_px"].get<double>(), 0.0);  // as on both held-out seeds (docs/classify.md)
  EXPECT_EQ(bssfp["objects"].get<int>(), 4);
  EXPECT_GE(bssfp["detected"].get<int>(), 1);
  EXPECT_LE(bssfp["false_detections"].get<int>(), 1);
  EXPECT_LE(bssfp["error_max_mm"].get<double>(), 1.5);
  
}

// Held-out volume `index` of a kind, imaged as simulated_training_set images it.
SimulatedVolume held_out(Kind kind, std::uint64_t seed, std::size_t index) {
  TrainingSetOptions options;
  options.kinds = {kind};
  options.objects = 1;
  const TrainingScene scene = random_training_scene(seed, index, options);
  return image_training_scene(scene, "held_out_" + std::to_string(index), seed * 7919u + index);
}

// The nearest object to a point whose centroid lies within `within_m`, not touching the edge of the
// volume; its voxel count, or 0.
std::size_t void_object_near(const classify::PipelineResult& r, const Eigen::Vector3d& p, double within_m) {
  std::size_t voxels = 0;
  double best_m = within_m;
  for (const classify::ObjectFeatures& o : r.objects) {
    const double d = (o.centroid_patient_m - p).norm();
    if (d < best_m && !o.touches_border) best_m = d, voxels = o.voxel_count;
  }
  return voxels;
}

TEST(SequenceKinds, WideTissueClassNoLongerHidesTheVoid) {
  MRNAV_SKIP_UNDER_ASAN("imaging 2 simulator volumes runs ~5 s in Release; tests/classify/darker_classes_mask_test covers the rule");
  // bSSFP seed 2 volumes 0 and 4 (a steel sphere of 0.6 mm radius): the tissue class is 0.031 +- 0.014
  // and 0.025 +- 0.010 against air at ~0.002, so 4 sigmas below it reach past zero and the 4-sigma
  // rule masks nothing at all (measured: 0 voxels). With darker_classes_masked the void is an object of
  // its own (measured 227 and 392 voxels, 665 and 588 mm^3, 0.70 and 0.13 mm from the centre) and the
  // air is masked (43 411 and 63 080 of 81 920 voxels).
  json::Json off = classify::preset_pipeline_json("capsule-mri");
  for (json::Json& n : off["nodes"])
    if (n["name"] == "segment") n["params"]["darker_classes_masked"] = false;
  const classify::Pipeline without = classify::Pipeline::from_json(off, "capsule-mri without the guard");
  const classify::Pipeline with = classify::pipeline_from_name_or_file("capsule-mri");
  for (const std::size_t index : {0u, 4u}) {
    SCOPED_TRACE(index);
    const SimulatedVolume v = held_out(Kind::kBssfp3d, 2, index);
    const Eigen::Vector3d c = v.labelled.capsule_centers_patient_m.at(0);
    EXPECT_EQ(without.run(v.labelled.volume).segmentation.masked_voxels, 0u);
    const classify::PipelineResult r = with.run(v.labelled.volume);
    EXPECT_GT(r.segmentation.masked_voxels, v.labelled.volume.voxels().size() / 4);  // the air around the body
    // Within 1.5 mm: about one voxel, the void's centroid against the sphere's centre.
    EXPECT_GT(void_object_near(r, c, 1.5e-3), 100u);
  }
}

TEST(SequenceKinds, DISABLED_MeasureHeldOut) {
  const std::size_t count = std::getenv("MRNAV_SEQ_VOLUMES") ? std::strtoul(std::getenv("MRNAV_SEQ_VOLUMES"), nullptr, 10) : 20;
  for (std::uint64_t seed : {2u, 3u}) {
    measure(Kind::kSsfse2dMultislice, count, seed);
    measure(Kind::kBssfp3d, count, seed);
  }
}

}  // namespace
}  // namespace mrnav::sim
