// Capsule localisation with the built-in model on simulator volumes
// (sim/training_volumes.hpp) with known object centres, on seeds the model was
// not trained on (it is trained on seed 1): the localisation error per
// sequence type and the readout-direction bias correction stored with the
// model; two capsules, none, a capsule near the phantom wall; the generator's
// determinism.

#include <gtest/gtest.h>

#include <iostream>
#include <string>

#include "classify/pipeline.hpp"
#include "core/constants.hpp"
#include "mri/capsule_localizer.hpp"
#include "sim/training_volumes.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::sim {
namespace {

constexpr double kMm = 1e-3;

std::vector<mri::CapsuleDetection> capsules(const std::vector<mri::CapsuleDetection>& all) {
  std::vector<mri::CapsuleDetection> out;
  for (const auto& d : all)
    if (d.object_class == "capsule") out.push_back(d);
  return out;
}

// 3D GRE, axial, 64 x 64 x 20 voxels of 1.25 mm, TE 7 ms, flip 20 deg, 260 Hz/px.
TrainingAcquisition gre3d() {
  TrainingAcquisition a = training_acquisition(TrainingAcquisition::Kind::kGre3d, mri::Plane::kAxial, 64, 1.25e-3, 20,
                                               1.25e-3, 7e-3, 22e-3, 20.0 * kPi / 180.0, 260.0);
  a.snr = 40.0;
  return a;
}

// 2D multi-slice SE, coronal, 12 slices of 2.5 mm, 1.25 mm pixels, TE 20 ms, TR 500 ms.
TrainingAcquisition se2d() {
  TrainingAcquisition a = training_acquisition(TrainingAcquisition::Kind::kSe2dMultislice, mri::Plane::kCoronal, 64,
                                               1.25e-3, 12, 2.5e-3, 20e-3, 500e-3, 90.0 * kPi / 180.0, 260.0);
  a.snr = 40.0;
  return a;
}

// A 60 x 60 x 60 mm agarose box in air (reaching beyond the 25-30 mm stacks and slabs along every
// slice axis used here), with a fat ellipsoid and an air bubble as negatives.
Scene phantom() {
  Scene s = phantom_box(Eigen::Vector3d(0.06, 0.06, 0.06), "agarose");
  Body fat;
  fat.shape.kind = Shape::Kind::kEllipsoid;
  fat.shape.center_m = Eigen::Vector3d(-0.014, 0.013, 0.0);
  fat.shape.size_m = Eigen::Vector3d(0.006, 0.004, 0.008);
  fat.material = find_material("fat", "test");
  Body bubble;
  bubble.shape.kind = Shape::Kind::kSphere;
  bubble.shape.center_m = Eigen::Vector3d(0.012, -0.014, 0.002);
  bubble.shape.radius_m = 2.5e-3;
  bubble.material = find_material("air", "test");
  s.bodies.push_back(fat);
  s.bodies.push_back(bubble);
  return s;
}

TEST(SimulatedVolumes, DeterministicPerSeedAndLabelledWithTheObjectCentres) {
  MRNAV_SKIP_UNDER_ASAN("simulating the training volumes twice runs 40 s; the fast-model tests cover the imaging");
  const TrainingScene a = random_training_scene(5, 4), b = random_training_scene(5, 4), c = random_training_scene(6, 4);
  EXPECT_EQ(scene_to_json(a.scene), scene_to_json(b.scene));
  EXPECT_NE(scene_to_json(a.scene), scene_to_json(c.scene));
  // A small acquisition (the generator's own are 64 x 64 x 12-20) imaged twice with the same noise seed.
  TrainingScene small{phantom(), training_acquisition(TrainingAcquisition::Kind::kGre2dMultislice, mri::Plane::kAxial, 32,
                                                      2.5e-3, 3, 3e-3, 6e-3, 20e-3, 0.3, 260.0)};
  small.scene.objects.push_back(steel_sphere(Eigen::Vector3d(0.002, 0.001, 0.0), 0.15e-3));
  const SimulatedVolume v1 = image_training_scene(small, "a", 3), v2 = image_training_scene(small, "a", 3);
  const SimulatedVolume v3 = image_training_scene(small, "a", 4);
  EXPECT_EQ(v1.labelled.volume.voxels(), v2.labelled.volume.voxels());
  EXPECT_NE(v1.labelled.volume.voxels(), v3.labelled.volume.voxels());
  ASSERT_EQ(v1.labelled.capsule_centers_patient_m.size(), 1u);
  EXPECT_EQ(v1.labelled.capsule_centers_patient_m[0], small.scene.objects[0].shape.center_m);
  EXPECT_EQ(v1.labelled.volume.dims(), (std::array<std::size_t, 3>{32, 32, 3}));
  // Stacked slices 3 mm apart along the axial slice normal, centred on the stack centre.
  const VolumeGeometry& g = v1.labelled.volume.geometry();
  EXPECT_NEAR(g.spacing_m.z(), 3e-3, 1e-9);
  EXPECT_NEAR(std::abs(g.index_to_patient(Eigen::Vector3d(0, 0, 1)).z()), 0.0, 1.5e-3);  // slice 1 at z ~ 0
}

TEST(SimulatedVolumes, LocalisationErrorPerSequenceTypeAndReadoutBiasCorrection) {
#if defined(__SANITIZE_ADDRESS__)
  // 15 simulator volumes take ~70 s in Release and over ten minutes under ASan, beyond CI's budget;
  // the Release suite runs this test, and the other tests here cover the same code under ASan.
  GTEST_SKIP() << "15 simulator volumes are too slow under ASan (the Release suite runs this test)";
#endif
  mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  TrainingSetOptions one;
  one.objects = 1;
  // Held-out seed 2 (the model is trained on seed 1): 5 volumes of each kind (gre3d, gre2d, se2d),
  // one object each. docs/classify.md's table is this output.
  const std::vector<SimulatedVolume> volumes = simulated_training_set(15, 2, one);
  const json::Json errors = localization_errors(localizer, volumes);
  std::cout << "localisation error, held-out simulator volumes (seed 2), uncorrected: " << errors.dump(1) << "\n";
  for (const char* type : {"gre", "se"}) {
    SCOPED_TRACE(type);
    ASSERT_TRUE(errors.contains(type));
    const json::Json& e = errors[type];
    ASSERT_GE(e["objects"].get<double>(), 4.0);
    // A third of the objects at least is found (measured: see docs/classify.md; the rest are artifacts
    // fragmented by the speckle of their cores or classified as anatomy, with two features only).
    EXPECT_GE(e["detected"].get<double>(), e["objects"].get<double>() / 3.0);
    // False detections (an air bubble's or rod's dark region called a capsule) stay below one in two
    // volumes (measured: 3 in the 10 GRE volumes, 0 in the 5 SE volumes).
    EXPECT_LE(e["false_detections"].get<double>(), 0.5 * e["objects"].get<double>());
    // The artifact centroid lies within about a voxel in GRE (measured mean 0.7 mm, max 2.2 mm, 1-1.5 mm
    // voxels); SE artifacts of these small objects are a few voxels of void and pile-up split over
    // 2-3 mm slices (measured mean 3.8 mm, max 7.0 mm over 3 hits).
    EXPECT_LT(e["error_mean_mm"].get<double>(), std::string(type) == "gre" ? 2.0 : 6.0);
  }
  // The per-sequence readout bias the model stores is applied along the readout only.
  ASSERT_TRUE(localizer.model().training_report().contains("readout_bias"));
  for (const SimulatedVolume& v : volumes) {
    SCOPED_TRACE(v.labelled.name);
    mri::CapsuleLocalizer corrected = localizer;
    double read_voxel_m = 0.0;
    const VolumeGeometry& g = v.labelled.volume.geometry();
    for (int a = 0; a < 3; ++a)
      if (std::abs(g.direction.col(a).dot(v.read_axis)) > 0.5) read_voxel_m = g.spacing_m[a];
    ASSERT_TRUE(corrected.correct_readout_bias(sequence_type(v.source.acquisition.kind), v.read_axis, read_voxel_m));
    EXPECT_NEAR(corrected.position_bias().cross(v.read_axis).norm(), 0.0, 1e-12);
    const double px = localizer.model().training_report()["readout_bias"][sequence_type(v.source.acquisition.kind)]["px"].get<double>();
    EXPECT_NEAR(corrected.position_bias().dot(v.read_axis), px * read_voxel_m, 1e-12);
  }
  mri::CapsuleLocalizer other = localizer;
  EXPECT_FALSE(other.correct_readout_bias("ssfse", Eigen::Vector3d::UnitX(), 1e-3));  // none measured
  EXPECT_EQ(other.position_bias(), Eigen::Vector3d::Zero());
}

TEST(SimulatedVolumes, TwoCapsules) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "simulator training volumes take minutes under ASan; the Release suite runs this test (the generator's determinism test runs under ASan)";
#endif
  const mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  TrainingScene s{phantom(), gre3d()};
  s.scene.objects.push_back(ferrofluid_capsule(Eigen::Vector3d(-0.010, -0.008, 0.002), 0.8e-3, 3.2e-3, Eigen::Vector3d(1, 1, 0)));
  s.scene.objects.push_back(ferrofluid_capsule(Eigen::Vector3d(0.012, 0.012, -0.003), 0.7e-3, 3.0e-3, Eigen::Vector3d(0, 0, 1)));
  const SimulatedVolume v = image_training_scene(s, "two", 11);
  const auto found = capsules(localizer.localize(v.labelled.volume));
  EXPECT_EQ(found.size(), 2u);
  for (const Eigen::Vector3d& c : v.labelled.capsule_centers_patient_m) {
    double best = 1e9;
    for (const auto& d : found) best = std::min(best, (d.centroid_patient_m - c).norm());
    // Within 2.5 voxels: the GRE artifact's lobes are not exactly symmetric about the centre.
    EXPECT_LT(best, 3e-3) << "capsule at " << c.transpose() / kMm << " mm";
  }
}

TEST(SimulatedVolumes, NoCapsule) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "simulator training volumes take minutes under ASan; the Release suite runs this test (the generator's determinism test runs under ASan)";
#endif
  const mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  for (const TrainingAcquisition& a : {gre3d(), se2d()}) {
    const SimulatedVolume v = image_training_scene({phantom(), a}, "none", 12);
    const auto all = localizer.localize(v.labelled.volume);
    EXPECT_FALSE(all.empty());  // the air around the box, the bubble: objects, but none a capsule
    EXPECT_TRUE(capsules(all).empty()) << acquisition_kind_name(a.kind);
  }
}

TEST(SimulatedVolumes, CapsuleNearThePhantomWall) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "simulator training volumes take minutes under ASan; the Release suite runs this test (the generator's determinism test runs under ASan)";
#endif
  const mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  // A small capsule (GRE artifact ~10 mm across) 15 mm from the +x wall: found. 4 mm from the wall its
  // artifact joins the air around the box (26-connected) and the merged object is background: no capsule
  // is reported, and in particular none at a wrong place (the known limit, docs/classify.md).
  for (const double wall_gap_m : {15e-3, 4e-3}) {
    SCOPED_TRACE(wall_gap_m);
    TrainingScene s{phantom(), gre3d()};
    s.scene.bodies.resize(1);
    s.scene.objects.push_back(
        ferrofluid_capsule(Eigen::Vector3d(0.030 - wall_gap_m, 0.0, 0.0), 0.6e-3, 2.4e-3, Eigen::Vector3d(0, 1, 0)));
    const SimulatedVolume v = image_training_scene(s, "edge", 13);
    const auto found = capsules(localizer.localize(v.labelled.volume));
    if (wall_gap_m > 10e-3) {
      ASSERT_EQ(found.size(), 1u);
      EXPECT_LT((found[0].centroid_patient_m - v.labelled.capsule_centers_patient_m[0]).norm(), 3e-3);
    } else {
      EXPECT_TRUE(found.empty());
    }
  }
}


// The two capsule-mri guards (docs/classify.md "GRE detection") on the training volumes they were
// built for (seed 1): the preset against the same graph with each guard off.
classify::Pipeline preset_with(const std::string& em_extra, const std::string& components_extra) {
  json::Json j = classify::preset_pipeline_json("capsule-mri");
  for (json::Json& n : j["nodes"]) {
    if (n["name"] == "segment") n["params"].erase("degenerate_weight");
    if (n["name"] == "objects") n["params"].erase("detach_border_voxels");
    if (n["name"] == "segment" && !em_extra.empty()) n["params"]["degenerate_weight"] = std::stod(em_extra);
    if (n["name"] == "objects" && !components_extra.empty()) n["params"]["detach_border_voxels"] = std::stoi(components_extra);
  }
  return classify::Pipeline::from_json(j, "test pipeline");
}

SimulatedVolume training_volume(std::size_t index) {
  const TrainingScene ts = random_training_scene(1, index);
  return image_training_scene(ts, "sim_" + std::to_string(index), 1u * 7919u + index);
}

TEST(SimulatedVolumes, DegenerateMixtureIsRefittedFromQuantiles) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "simulator training volumes take minutes under ASan; the Release suite runs this test";
#endif
  // Volume 33: muscle body (GRE signal ~0.026) in air, a fat ellipsoid (~0.115), a ferrofluid sphere
  // at the centre. From means spread evenly over [0, 0.13], EM puts one class over air and muscle
  // (weight 0.997) and the others on the fat: the fat is the reference and 99.8 % of the volume is masked.
  const SimulatedVolume v = training_volume(33);
  const auto n = static_cast<double>(v.labelled.volume.voxels().size());
  const classify::PipelineResult old_fit = preset_with("", "").run(v.labelled.volume);
  EXPECT_GT(static_cast<double>(old_fit.segmentation.masked_voxels) / n, 0.95);
  const classify::PipelineResult refit = classify::pipeline_from_name_or_file("capsule-mri").run(v.labelled.volume);
  // Refitted: air, partial volume, muscle; the mask is the air (about 60 % of this FOV) and the artifacts.
  EXPECT_LT(static_cast<double>(refit.segmentation.masked_voxels) / n, 0.75);
  ASSERT_TRUE(refit.segmentation.gmm.has_value());
  for (const classify::GaussianClass& c : refit.segmentation.gmm->classes) EXPECT_LT(c.weight, 0.95);
  // And the sphere is found where it is (the built-in model also calls one more dark object here a
  // capsule: measured, 2 detections; the old fit gave none at all).
  const mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  const auto found = capsules(localizer.localize(v.labelled.volume));
  ASSERT_FALSE(found.empty());
  double best_m = 1.0;
  for (const auto& d : found) best_m = std::min(best_m, (d.centroid_patient_m - v.labelled.capsule_centers_patient_m[0]).norm());
  EXPECT_LT(best_m, 5e-3);
}

TEST(SimulatedVolumes, ArtifactJoinedToTheAirIsDetached) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "simulator training volumes take minutes under ASan; the Release suite runs this test";
#endif
  // Volume 107: a ferrofluid sphere whose void reaches the air around the water body through the dark
  // rim along the wall. 26-connected, it is part of one object of 29 000 voxels (background). (Volume 25
  // showed this until the fast model imaged 2D slices with the played pulses' profile; of volumes 0-143,
  // 87, 93 and 107 show it now.)
  const SimulatedVolume v = training_volume(107);
  const Eigen::Vector3d c = v.labelled.capsule_centers_patient_m.at(0);
  const Eigen::Vector3d ijk = v.labelled.volume.geometry().patient_to_index(c).array().round();
  const auto size_at = [&](const classify::PipelineResult& r) {
    const int k = r.components.component_at(std::size_t(ijk.x()), std::size_t(ijk.y()), std::size_t(ijk.z()));
    return k < 0 ? std::size_t(0) : r.components.components[std::size_t(k)].voxel_count;
  };
  EXPECT_GT(size_at(preset_with("0.95", "").run(v.labelled.volume)), 20000u);
  // Detached: the artifact on its own (580 voxels), and a capsule within 5 mm of the centre.
  const std::size_t detached = size_at(classify::pipeline_from_name_or_file("capsule-mri").run(v.labelled.volume));
  EXPECT_GT(detached, 100u);
  EXPECT_LT(detached, 5000u);
  const mri::CapsuleLocalizer localizer = mri::CapsuleLocalizer::with_default_model();
  const auto found = capsules(localizer.localize(v.labelled.volume));
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LT((found[0].centroid_patient_m - c).norm(), 5e-3);
}

}  // namespace
}  // namespace mrnav::sim
