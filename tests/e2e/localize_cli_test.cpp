// mrnav localize and mrnav train as a user runs them: a synthetic capsule
// written as a DICOM series, NRRD volumes with no object, bad volumes, a
// mismatched model and a bad pipeline (exit 2); the readout correction from
// flags on NRRD and bad readout flags (exit 2); `mrnav scan` -> `mrnav localize`
// corrected from the series' own tags. The correction from DICOM tags on a
// simulated series: tests/mri/localize_readout_sim_test.cpp.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "classify/synthetic_capsule_scene.hpp"
#include "core/json.hpp"
#include "core/nrrd.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/dicom_series.hpp"
#include "mri/dicom_writer.hpp"
#include "tests/testing/test_paths.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::run_command;

using testing::mrnav_cmd;
using testing::quoted;

TEST(LocalizeCli, FindsTheCapsuleInADicomSeries) {
  const auto dir = testing::scratch_dir();
  std::mt19937 rng(4321);
  const auto scene = classify::random_scene(classify::default_scene_geometry(), 1, 3, rng);
  ASSERT_EQ(scene.capsules.size(), 1u);
  mri::write_dicom_series(classify::render_scene(scene, 3), dir / "series");
  const auto r = run_command(mrnav_cmd("localize " + quoted(dir / "series") + " --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_array());
  int capsules = 0;
  for (const auto& o : j) {
    for (const char* key : {"centroid_mm", "volume_mm3", "mean_intensity", "class", "score"}) ASSERT_TRUE(o.contains(key)) << key;
    if (o["class"] != "capsule") continue;
    ++capsules;
    const Eigen::Vector3d c(o["centroid_mm"][0].get<double>(), o["centroid_mm"][1].get<double>(), o["centroid_mm"][2].get<double>());
    // Within one voxel (1 mm) of the true centre; 16-bit DICOM quantisation does not move it.
    EXPECT_LT((c - scene.capsules[0].center_m * 1e3).norm(), 1.0) << o.dump();
    EXPECT_GT(o["score"].get<double>(), 0.0);
  }
  EXPECT_EQ(capsules, 1);
  const auto table = run_command(mrnav_cmd("localize " + quoted(dir / "series")));
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("capsule"), std::string::npos) << table.out;
}

TEST(LocalizeCli, NoObjectIsAnEmptyArray) {
  const auto dir = testing::scratch_dir();
  classify::SyntheticScene full;
  full.geometry = classify::default_scene_geometry();
  full.phantom_half_size_m = Eigen::Vector3d::Constant(1.0);
  write_nrrd(classify::render_scene(full, 1), dir / "tissue.nrrd");
  const auto r = run_command(mrnav_cmd("localize " + quoted(dir / "tissue.nrrd") + " --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out), nlohmann::json::array());
}

TEST(LocalizeCli, BadVolumesExitTwo) {
  const auto dir = testing::scratch_dir();
  Volume<float> constant(classify::default_scene_geometry(), 500.0f);
  write_nrrd(constant, dir / "constant.nrrd");
  Volume<float> nan = constant;
  nan(1, 2, 3) = std::nanf("");
  nan(4, 4, 4) = 0.0f;
  write_nrrd(nan, dir / "nan.nrrd");
  for (const char* name : {"constant.nrrd", "nan.nrrd"}) {
    const auto r = run_command(mrnav_cmd("localize " + quoted(dir / name)));
    EXPECT_EQ(r.exit_code, 2) << name << ": " << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
  }
  EXPECT_EQ(run_command(mrnav_cmd("localize " + quoted(dir / "absent.nrrd"))).exit_code, 2);
}

TEST(LocalizeCli, TrainFromAFolderThenRefuseAMismatchedModel) {
  MRNAV_SKIP_UNDER_ASAN("training from a folder of volumes runs 20 s; CapsuleLocalizer.TrainingFolderRoundTripAndRefusals covers the code");
  const auto dir = testing::scratch_dir();
  for (const auto& v : mri::synthetic_training_set(6, 17)) mri::write_training_volume(v, dir / "data");
  const auto train = run_command(mrnav_cmd("train --pipeline capsule-mri --data " + quoted(dir / "data") + " --folds 3 --out " +
                                           quoted(dir / "model.json")));
  ASSERT_EQ(train.exit_code, 0) << train.err;
  EXPECT_NE(train.out.find("cross-validated accuracy"), std::string::npos) << train.out;
  auto model = nlohmann::json::parse(std::ifstream(dir / "model.json"));
  EXPECT_EQ(model["features"], nlohmann::json({"log10_volume_mm3", "mean_intensity_rel"}));
  write_nrrd(mri::synthetic_training_set(1, 2).front().volume, dir / "scan.nrrd");
  EXPECT_EQ(run_command(mrnav_cmd("localize " + quoted(dir / "scan.nrrd") + " --model " + quoted(dir / "model.json"))).exit_code, 0);

  model["features"] = {"volume_mm3", "mean_intensity"};
  std::ofstream(dir / "other.json") << model.dump();
  const auto r = run_command(mrnav_cmd("localize " + quoted(dir / "scan.nrrd") + " --model " + quoted(dir / "other.json")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("trained on features"), std::string::npos) << r.err;
}

TEST(LocalizeCli, BadPipelineOrArgumentsExitTwo) {
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "cycle.json") << R"({"pipeline": "c", "version": 1, "nodes": [{"name": "in", "op": "input"},
    {"name": "a", "op": "gaussian", "inputs": {"image": "b"}}, {"name": "b", "op": "gaussian", "inputs": {"image": "a"}}]})";
  auto r = run_command(mrnav_cmd("train --pipeline " + quoted(dir / "cycle.json") + " --synthetic 2 --out " + quoted(dir / "m.json")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cycle"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "m.json"));
  r = run_command(mrnav_cmd("train --pipeline no-such-preset --synthetic 2 --out " + quoted(dir / "m.json")));
  EXPECT_EQ(r.exit_code, 2);
  r = run_command(mrnav_cmd("train --out " + quoted(dir / "m.json")));  // neither --data nor --synthetic
  EXPECT_EQ(r.exit_code, 2);
}

TEST(LocalizeCli, TrainSimulatedKindsAreCheckedBeforeAnythingIsWritten) {
  const auto dir = testing::scratch_dir();
  for (const std::string kinds : {"gre3d,epi", "ssfse2d,", "bssfp"}) {
    SCOPED_TRACE(kinds);
    const auto r = run_command(mrnav_cmd("train --simulated 2 --kinds " + kinds + " --write-simulated " + quoted(dir / "vols") +
                                         " --out " + quoted(dir / "m.json")));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("--kinds"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("ssfse2d"), std::string::npos) << r.err;  // the choices are named
    EXPECT_FALSE(fs::exists(dir / "m.json"));
    EXPECT_FALSE(fs::exists(dir / "vols"));
  }
  // --kinds without --simulated
  const auto r = run_command(mrnav_cmd("train --synthetic 2 --kinds gre3d --out " + quoted(dir / "m.json")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--kinds needs --simulated"), std::string::npos) << r.err;
  // Seed 1's first two scenes hold no object: said before they are imaged (issue 22: the SVM said
  // "fewer than two classes" after the simulation).
  const auto empty = run_command(mrnav_cmd("train --simulated 2 --write-simulated " + quoted(dir / "vols") + " --out " + quoted(dir / "m.json")));
  EXPECT_EQ(empty.exit_code, 2);
  EXPECT_NE(empty.err.find("none of the 2 scenes of seed 1 holds an object"), std::string::npos) << empty.err;
  EXPECT_FALSE(fs::exists(dir / "m.json"));
  EXPECT_FALSE(fs::exists(dir / "vols"));
}

TEST(LocalizeCli, TrainCapsuleWeightAndReadoutBiasTypesAreChecked) {
  const auto dir = testing::scratch_dir();
  for (const std::string w : {"0", "-1", "nan"}) {
    SCOPED_TRACE(w);
    const auto r = run_command(mrnav_cmd("train --synthetic 2 --capsule-weight " + w + " --out " + quoted(dir / "m.json")));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("--capsule-weight"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "m.json"));
  }
  const auto types = run_command(mrnav_cmd("train --simulated 2 --readout-bias-types gre,epi --out " + quoted(dir / "m.json")));
  EXPECT_EQ(types.exit_code, 2);
  EXPECT_NE(types.err.find("--readout-bias-types: \"epi\""), std::string::npos) << types.err;
  EXPECT_FALSE(fs::exists(dir / "m.json"));
  const auto r = run_command(mrnav_cmd("train --synthetic 6 --capsule-weight 0.5 --out " + quoted(dir / "m.json")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json::Json model = json::parse_file(dir / "m.json");
  EXPECT_EQ(model["training"]["capsule_weight"].get<double>(), 0.5);
  // libsvm's weight of the capsule class (label 1), stored with the model.
  EXPECT_NE(model["class_weights"].dump().find("0.5"), std::string::npos) << model["class_weights"].dump();
}

// `mrnav scan` of the steel-in-tissue example (32 x 32, 128 mm) as `type` at `bandwidth` Hz/px into `out`.
::testing::AssertionResult scanned(const fs::path& out, const std::string& type, int bandwidth) {
  const auto scan = run_command(mrnav_cmd("scan --example steel-in-tissue --sequence " + type +
                                          " --matrix 32x32 --fov-mm 128 --bandwidth-hz-per-px " + std::to_string(bandwidth) +
                                          " --out " + quoted(out)));
  if (scan.exit_code == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "mrnav scan exit " << scan.exit_code << ": " << scan.err;
}

TEST(LocalizeCli, ScanSeriesIsCorrectedWithoutFlags) {
  // `mrnav scan` writes InPlanePhaseEncodingDirection COL (readout along the rows, the volume's x),
  // PixelBandwidth and ScanningSequence/EchoPulseSequence for gre and se: localize needs no flags.
  const auto dir = testing::scratch_dir();
  for (const std::string type : {"gre", "se"}) {
    SCOPED_TRACE(type);
    const fs::path out = dir / type;
    ASSERT_TRUE(scanned(out, type, 200));
    const mri::DicomScan series = mri::scan_dicom(out / "dicom");
    ASSERT_EQ(series.series.size(), 1u);
    const mri::DicomMetadata& meta = series.series.front().frames.front().meta;
    EXPECT_EQ(meta.phase_encoding_direction, "COL");
    EXPECT_EQ(meta.scanning_sequence, type == "gre" ? "GR" : "SE");
    EXPECT_EQ(meta.echo_pulse_sequence, type == "gre" ? "GRADIENT" : "SPIN");

    const auto r = run_command(mrnav_cmd("localize " + quoted(out / "dicom") + " --json --method svm"));  // the SVM's correction (the model places objects itself)
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_FALSE(j.empty());  // the steel sphere's artifact at least
    const Volume<float> volume = mri::read_localize_input(out / "dicom");
    // The bandwidth as built (the ADC dwell on the raster: near the 200 asked for) and written.
    EXPECT_NEAR(meta.pixel_bandwidth_Hz_per_pixel, 200.0, 2.0);
    const double px = *mri::CapsuleLocalizer::with_default_model().readout_bias_px(type, meta.pixel_bandwidth_Hz_per_pixel);
    // The bias points along +x (the readout gradient, towards increasing column): the correction is -bias.
    const Eigen::Vector3d expected_mm = -px * volume.geometry().spacing_m[0] * 1e3 * volume.geometry().direction.col(0);
    for (const auto& o : j) {
      ASSERT_TRUE(o["readout_correction_mm"].is_array()) << o.dump();
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(o["readout_correction_mm"][a].get<double>(), expected_mm[a], 1e-9) << o.dump();
      const std::string note = o["readout_correction_note"].get<std::string>();
      EXPECT_NE(note.find("InPlanePhaseEncodingDirection COL"), std::string::npos) << note;
      EXPECT_NE(note.find(type == "gre" ? "EchoPulseSequence GRADIENT" : "EchoPulseSequence SPIN"), std::string::npos) << note;
    }
    // The user can still turn it off.
    const auto off = run_command(mrnav_cmd("localize " + quoted(out / "dicom") + " --json --method svm --readout-axis none"));
    ASSERT_EQ(off.exit_code, 0) << off.err;
    EXPECT_TRUE(nlohmann::json::parse(off.out).at(0)["readout_correction_mm"].is_null());
  }
}

TEST(LocalizeCli, ScanSsfseAndBssfpSeriesAreRecognisedWithoutFlags) {
  // ssfse is written SE/SPIN and bssfp GR/GRADIENT, with their SequenceName: localize finds their own
  // type (not se or gre) and says that the built-in model stores no bias for it (docs/classify.md:
  // the held-out seeds disagree), instead of applying the SE or GRE one.
  const auto dir = testing::scratch_dir();
  for (const std::string type : {"ssfse", "bssfp"}) {
    SCOPED_TRACE(type);
    const fs::path out = dir / type;
    ASSERT_TRUE(scanned(out, type, 400));
    const mri::DicomMetadata meta = mri::scan_dicom(out / "dicom").series.front().frames.front().meta;
    EXPECT_EQ(meta.scanning_sequence, type == "bssfp" ? "GR" : "SE");
    EXPECT_EQ(meta.echo_pulse_sequence, type == "bssfp" ? "GRADIENT" : "SPIN");
    EXPECT_FALSE(mri::CapsuleLocalizer::with_default_model().readout_bias_px(type, 400.0).has_value());
    const auto r = run_command(mrnav_cmd("localize " + quoted(out / "dicom") + " --json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_FALSE(j.empty()) << r.out;  // the steel sphere's artifact at least
    for (const auto& o : j) {
      EXPECT_TRUE(o["readout_correction_mm"].is_null()) << o.dump();
      const std::string note = o["readout_correction_note"].get<std::string>();
      EXPECT_NE(note.find("no readout bias for " + type), std::string::npos) << note;
    }
    // With a model that stores one, the same series is corrected without flags.
    auto model = nlohmann::json::parse(mri::default_capsule_model_text());
    model["training"]["readout_bias"][type] = {{"px", 0.5}, {"hz", 200.0}};
    std::ofstream(dir / "model.json") << model.dump();
    const auto c = run_command(mrnav_cmd("localize " + quoted(out / "dicom") + " --json --model " + quoted(dir / "model.json")));
    ASSERT_EQ(c.exit_code, 0) << c.err;
    const auto k = nlohmann::json::parse(c.out);
    ASSERT_FALSE(k.empty());
    ASSERT_TRUE(k.at(0)["readout_correction_mm"].is_array()) << k.at(0).dump();
    const Volume<float> volume = mri::read_localize_input(out / "dicom");
    // -hz / BW pixels along +x
    EXPECT_NEAR(k.at(0)["readout_correction_mm"][0].get<double>(),
                -200.0 / meta.pixel_bandwidth_Hz_per_pixel * volume.geometry().spacing_m[0] * 1e3 * volume.geometry().direction(0, 0), 1e-9);
  }
}

TEST(LocalizeCli, ReadoutCorrectionFromFlagsOnNrrd) {
  const auto dir = testing::scratch_dir();
  std::mt19937 rng(4321);
  const auto scene = classify::random_scene(classify::default_scene_geometry(), 1, 3, rng);
  const Volume<float> volume = classify::render_scene(scene, 3);
  write_nrrd(volume, dir / "scan.nrrd");
  // NRRD carries no readout tags: no correction, and the JSON says so.
  auto r = run_command(mrnav_cmd("localize " + quoted(dir / "scan.nrrd") + " --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  ASSERT_FALSE(j.empty());
  for (const auto& o : j) {
    EXPECT_TRUE(o["readout_correction_mm"].is_null()) << o.dump();
    EXPECT_NE(o["readout_correction_note"].get<std::string>().find("NRRD"), std::string::npos) << o.dump();
  }
  // Two of the three flags are not enough either.
  r = run_command(mrnav_cmd("localize " + quoted(dir / "scan.nrrd") + " --json --readout-axis y --bandwidth-hz-per-px 130"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out).at(0)["readout_correction_mm"].is_null());
  // All three: the built-in model's GRE bias at 130 Hz/px along -y (index axis 1), in mm of that axis' voxels.
  r = run_command(mrnav_cmd("localize " + quoted(dir / "scan.nrrd") + " --json --readout-axis -y --bandwidth-hz-per-px 130 --sequence gre"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  const double px = *mri::CapsuleLocalizer::with_default_model().readout_bias_px("gre", 130.0);
  const Eigen::Vector3d axis_y = volume.geometry().direction.col(1);
  const Eigen::Vector3d expected_mm = px * volume.geometry().spacing_m[1] * 1e3 * axis_y;  // -(px * voxel * -y)
  for (const auto& o : j) {
    ASSERT_TRUE(o["readout_correction_mm"].is_array()) << o.dump();
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(o["readout_correction_mm"][a].get<double>(), expected_mm[a], 1e-9) << o.dump();
    for (const char* key : {"centroid_mm", "volume_mm3", "mean_intensity", "class", "score"}) EXPECT_TRUE(o.contains(key)) << key;
  }
  const auto table = run_command(mrnav_cmd("localize " + quoted(dir / "scan.nrrd") + " --readout-axis -y --bandwidth-hz-per-px 130 --sequence gre"));
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("readout correction"), std::string::npos) << table.out;
}

TEST(LocalizeCli, BadReadoutFlagsExitTwo) {
  const auto dir = testing::scratch_dir();
  write_nrrd(mri::synthetic_training_set(1, 2).front().volume, dir / "scan.nrrd");
  for (const char* flags : {"--readout-axis w", "--readout-axis xy", "--readout-axis", "--bandwidth-hz-per-px 0",
                            "--bandwidth-hz-per-px -260", "--bandwidth-hz-per-px abc", "--bandwidth-hz-per-px inf",
                            "--sequence epi", "--sequence GRE"}) {
    const auto r = run_command(mrnav_cmd("localize " + quoted(dir / "scan.nrrd") + " --json " + flags));
    EXPECT_EQ(r.exit_code, 2) << flags << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << flags << ": " << r.out;
  }
}

TEST(LocalizeCli, RealHeadScanHasNoCapsule) {
  // A real Siemens qT2 head series (2 slices of the TE 40 ms echo): air and
  // anatomy, no magnetic object. The synthetic-trained model must not call
  // anything in it a capsule.
  MRNAV_REQUIRE_SHARED(series, "dicom/dcmstack/2D_16Echo_qT2");
  const auto dir = testing::scratch_dir();
  for (const auto& e : fs::directory_iterator(series)) {
    if (e.path().filename().string().rfind("TE_40_", 0) == 0) fs::create_symlink(e.path(), dir / e.path().filename());
  }
  const auto r = run_command(mrnav_cmd("localize " + quoted(dir) + " --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j.empty());  // the air around the head at least
  for (const auto& o : j) EXPECT_NE(o["class"], "capsule") << o.dump();
}

TEST(LocalizeCli, RealSeriesWithZeroedPixelsIsRefused) {
  // Philips enhanced MR MPRAGE stripped to all-zero pixels (geometry intact): a constant volume.
  MRNAV_REQUIRE_SHARED(file, "dicom/nibabel/philips_mprage.dcm.gz");
  const auto r = run_command(mrnav_cmd("localize " + quoted(file)));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("constant image"), std::string::npos) << r.err;
}

// Every object's score says its class, whatever the method.
void expect_class_follows_score(const nlohmann::json& objects) {
  for (const auto& o : objects) EXPECT_EQ(o["class"] == "capsule", o["score"].get<double>() > 0.0) << o.dump();
}

TEST(LocalizeCli, ModelMethodFitsTheScannedCapsule) {
  // `mrnav scan` writes everything the model needs (B0, TE, TR, flip, bandwidth, readout, GR, 2D):
  // auto fits the capsule's artifact (the object as the scene has it) where the SVM lists the
  // artifact's parts, one of them "capsule" 0.8 mm off (measured), the other a refused 18 cm3 blob.
  MRNAV_SKIP_UNDER_ASAN("a 128x128 scan and the model's templates");
  const auto dir = testing::scratch_dir();
  const auto scan = run_command(mrnav_cmd("scan --example ferrofluid --sequence gre --out " + quoted(dir / "scan")));
  ASSERT_EQ(scan.exit_code, 0) << scan.err;
  const nlohmann::json report = json::parse_file(dir / "scan" / "scan.json");
  nlohmann::json object = report["scene"]["objects"][0];
  object["medium"] = report["scene"]["bodies"].back()["material"];
  std::ofstream(dir / "capsule.json") << object.dump();
  const Eigen::Vector3d truth_mm(object["center_mm"][0].get<double>(), object["center_mm"][1].get<double>(),
                                 object["center_mm"][2].get<double>());

  const auto r = run_command(mrnav_cmd("localize " + quoted(dir / "scan" / "dicom") + " --json --object " + quoted(dir / "capsule.json")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("method: model"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  expect_class_follows_score(j);
  int capsules = 0;
  for (const auto& o : j) {
    EXPECT_EQ(o["method"], "model");
    if (o["class"] != "capsule") continue;
    ++capsules;
    const Eigen::Vector3d c(o["centroid_mm"][0].get<double>(), o["centroid_mm"][1].get<double>(), o["centroid_mm"][2].get<double>());
    // In plane (a single 2D slice does not tell the height): measured 0.45 mm on 1.02 mm pixels; the
    // phantom's own susceptibility field is not in the model.
    EXPECT_LT((c - truth_mm).head<2>().norm(), 0.75) << o.dump();
    ASSERT_TRUE(o["uncertainty_mm"].is_array());
    EXPECT_GT(o["uncertainty_mm"][0].get<double>(), 0.0);
    for (const char* key : {"residual", "explained", "iterations", "moment_A_m2"}) EXPECT_TRUE(o["fit"].contains(key)) << key;
  }
  EXPECT_EQ(capsules, 1) << r.out;

  const auto svm = run_command(mrnav_cmd("localize " + quoted(dir / "scan" / "dicom") + " --json --method svm"));
  ASSERT_EQ(svm.exit_code, 0) << svm.err;
  expect_class_follows_score(nlohmann::json::parse(svm.out));

  // Without --object the navigation capsule's core (28 mm3 sphere) stands in for this capsule's
  // 63 mm3 cylinder: fitting the moment too finds it (measured 0.26 mm off, 1.34e-3 of its 1.50e-3 A m2).
  const auto moment = run_command(mrnav_cmd("localize " + quoted(dir / "scan" / "dicom") + " --json --fit-moment"));
  ASSERT_EQ(moment.exit_code, 0) << moment.err;
  const auto jm = nlohmann::json::parse(moment.out);
  expect_class_follows_score(jm);
  const double true_moment = 23873.0 * 3.14159265 * 4e-6 * 5e-3;  // mu0 Ms 30 mT over the 2 mm x 5 mm core
  int found = 0;
  for (const auto& o : jm) {
    if (o["class"] != "capsule") continue;
    ++found;
    const Eigen::Vector3d c(o["centroid_mm"][0].get<double>(), o["centroid_mm"][1].get<double>(), o["centroid_mm"][2].get<double>());
    EXPECT_LT((c - truth_mm).head<2>().norm(), 0.75) << o.dump();
    const double m = o["fit"]["moment_A_m2"].get<double>();
    EXPECT_GT(m, true_moment / 1.5) << o.dump();  // the grid's last step is a factor sqrt(2)
    EXPECT_LT(m, true_moment * 1.5) << o.dump();
  }
  EXPECT_EQ(found, 1) << moment.out;
}

TEST(LocalizeCli, ModelMethodNamesWhatIsMissing) {
  const auto dir = testing::scratch_dir();
  Volume<float> v(VolumeGeometry{{16, 16, 4}});
  for (std::size_t i = 0; i < v.voxels().size(); ++i) v.voxels()[i] = static_cast<float>(100 + i % 7);
  write_nrrd(v, dir / "v.nrrd");
  const auto r = run_command(mrnav_cmd("localize " + quoted(dir / "v.nrrd") + " --method model"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("TE"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--readout-axis"), std::string::npos) << r.err;
  const auto bad = run_command(mrnav_cmd("localize " + quoted(dir / "v.nrrd") + " --method fit"));
  EXPECT_EQ(bad.exit_code, 2);
  std::ofstream(dir / "object.json") << R"({"shape": "sphere", "radius_mm": -1, "material": "chrome_steel"})";
  const auto obj = run_command(mrnav_cmd("localize " + quoted(dir / "v.nrrd") + " --object " + quoted(dir / "object.json")));
  EXPECT_EQ(obj.exit_code, 2);
  EXPECT_NE(obj.err.find("object.json"), std::string::npos) << obj.err;
}

TEST(LocalizeCli, ModelFindsNoCapsuleInARealHeadScanNorAnEmptyPhantom) {
  // NEMA's MR1 head (pydicom's MR_small: Toshiba SE, 64x64, 0.8 mm slice) lacks B0, the readout and
  // the bandwidth: given by flags, the model calls none of its objects a capsule, for the navigation
  // capsule and for a 2 mm steel sphere.
  MRNAV_REQUIRE_SHARED(head, "dicom/pydicom/MR_small.dcm");
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "steel.json") << R"({"shape": "sphere", "radius_mm": 1, "material": "chrome_steel"})";
  for (const std::string& object : {std::string(), " --object " + quoted(dir / "steel.json")}) {
    const auto r = run_command(mrnav_cmd("localize " + quoted(head) + " --json --method model --acquisition 2d --b0-t 1.5 " +
                                         "--readout-axis x --bandwidth-hz-per-px 150 --sequence se" + object));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_FALSE(j.empty());  // the air around the head is segmented
    expect_class_follows_score(j);
    for (const auto& o : j) EXPECT_NE(o["class"], "capsule") << o.dump();
  }
  // A water phantom with nothing in it, as `mrnav scan` images it (GRE, every tag written).
  std::ofstream(dir / "empty.json") << R"({"b0_T": 3.0, "bodies": [{"shape": "box", "size_mm": [100, 100, 60], "material": "water"}], "objects": []})";
  const auto scan = run_command(mrnav_cmd("scan " + quoted(dir / "empty.json") + " --sequence gre --matrix 64x64 --out " + quoted(dir / "scan")));
  ASSERT_EQ(scan.exit_code, 0) << scan.err;
  const auto r = run_command(mrnav_cmd("localize " + quoted(dir / "scan" / "dicom") + " --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("method: model"), std::string::npos) << r.err;
  for (const auto& o : nlohmann::json::parse(r.out)) EXPECT_NE(o["class"], "capsule") << o.dump();
}

}  // namespace
}  // namespace mrnav
