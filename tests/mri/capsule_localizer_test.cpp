// Capsule localisation with the built-in model on synthetic volumes with
// known capsule positions (held-out seeds, not the training seed 1): two
// capsules, none, one near the phantom wall, an oblique anisotropic grid;
// training folders and model/pipeline mismatches.

#include "mri/capsule_localizer.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "classify/synthetic_capsule_scene.hpp"
#include "core/error.hpp"
#include "mri/phantom_volume.hpp"
#include "tests/testing/test_paths.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::mri {
namespace {

std::vector<CapsuleDetection> capsules_of(const std::vector<CapsuleDetection>& all) {
  std::vector<CapsuleDetection> out;
  for (const auto& d : all) {
    if (d.object_class == "capsule") out.push_back(d);
  }
  return out;
}

// Each true centre has one detected capsule within `tolerance_m`, and nothing else is a capsule.
void expect_found(const std::vector<CapsuleDetection>& all, const std::vector<Eigen::Vector3d>& centres, double tolerance_m) {
  const auto found = capsules_of(all);
  EXPECT_EQ(found.size(), centres.size());
  for (const auto& c : centres) {
    double best = 1e9;
    for (const auto& d : found) best = std::min(best, (d.centroid_patient_m - c).norm());
    EXPECT_LT(best, tolerance_m) << "capsule at " << c.transpose() * 1e3 << " mm";
  }
}

TEST(CapsuleLocalizer, TwoCapsulesAmongAnatomy) {
  const CapsuleLocalizer localizer = CapsuleLocalizer::with_default_model();
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 5; ++trial) {
    SCOPED_TRACE(trial);
    const auto scene = classify::random_scene(classify::default_scene_geometry(), 2, 4, rng);
    ASSERT_EQ(scene.capsules.size(), 2u);
    const auto detections = localizer.localize(classify::render_scene(scene, 777 + trial));
    // Symmetric synthetic artifacts: the centroid is within a voxel (1 mm) of the centre.
    expect_found(detections, {scene.capsules[0].center_m, scene.capsules[1].center_m}, 1e-3);
    std::size_t background = 0;
    for (const auto& d : detections) background += d.object_class == "background";
    EXPECT_EQ(background, 1u);  // the air around the phantom
  }
}

TEST(CapsuleLocalizer, NoCapsuleAndNoObject) {
  const CapsuleLocalizer localizer = CapsuleLocalizer::with_default_model();
  std::mt19937 rng(99);
  const auto anatomy_only = classify::random_scene(classify::default_scene_geometry(), 0, 4, rng);
  expect_found(localizer.localize(classify::render_scene(anatomy_only, 5)), {}, 0.0);
  classify::SyntheticScene full;  // one tissue filling the field of view
  full.geometry = classify::default_scene_geometry();
  full.phantom_half_size_m = Eigen::Vector3d::Constant(1.0);
  EXPECT_TRUE(localizer.localize(classify::render_scene(full, 6)).empty());
}

TEST(CapsuleLocalizer, CapsuleNearThePhantomWall) {
  classify::SyntheticScene s;
  s.geometry = classify::default_scene_geometry();
  classify::SyntheticCapsule c;
  c.void_radius_m = 3e-3;
  c.rim_thickness_m = 1.5e-3;
  // Void edge 3 mm from the +x wall (the rim lobes point along z, not x).
  c.center_m = Eigen::Vector3d(s.phantom_half_size_m.x() - 6e-3, 0.01, 0.0);
  s.capsules.push_back(c);
  expect_found(CapsuleLocalizer::with_default_model().localize(classify::render_scene(s, 8)), {c.center_m}, 1e-3);
}

TEST(CapsuleLocalizer, ObliqueAnisotropicGrid) {
  classify::SyntheticScene s;
  s.geometry = centred_geometry({110, 110, 40}, Eigen::Vector3d(0.8e-3, 0.8e-3, 1.5e-3), 0.3);
  classify::SyntheticCapsule c;
  c.center_m = Eigen::Vector3d(-0.012, 0.015, 0.004);
  c.void_radius_m = 3.5e-3;
  s.capsules.push_back(c);
  classify::SyntheticStructure t;
  t.center_m = Eigen::Vector3d(0.015, -0.015, 0.0);
  s.structures.push_back(t);
  // Physical features (mm^3, relative intensity) carry over to other voxel sizes;
  // the centroid is within one (largest) voxel of the centre.
  expect_found(CapsuleLocalizer::with_default_model().localize(classify::render_scene(s, 9)), {c.center_m}, 1.5e-3);
}

TEST(CapsuleLocalizer, TrainingFolderRoundTripAndRefusals) {
  const auto dir = testing::scratch_dir();
  const auto set = synthetic_training_set(3, 5);
  for (const auto& v : set) write_training_volume(v, dir);
  const auto back = read_training_folder(dir);
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_EQ(back[i].capsule_centers_patient_m.size(), set[i].capsule_centers_patient_m.size());
    for (std::size_t c = 0; c < set[i].capsule_centers_patient_m.size(); ++c) {
      EXPECT_LT((back[i].capsule_centers_patient_m[c] - set[i].capsule_centers_patient_m[c]).norm(), 1e-9);
    }
  }
  std::ofstream(dir / "synthetic_0.json") << R"({"capsules": []})";
  EXPECT_THROW(read_training_folder(dir), Error);
  std::filesystem::remove(dir / "synthetic_0.json");
  EXPECT_THROW(read_training_folder(dir), Error);
  EXPECT_THROW(read_training_folder(dir / "absent"), Error);
}

TEST(CapsuleLocalizer, TrainsAndRefusesAModelOfOtherFeatures) {
  MRNAV_SKIP_UNDER_ASAN("a grid-searched training runs 17 s; the other CapsuleLocalizer tests cover the code");
  const auto data = synthetic_training_set(9, 3);
  CapsuleTrainingOptions o;
  o.grid.log2_c_min = o.grid.log2_c_max = 3;  // one grid point: this checks wiring, not tuning
  o.grid.log2_gamma_min = o.grid.log2_gamma_max = 1;
  o.grid.folds = 3;
  const auto preset = classify::pipeline_from_name_or_file("capsule-mri");
  const classify::SvmClassifier model = train_capsule_model(preset, data, o);
  EXPECT_EQ(model.feature_names(), preset.feature_names());
  EXPECT_EQ(model.training_report()["volumes"], 9);
  EXPECT_EQ(model.training_report()["capsules_not_segmented"], 0);
  // A pipeline with other features cannot use this model.
  json::Json other = preset.to_json();
  for (auto& n : other["nodes"]) {
    if (n["op"] == "features") n["params"]["features"] = {"volume_mm3", "mean_intensity"};
  }
  try {
    CapsuleLocalizer(classify::Pipeline::from_json(other, "other"), model);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("log10_volume_mm3"), std::string::npos) << e.what();
  }
}

TEST(CapsuleLocalizer, JsonHasTheDocumentedKeys) {
  CapsuleDetection d;
  d.centroid_patient_m = Eigen::Vector3d(0.001, -0.002, 0.003);
  d.volume_m3 = 5e-9;
  d.object_class = "capsule";
  const json::Json j = detections_json({d});
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["centroid_mm"], json::Json({1.0, -2.0, 3.0}));
  EXPECT_DOUBLE_EQ(j[0]["volume_mm3"].get<double>(), 5.0);
  for (const char* key : {"mean_intensity", "class", "score"}) EXPECT_TRUE(j[0].contains(key)) << key;
}

}  // namespace
}  // namespace mrnav::mri
