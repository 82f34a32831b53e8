// `mrnav localize` taking the readout bias off a capsule centroid: a simulator
// volume (sim/training_volumes.hpp) with a known ferrofluid sphere, 3D GRE at
// a low pixel bandwidth (100 Hz/px, where the off-resonance shift along the
// readout is largest), written as a DICOM series that carries the readout
// tags a scanner writes: InPlanePhaseEncodingDirection COL (readout along the
// rows, +x here), PixelBandwidth and ScanningSequence GR.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/constants.hpp"
#include "mri/dicom_series.hpp"
#include "mri/dicom_writer.hpp"
#include "mri/localize_readout.hpp"
#include "sim/training_volumes.hpp"
#include "tests/testing/sanitizers.hpp"
#include "tests/testing/test_paths.hpp"

// DCMTK headers define macros; keep them last.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dctk.h>

namespace mrnav::sim {
namespace {
namespace fs = std::filesystem;
using testing::mrnav_cmd;
using testing::quoted;
using testing::run_command;

// mrnav's writer, given no DicomWriteOptions, leaves the phase-encoding direction out and writes
// ScanningSequence RM; set them as a scanner would.
void add_scanner_readout_tags(const mri::WrittenSeries& series, const char* phase_encoding, const char* scanning) {
  for (const fs::path& file : series.files) {
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(file.c_str()).good()) << file;
    ASSERT_TRUE(ff.loadAllDataIntoMemory().good()) << file;  // the pixels too: the file is rewritten in place
    ASSERT_TRUE(ff.getDataset()->putAndInsertString(DCM_InPlanePhaseEncodingDirection, phase_encoding).good());
    ASSERT_TRUE(ff.getDataset()->putAndInsertString(DCM_ScanningSequence, scanning).good());
    ASSERT_TRUE(ff.saveFile(file.c_str(), EXS_LittleEndianExplicit).good()) << file;
  }
}

// The capsule closest to `truth` in `mrnav localize --json` output.
Eigen::Vector3d capsule_near(const nlohmann::json& objects, const Eigen::Vector3d& truth_mm, nlohmann::json* object) {
  Eigen::Vector3d best = Eigen::Vector3d::Constant(1e9);
  for (const auto& o : objects) {
    if (o["class"] != "capsule") continue;
    const Eigen::Vector3d c(o["centroid_mm"][0].get<double>(), o["centroid_mm"][1].get<double>(), o["centroid_mm"][2].get<double>());
    if ((c - truth_mm).norm() < (best - truth_mm).norm()) best = c, *object = o;
  }
  return best;
}

TEST(LocalizeReadoutSim, CorrectedCentroidIsCloserToTheCapsuleThanTheRawOne) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "a 64x64x20 simulator volume takes minutes under ASan; the Release suite runs this test "
                  "(LocalizeReadout.* covers the correction code under ASan)";
#endif
  // A 60 mm agarose box in air with a ferrofluid sphere (r 0.7 mm) 4-5 mm off centre; axial 3D GRE,
  // 64 x 64 x 20 voxels of 1.25 mm, TE 10 ms, flip 20 deg, 100 Hz/px (readout along +x).
  TrainingAcquisition a = training_acquisition(TrainingAcquisition::Kind::kGre3d, mri::Plane::kAxial, 64, 1.25e-3, 20,
                                               1.25e-3, 10e-3, 25e-3, 20.0 * kPi / 180.0, 100.0);
  a.snr = 40.0;
  Scene scene = phantom_box(Eigen::Vector3d(0.06, 0.06, 0.06), "agarose");
  const Eigen::Vector3d truth_m(-0.004, 0.003, 0.0);
  scene.objects.push_back(ferrofluid_sphere(truth_m, 0.7e-3));
  const SimulatedVolume v = image_training_scene({scene, a}, "readout", 20);
  ASSERT_EQ(v.read_axis, Eigen::Vector3d::UnitX());
  ASSERT_EQ(v.labelled.volume.geometry().direction, Eigen::Matrix3d::Identity());

  const auto dir = testing::scratch_dir();
  mri::DicomWriteOptions w;
  w.meta.sequence_name = "gre3d";
  w.meta.pixel_bandwidth_Hz_per_pixel = v.bandwidth_Hz_per_px;
  w.meta.echo_time_s = v.te_s;
  const mri::WrittenSeries series = mri::write_dicom_series(v.labelled.volume, dir / "series", w);
  add_scanner_readout_tags(series, "COL", "GR");

  // What the header gives: readout along the rows (+x, index axis 0), the bandwidth, GRE.
  const mri::ReadoutInfo info = mri::readout_from_dicom(dir / "series", mri::read_single_volume(dir / "series").geometry());
  ASSERT_TRUE(info.complete()) << info.axis_note << " | " << info.bandwidth_note << " | " << info.sequence_note;
  EXPECT_EQ(info.axis, 0);
  EXPECT_EQ(info.sign, 1.0);
  EXPECT_NEAR(info.bandwidth_Hz_per_px, v.bandwidth_Hz_per_px, 1e-6);
  EXPECT_EQ(info.sequence_type, "gre");

  const auto corrected_run = run_command(mrnav_cmd("localize " + quoted(dir / "series") + " --json"));
  const auto raw_run = run_command(mrnav_cmd("localize " + quoted(dir / "series") + " --json --readout-axis none"));
  ASSERT_EQ(corrected_run.exit_code, 0) << corrected_run.err;
  ASSERT_EQ(raw_run.exit_code, 0) << raw_run.err;
  nlohmann::json corrected_object, raw_object;
  const Eigen::Vector3d truth_mm = truth_m * 1e3;
  const Eigen::Vector3d corrected = capsule_near(nlohmann::json::parse(corrected_run.out), truth_mm, &corrected_object);
  const Eigen::Vector3d raw = capsule_near(nlohmann::json::parse(raw_run.out), truth_mm, &raw_object);
  ASSERT_LT((raw - truth_mm).norm(), 3.0) << raw_run.out;
  EXPECT_TRUE(raw_object["readout_correction_mm"].is_null());
  EXPECT_NE(raw_object["readout_correction_note"].get<std::string>().find("--readout-axis none"), std::string::npos);
  ASSERT_TRUE(corrected_object["readout_correction_mm"].is_array()) << corrected_object.dump();

  // The shift is along the readout only and equals the model's bias at this bandwidth.
  const double read_voxel_mm = 1.25;
  const auto& shift = corrected_object["readout_correction_mm"];
  const double expected_px = *mri::CapsuleLocalizer::with_default_model().readout_bias_px("gre", v.bandwidth_Hz_per_px);
  EXPECT_NEAR(shift[0].get<double>(), -expected_px * read_voxel_mm, 1e-9);
  EXPECT_EQ(shift[1].get<double>(), 0.0);
  EXPECT_EQ(shift[2].get<double>(), 0.0);
  EXPECT_NEAR((corrected - raw - Eigen::Vector3d(shift[0].get<double>(), 0, 0)).norm(), 0.0, 1e-9);

  // Raw, this sphere's artifact centroid sits -0.40 px along the readout (measured at 100 Hz/px,
  // -36 Hz x px: -0.25 px at 150, -0.13 px at 260 Hz/px, i.e. the 1/bandwidth of an off-resonance
  // shift); the model stores the median over its training objects, -29 Hz x px, so -0.29 px here
  // (measured: corrected -0.10 px, 3D error 0.50 -> 0.14 mm). The corrected centroid is closer to the
  // capsule; along the readout it is left within 0.3 px (0.37 mm): the residual is the difference of
  // this object's shift and the training median, |36 - 29| / 100 = 0.07 px, plus the ~0.05 px scatter
  // between positions in the probe; the bound leaves room for a median of another training set (the
  // previous model's, -57 Hz x px, left +0.17 px).
  const double raw_read_px = (raw - truth_mm).x() / read_voxel_mm;
  const double corrected_read_px = (corrected - truth_mm).x() / read_voxel_mm;
  std::cout << "readout offset: raw " << raw_read_px << " px, corrected " << corrected_read_px << " px; 3D error raw "
            << (raw - truth_mm).norm() << " mm, corrected " << (corrected - truth_mm).norm() << " mm\n";
  EXPECT_LT(raw_read_px, -0.2);  // the bias is there to correct
  EXPECT_LT((corrected - truth_mm).norm(), (raw - truth_mm).norm());
  EXPECT_LT(std::abs(corrected_read_px), 0.3);
  EXPECT_LT(std::abs(corrected_read_px), std::abs(raw_read_px));
}

}  // namespace
}  // namespace mrnav::sim
