// The readout information `mrnav localize` corrects the capsule centroids with
// (mri/localize_readout.hpp): sequence types from DICOM values, the flags'
// checks and overrides, the tags of the real series in ../shared/data/dicom,
// and the stored bias at a given bandwidth.

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "mri/dicom_series.hpp"
#include "mri/localize_readout.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::mri {
namespace {
namespace fs = std::filesystem;

std::string type_of(const std::string& echo_pulse, const std::string& scanning, const std::string& name) {
  std::string note;
  const std::string t = sequence_type_from_dicom(echo_pulse, scanning, name, note);
  EXPECT_FALSE(note.empty());
  return t;
}

TEST(LocalizeReadout, SequenceTypeFromDicomValues) {
  // The values of the real files in ../shared/data/dicom (their README) and mrnav's own.
  EXPECT_EQ(type_of("", "GR\\IR", "fl2d1"), "gre");        // Siemens TrioTim, decimal_rescale.dcm
  EXPECT_EQ(type_of("", "GR", "*fl3d1r_t70"), "gre");      // Siemens Prisma MIP
  EXPECT_EQ(type_of("", "SE", "se2d16"), "se");            // Siemens qT2 head series
  EXPECT_EQ(type_of("", "SE", ""), "se");                  // Toshiba MR_small
  EXPECT_EQ(type_of("GRADIENT", "", "T1TFE"), "gre");      // Philips enhanced MR MPRAGE
  EXPECT_EQ(type_of("SPIN", "", ""), "se");
  EXPECT_EQ(type_of("", "EP", "epfid2d1_64"), "");         // EPI: the shift runs along the phase encoding
  EXPECT_EQ(type_of("", "EP", "ep_b0"), "");
  EXPECT_EQ(type_of("", "RM", "gre"), "gre");              // mrnav's writer: research mode, its preset name
  EXPECT_EQ(type_of("", "RM", "se"), "se");
  EXPECT_EQ(type_of("", "RM", "tse"), "");                 // turbo spin echo: no stored bias fits
  EXPECT_EQ(type_of("", "RM", "bssfp"), "bssfp");          // single-shot FSE and bSSFP have their own bias
  EXPECT_EQ(type_of("", "RM", "ssfse"), "ssfse");
  EXPECT_EQ(type_of("SPIN", "SE", "ssfse"), "ssfse");       // mrnav scan --sequence ssfse
  EXPECT_EQ(type_of("GRADIENT", "GR", "bssfp"), "bssfp");   // mrnav scan --sequence bssfp
  EXPECT_EQ(type_of("", "GR", "*tfi2d1_12"), "bssfp");      // Siemens TrueFISP
  EXPECT_EQ(type_of("GRADIENT", "", "ssfse"), "gre");       // the classes disagree: the tag decides
  EXPECT_EQ(type_of("", "GR\\SE", "grase"), "");           // both: neither
  EXPECT_EQ(type_of("BOTH", "", ""), "");
}

TEST(LocalizeReadout, FlagsAreCheckedAndOverrideTheFile) {
  for (const char* bad : {"q", "xy", "X", "", "1"}) {
    ReadoutOverrides o;
    o.axis = bad;
    EXPECT_THROW(validate(o), Error) << bad;
  }
  for (const double bad : {0.0, -100.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    ReadoutOverrides o;
    o.bandwidth_Hz_per_px = bad;
    EXPECT_THROW(validate(o), Error) << bad;
  }
  ReadoutOverrides seq;
  seq.sequence_type = "epi";
  EXPECT_THROW(validate(seq), Error);
  seq.sequence_type = "ssfse";
  EXPECT_NO_THROW(validate(seq));

  ReadoutOverrides o;
  o.axis = "-y";
  o.bandwidth_Hz_per_px = 130.0;
  o.sequence_type = "gre";
  const ReadoutInfo info = apply_overrides(readout_unknown("NRRD"), o);
  EXPECT_TRUE(info.complete());
  EXPECT_EQ(info.axis, 1);
  EXPECT_EQ(info.sign, -1.0);
  EXPECT_EQ(info.bandwidth_Hz_per_px, 130.0);
  EXPECT_EQ(info.axis_note, "--readout-axis");
  ReadoutOverrides none;
  none.axis = "none";
  EXPECT_FALSE(apply_overrides(info, none).complete());
  EXPECT_FALSE(readout_unknown("NRRD").complete());
}

TEST(LocalizeReadout, StoredBiasScalesWithTheBandwidth) {
  CapsuleLocalizer localizer = CapsuleLocalizer::with_default_model();
  const json::Json& bias = localizer.model().training_report()["readout_bias"];
  ASSERT_TRUE(bias.contains("gre") && bias["gre"].contains("hz"));
  const double hz = bias["gre"]["hz"].get<double>();
  EXPECT_DOUBLE_EQ(*localizer.readout_bias_px("gre", 100.0), hz / 100.0);
  EXPECT_DOUBLE_EQ(*localizer.readout_bias_px("gre", 400.0), hz / 400.0);
  EXPECT_DOUBLE_EQ(*localizer.readout_bias_px("gre", std::nan("")), bias["gre"]["px"].get<double>());
  EXPECT_FALSE(localizer.readout_bias_px("ssfse", 100.0).has_value());

  // Applied along the readout direction only, as the shift added to the raw centroid.
  VolumeGeometry g;
  g.dims = {16, 16, 4};
  g.spacing_m = Eigen::Vector3d(1.2e-3, 0.8e-3, 2e-3);
  ReadoutInfo info;
  info.axis = 1;
  info.sign = -1.0;
  info.bandwidth_Hz_per_px = 100.0;
  info.sequence_type = "gre";
  const ReadoutCorrection c = apply_readout_correction(localizer, info, g);
  ASSERT_TRUE(c.shift_m.has_value()) << c.note;
  EXPECT_NEAR((*c.shift_m - Eigen::Vector3d(0, hz / 100.0 * 0.8e-3, 0)).norm(), 0.0, 1e-15);
  info.sequence_type.clear();
  info.sequence_note = "unknown";
  const ReadoutCorrection none = apply_readout_correction(localizer, info, g);
  EXPECT_FALSE(none.shift_m.has_value());
  EXPECT_NE(none.note.find("sequence: unknown"), std::string::npos) << none.note;
}

TEST(LocalizeReadout, RealSiemensSeriesTags) {
  // qT2 head series: InPlanePhaseEncodingDirection ROW (readout down the columns: IOP's column
  // cosines, the volume's y axis), PixelBandwidth 420, ScanningSequence SE.
  MRNAV_REQUIRE_SHARED(series, "dicom/dcmstack/2D_16Echo_qT2");
  const auto dir = testing::scratch_dir();
  for (const auto& e : fs::directory_iterator(series))
    if (e.path().filename().string().rfind("TE_40_", 0) == 0) fs::create_symlink(e.path(), dir / e.path().filename());
  const Volume<float> v = read_single_volume(dir);
  const ReadoutInfo info = readout_from_dicom(dir, v.geometry());
  EXPECT_TRUE(info.complete());
  EXPECT_EQ(info.axis, 1);
  EXPECT_EQ(info.sign, 1.0);
  EXPECT_EQ(info.bandwidth_Hz_per_px, 420.0);
  EXPECT_EQ(info.sequence_type, "se");

  // Siemens TrioTim FLASH: COL (readout along the rows, x), 482 Hz/px, GR\IR.
  MRNAV_REQUIRE_SHARED(flash, "dicom/nibabel/decimal_rescale.dcm");
  const ReadoutInfo f = readout_from_dicom(flash, read_single_volume(flash).geometry());
  EXPECT_EQ(f.axis, 0);
  EXPECT_EQ(f.bandwidth_Hz_per_px, 482.0);
  EXPECT_EQ(f.sequence_type, "gre");

  // Toshiba MR_small: SE but no InPlanePhaseEncodingDirection and no PixelBandwidth: no correction.
  MRNAV_REQUIRE_SHARED(small, "dicom/pydicom/MR_small.dcm");
  const ReadoutInfo s = readout_from_dicom(small, read_single_volume(small).geometry());
  EXPECT_FALSE(s.complete());
  EXPECT_EQ(s.axis, -1);
  EXPECT_NE(s.axis_note.find("InPlanePhaseEncodingDirection"), std::string::npos) << s.axis_note;
  EXPECT_NE(s.bandwidth_note.find("PixelBandwidth"), std::string::npos) << s.bandwidth_note;
  EXPECT_EQ(s.sequence_type, "se");
}

}  // namespace
}  // namespace mrnav::mri
