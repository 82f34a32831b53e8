// Every real file in ../shared/data/dicom (see its README.txt): its geometry,
// or its refusal with the reason. These are the series that ITK 5.2 turns
// into wrong volumes without complaint.

#include <gtest/gtest.h>

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dctk.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "core/error.hpp"
#include "mri/dicom_series.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::mri {
namespace {
namespace fs = std::filesystem;

std::string problems(const DicomSeries& s) {
  std::string out;
  for (const auto& p : s.problems) out += p + "\n";
  return out;
}

Eigen::Vector3d mm(double x, double y, double z) { return Eigen::Vector3d(x, y, z) * 1e-3; }

// DS values in these files carry 1e-4 mm or better; 1e-6 m leaves room for that.
constexpr double kTol_m = 1e-6;

TEST(SharedDicom, SignedPixelsIdenticalInEveryByteOrderAndVr) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/pydicom");
  std::vector<Volume<float>> volumes;
  for (const char* name : {"MR_small.dcm", "MR_small_implicit.dcm", "MR_small_bigendian.dcm"}) {
    const DicomScan s = scan_dicom(dir / name);
    ASSERT_EQ(s.series.size(), 1u) << name;
    const DicomSeries& series = s.series[0];
    ASSERT_TRUE(series.readable()) << name << ": " << problems(series);
    EXPECT_EQ(series.geometry.dims, (std::array<std::size_t, 3>{64, 64, 1}));
    EXPECT_NEAR((series.geometry.origin_m - mm(-83.9063, -91.2, 6.6406)).norm(), 0, kTol_m);
    EXPECT_NEAR(series.geometry.spacing_m[0], 0.3125e-3, 1e-12);
    EXPECT_NEAR(series.geometry.spacing_m[2], 0.8e-3, 1e-12);  // single slice: SliceThickness
    EXPECT_TRUE(series.geometry.direction.isIdentity(1e-12));
    EXPECT_NEAR(series.meta.echo_time_s, 0.240, 1e-12);
    volumes.push_back(read_volume(series));
  }
  // PixelRepresentation 1: stored values are Sint16, as DCMTK reads them directly.
  DcmFileFormat ff;
  ASSERT_TRUE(ff.loadFile((dir / "MR_small.dcm").c_str()).good());
  const Uint16* raw = nullptr;  // OW: 16-bit words, two's complement
  unsigned long count = 0;
  ASSERT_TRUE(ff.getDataset()->findAndGetUint16Array(DCM_PixelData, raw, &count).good());
  ASSERT_EQ(count, volumes[0].voxels().size());
  for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(volumes[0].voxels()[i], float(static_cast<std::int16_t>(raw[i]))) << i;
  // Explicit/implicit VR and big endian agree voxel for voxel.
  EXPECT_EQ(volumes[0].voxels(), volumes[1].voxels());
  EXPECT_EQ(volumes[0].voxels(), volumes[2].voxels());
}

TEST(SharedDicom, TheSameInstanceThreeTimesIsRefused) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/pydicom");
  std::vector<fs::path> files;
  for (const char* name : {"MR_small.dcm", "MR_small_implicit.dcm", "MR_small_bigendian.dcm"}) files.push_back(dir / name);
  const DicomScan s = scan_dicom(files);
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_NE(problems(s.series[0]).find("the same instance"), std::string::npos) << problems(s.series[0]);
}

TEST(SharedDicom, TriPlaneLocalizerIsRefusedOrSplitIntoPlanes) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/pydicom/MR2_localizer_triplane");
  const DicomScan s = scan_dicom(dir);
  ASSERT_EQ(s.series.size(), 3u);  // two tri-plane series and one single slice
  int refused = 0;
  for (const auto& series : s.series) {
    if (series.frames.size() == 3) {
      ++refused;
      EXPECT_FALSE(series.readable());
      EXPECT_NE(problems(series).find("3 orientations in one series"), std::string::npos) << problems(series);
      EXPECT_THROW(read_volume(series), Error);
    } else {
      EXPECT_TRUE(series.readable()) << problems(series);
    }
  }
  EXPECT_EQ(refused, 2);

  DicomReadOptions split;
  split.split_orientations = true;
  const DicomScan planes = scan_dicom(dir, split);
  ASSERT_EQ(planes.series.size(), 7u);
  for (const auto& series : planes.series) {
    EXPECT_TRUE(series.readable()) << problems(series);
    EXPECT_EQ(series.geometry.dims[2], 1u);
  }
}

TEST(SharedDicom, RadialSeriesIsRefused) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/pydicom/MR700_radial");
  const DicomScan s = scan_dicom(dir);
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_NE(problems(s.series[0]).find("7 orientations in one series"), std::string::npos) << problems(s.series[0]);
}

TEST(SharedDicom, MultiEchoSeriesSplitsByEchoAndRefusesTheMissingSlice) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/dcmstack/2D_16Echo_qT2");
  const DicomScan s = scan_dicom(dir);
  ASSERT_EQ(s.series.size(), 3u);
  EXPECT_EQ(s.non_dicom_files, 2u);  // the reference .nii.gz and .npy
  const DicomSeries& te20 = s.series[0];
  EXPECT_NEAR(te20.meta.echo_time_s, 0.020, 1e-12);
  EXPECT_FALSE(te20.readable());
  // Positions -33.708, -23.208, -2.208 mm: gaps 10.5 then 21 (slice -12.7 missing).
  EXPECT_NE(problems(te20).find("-33.7076, -23.2076, -2.20763 mm (gaps 10.5, 21 mm)"), std::string::npos)
      << problems(te20);
  for (int e : {1, 2}) {
    EXPECT_TRUE(s.series[e].readable()) << problems(s.series[e]);
    // From the positions, not SliceThickness (7) or a mean over a gap.
    EXPECT_NEAR(s.series[e].geometry.spacing_m[2], 10.5e-3, kTol_m);
  }

  DicomReadOptions gaps;
  gaps.allow_gaps = true;
  const DicomSeries resampled = scan_dicom(dir, gaps).series[0];
  ASSERT_TRUE(resampled.readable());
  EXPECT_EQ(resampled.geometry.dims[2], 4u);
  EXPECT_NEAR(resampled.geometry.spacing_m[2], 10.5e-3, kTol_m);
  EXPECT_EQ(resampled.positions_m.size(), 3u);
}

// Reads the 4x4 float64 C-order matrix of a .npy file.
Eigen::Matrix4d read_npy_4x4(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::uint16_t header_len = 0;
  std::memcpy(&header_len, d.data() + 8, 2);
  Eigen::Matrix4d m;
  const char* values = d.data() + 10 + header_len;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) std::memcpy(&m(r, c), values + 8 * (4 * r + c), 8);
  return m;
}

TEST(SharedDicom, TwoSliceEchoMatchesDcmstackReferenceAffine) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/dcmstack/2D_16Echo_qT2");
  std::vector<fs::path> files;
  for (const char* n : {"TE_40_SlcPos_-23.207628249046.dcm", "TE_40_SlcPos_-33.707626341697.dcm"}) files.push_back(dir / n);
  const DicomScan s = scan_dicom(files);
  ASSERT_EQ(s.series.size(), 1u);
  ASSERT_TRUE(s.series[0].readable()) << problems(s.series[0]);
  const VolumeGeometry& g = s.series[0].geometry;
  const Eigen::Matrix4d ras = read_npy_4x4(dir / "single_vol_aff.npy");  // mm, RAS, index order (row, col, slice)
  // dcmstack indexes (row j, column i, slice) with slices in the opposite order.
  for (double i : {0.0, 191.0}) {
    for (double j : {0.0, 191.0}) {
      for (double k : {0.0, 1.0}) {
        const Eigen::Vector4d ref = ras * Eigen::Vector4d(j, i, 1.0 - k, 1.0);
        const Eigen::Vector3d ref_lps_m = Eigen::Vector3d(-ref[0], -ref[1], ref[2]) * 1e-3;  // RAS -> LPS
        EXPECT_NEAR((g.index_to_patient({i, j, k}) - ref_lps_m).norm(), 0, kTol_m) << i << "," << j << "," << k;
      }
    }
  }
}

TEST(SharedDicom, EnhancedMultiFrameUsesPerFrameFunctionalGroups) {
  MRNAV_REQUIRE_SHARED(file, "dicom/nibabel/philips_mprage.dcm.gz");
  const DicomScan s = scan_dicom(file);  // gzip is inflated in memory
  ASSERT_EQ(s.series.size(), 1u);
  const DicomSeries& series = s.series[0];
  ASSERT_TRUE(series.readable()) << problems(series);
  EXPECT_EQ(series.geometry.dims, (std::array<std::size_t, 3>{256, 256, 176}));
  EXPECT_EQ(series.file_count, 1u);
  // PixelMeasuresSequence 1 x 1 mm; slice spacing from the per-frame positions.
  EXPECT_NEAR(series.geometry.spacing_m[0], 1e-3, 1e-9);
  EXPECT_NEAR(series.geometry.spacing_m[2], 1e-3, 2e-6);
  // PlaneOrientationSequence of frame 1: -0.0022011, 0.9978855, -0.0649590, ...
  // (normalised here: the stored cosines have a norm 2e-8 off one)
  EXPECT_NEAR(series.geometry.direction(1, 0), 0.99788552522659, 1e-7);
  EXPECT_NEAR(series.frames[0].rescale_slope, 2.1079365079365, 1e-9);  // PixelValueTransformationSequence
  EXPECT_NEAR(series.meta.echo_time_s, 3.513e-3, 1e-12);               // MREchoSequence
  EXPECT_NEAR(series.meta.repetition_time_s, 7.56930017471313e-3, 1e-12);
  EXPECT_NEAR(series.meta.flip_angle_rad, 7 * 3.14159265358979 / 180, 1e-9);
  EXPECT_NEAR(series.meta.pixel_bandwidth_Hz_per_pixel, 192.559494018554, 1e-9);  // functional group over top level
  EXPECT_NEAR(series.meta.field_strength_T, 3.0, 1e-12);
  // Frames are sorted along the normal whatever their order in the file.
  for (std::size_t k = 1; k < series.positions_m.size(); ++k) EXPECT_GT(series.positions_m[k], series.positions_m[k - 1]);
  const Volume<float> v = read_volume(series);
  EXPECT_EQ(v.voxels().size(), 256u * 256u * 176u);
}

TEST(SharedDicom, DecimalRescaleIsApplied) {
  MRNAV_REQUIRE_SHARED(file, "dicom/nibabel/decimal_rescale.dcm");
  const DicomScan s = scan_dicom(file);
  ASSERT_EQ(s.series.size(), 1u);
  ASSERT_TRUE(s.series[0].readable()) << problems(s.series[0]);
  const Volume<float> v = read_volume(s.series[0]);
  // The stored values, read by DCMTK directly: value = 2 * stored - 4096.
  DcmFileFormat ff;
  ASSERT_TRUE(ff.loadFile(file.c_str()).good());
  const Uint16* raw = nullptr;
  unsigned long count = 0;
  ASSERT_TRUE(ff.getDataset()->findAndGetUint16Array(DCM_PixelData, raw, &count).good());
  ASSERT_EQ(count, v.voxels().size());
  for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(v.voxels()[i], 2.0f * float(raw[i] & 0x0fff) - 4096.0f) << i;
}

TEST(SharedDicom, MosaicsAreRefusedWithTheReason) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/nibabel");
  for (const char* name : {"csa_slice_norm.dcm", "siemens_dwi_0.dcm.gz"}) {
    const DicomScan s = scan_dicom(dir / name);
    ASSERT_EQ(s.series.size(), 1u) << name;
    EXPECT_NE(problems(s.series[0]).find("Siemens MOSAIC"), std::string::npos) << name;
  }
  // nibabel stripped the pixels of this one: said so too.
  EXPECT_NE(problems(scan_dicom(dir / "csa_slice_norm.dcm").series[0]).find("no PixelData"), std::string::npos);
  // The oblique orientation is still read: row along x, column tilted ~26 deg.
  const DicomFrame f = scan_dicom(dir / "csa_slice_norm.dcm").series[0].frames[0];  // a copy: the scan is a temporary
  EXPECT_TRUE(f.has_geometry);
  EXPECT_GT(std::abs(f.column_direction.z()), 0.3);
}

TEST(SharedDicom, Jpeg2000IsRefusedNamingTheTransferSyntax) {
  MRNAV_REQUIRE_SHARED(file, "dicom/nibabel/slicethickness_empty_string.dcm");
  const DicomScan s = scan_dicom(file);
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_NE(problems(s.series[0]).find("JPEG 2000"), std::string::npos) << problems(s.series[0]);
  EXPECT_NE(problems(s.series[0]).find("1.2.840.10008.1.2.4.90"), std::string::npos);
  EXPECT_FALSE(std::isfinite(s.series[0].frames[0].slice_thickness_m));  // empty DS is "unknown", not 0
}

TEST(SharedDicom, WholeFolderListsEverySeries) {
  MRNAV_REQUIRE_SHARED(dir, "dicom");
  const DicomScan s = scan_dicom(dir);
  EXPECT_EQ(s.series.size(), 13u);
  EXPECT_TRUE(s.skipped.empty());
  std::size_t frames_files = 0;
  for (const auto& series : s.series) frames_files += series.file_count;
  // 3 MR_small + 7 triplane + 7 radial + 7 dcmstack + 5 nibabel = 29 DICOM files, the rest are not DICOM.
  EXPECT_EQ(s.files_seen - s.non_dicom_files, 29u);
  EXPECT_EQ(frames_files, 29u);
}

}  // namespace
}  // namespace mrnav::mri
