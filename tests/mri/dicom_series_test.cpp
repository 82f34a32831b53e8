// The series builder on series written here: round trips, geometry from
// positions, and each refusal with its reason.

#include "mri/dicom_series.hpp"

#include <gtest/gtest.h>

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dctk.h>

#include <fstream>
#include <random>

#include "core/error.hpp"
#include "core/units.hpp"
#include "mri/dicom_writer.hpp"
#include "mri/phantom_volume.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::mri {
namespace {
namespace fs = std::filesystem;

bool mentions(const DicomSeries& s, const std::string& word) {
  for (const auto& p : s.problems)
    if (p.find(word) != std::string::npos) return true;
  return false;
}

// 16-bit storage of floats: one quantisation step of the data range.
double quantisation_step(const Volume<float>& v) {
  const auto [lo, hi] = std::minmax_element(v.voxels().begin(), v.voxels().end());
  return (*hi - *lo) / 65535.0;
}

void expect_same_volume(const Volume<float>& a, const Volume<float>& b) {
  ASSERT_TRUE(a.geometry().approx_equal(b.geometry(), 1e-7, 1e-6));
  const double tol = 0.5 * quantisation_step(a) + 1e-3;  // rounding to the nearest stored value
  for (std::size_t i = 0; i < a.voxels().size(); ++i) ASSERT_NEAR(a.voxels()[i], b.voxels()[i], tol) << "voxel " << i;
}

struct Geometry {
  const char* name;
  VolumeGeometry grid;
};

std::vector<Geometry> test_geometries() {
  std::vector<Geometry> out;
  out.push_back({"axial", centred_geometry({32, 24, 7}, {0.8e-3, 0.8e-3, 3e-3})});
  // Non-square pixels: PixelSpacing (row, column) order is a classic swap bug.
  out.push_back({"anisotropic_oblique", centred_geometry({30, 20, 6}, {0.6e-3, 1.3e-3, 2.2e-3}, 0.4)});
  VolumeGeometry sag = centred_geometry({16, 20, 5}, {1e-3, 1.1e-3, 4e-3});
  sag.direction << 0, 0, -1, 1, 0, 0, 0, -1, 0;  // i -> +y, j -> -z, k -> -x = i x j: right-handed
  out.push_back({"sagittal", sag});
  VolumeGeometry double_oblique = centred_geometry({12, 12, 4}, {1.5e-3, 1.5e-3, 5e-3});
  double_oblique.direction = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  out.push_back({"double_oblique", double_oblique});
  return out;
}

TEST(DicomSeries, WriteReadRoundTripKeepsGeometryAndVoxels) {
  for (const Geometry& g : test_geometries()) {
    SCOPED_TRACE(g.name);
    const Volume<float> phantom = make_phantom_volume(g.grid);
    const auto dir = testing::scratch_dir() / g.name;
    write_dicom_series(phantom, dir);
    const DicomScan s = scan_dicom(dir);
    ASSERT_EQ(s.series.size(), 1u);
    ASSERT_TRUE(s.series[0].readable()) << s.series[0].problems.front();
    expect_same_volume(phantom, read_volume(s.series[0]));
  }
}

TEST(DicomSeries, LeftHandedVolumeReadsBackReorderedAlongTheNormal) {
  VolumeGeometry g = centred_geometry({6, 5, 4}, {1e-3, 1.2e-3, 3e-3});
  g.direction.col(2) *= -1;  // slices run against row x column
  const Volume<float> phantom = make_phantom_volume(g);
  const auto dir = testing::scratch_dir() / "left";
  write_dicom_series(phantom, dir);
  const Volume<float> back = read_single_volume(dir);
  // Same voxels in space: back(i, j, k) is phantom(i, j, nz-1-k), at the same patient position.
  const std::size_t nz = g.dims[2];
  for (std::size_t k = 0; k < nz; ++k) {
    const Eigen::Vector3d p = back.geometry().index_to_patient(Eigen::Vector3d(2, 3, double(k)));
    const Eigen::Vector3d q = g.index_to_patient(Eigen::Vector3d(2, 3, double(nz - 1 - k)));
    EXPECT_NEAR((p - q).norm(), 0, 1e-9);
    EXPECT_NEAR(back(2, 3, k), phantom(2, 3, nz - 1 - k), 0.5 * quantisation_step(phantom) + 1e-3);
  }
  EXPECT_GT(back.geometry().direction.determinant(), 0);
}

TEST(DicomSeries, Uint16VolumesAreStoredWithoutRescale) {
  Volume<std::uint16_t> v(centred_geometry({8, 8, 3}, {1e-3, 1e-3, 2e-3}));
  for (std::size_t i = 0; i < v.voxels().size(); ++i) v.voxels()[i] = static_cast<std::uint16_t>(i * 311 % 65536);
  const auto dir = testing::scratch_dir() / "u16";
  write_dicom_series(v, dir);
  const Volume<float> back = read_single_volume(dir);
  for (std::size_t i = 0; i < v.voxels().size(); ++i) ASSERT_EQ(back.voxels()[i], float(v.voxels()[i]));
}

TEST(DicomSeries, FileOrderDoesNotMatter) {
  const Volume<float> phantom = make_phantom_volume(centred_geometry({16, 16, 9}, {1e-3, 1e-3, 2e-3}, 0.2));
  const auto dir = testing::scratch_dir();
  const WrittenSeries w = write_dicom_series(phantom, dir / "written");
  // Copy under shuffled names, some in a subfolder: order must come from positions.
  std::vector<fs::path> files = w.files;
  std::mt19937 rng(42);
  std::shuffle(files.begin(), files.end(), rng);
  fs::create_directories(dir / "shuffled" / "sub");
  for (std::size_t n = 0; n < files.size(); ++n) {
    const fs::path target = dir / "shuffled" / (n % 2 ? "sub" : "") / ("x" + std::to_string(n));
    fs::copy_file(files[n], target);
  }
  expect_same_volume(phantom, read_single_volume(dir / "shuffled"));
}

TEST(DicomSeries, MissingSliceIsRefusedListingPositions) {
  const Volume<float> phantom = make_phantom_volume(centred_geometry({16, 16, 6}, {1e-3, 1e-3, 2.5e-3}));
  const auto dir = testing::scratch_dir() / "gap";
  const WrittenSeries w = write_dicom_series(phantom, dir);
  fs::remove(w.files[2]);
  const DicomScan s = scan_dicom(dir);
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_FALSE(s.series[0].readable());
  EXPECT_TRUE(mentions(s.series[0], "missing slices or uneven gaps")) << s.series[0].problems.front();
  EXPECT_TRUE(mentions(s.series[0], "gaps 2.5, 5, 2.5, 2.5 mm")) << s.series[0].problems.front();
  EXPECT_THROW(read_volume(s.series[0]), Error);
}

TEST(DicomSeries, AllowGapsResamplesOntoTheRegularGrid) {
  // Voxel values linear in k: linear interpolation restores the missing slice exactly.
  Volume<float> ramp(centred_geometry({4, 4, 6}, {1e-3, 1e-3, 2.5e-3}));
  for (std::size_t k = 0; k < 6; ++k)
    for (std::size_t j = 0; j < 4; ++j)
      for (std::size_t i = 0; i < 4; ++i) ramp(i, j, k) = float(100 * k + i);
  const auto dir = testing::scratch_dir() / "gap";
  const WrittenSeries w = write_dicom_series(ramp, dir);
  fs::remove(w.files[2]);
  DicomReadOptions o;
  o.allow_gaps = true;
  const DicomScan s = scan_dicom(dir, o);
  ASSERT_TRUE(s.series[0].readable());
  ASSERT_EQ(s.series[0].notes.size(), 1u);
  EXPECT_NE(s.series[0].notes[0].find("resampled 5 slices"), std::string::npos) << s.series[0].notes[0];
  expect_same_volume(ramp, read_volume(s.series[0], o));
}

TEST(DicomSeries, AllowGapsInterpolatesEvenWhenTheSliceCountFits) {
  // Slices at 0, 1 and 2.4 mm: gaps 1 and 1.4 round to a 3-slice grid at 0, 1.2, 2.4 mm,
  // so the middle frame must be interpolated, not copied.
  const auto dir = testing::scratch_dir();
  DicomWriteOptions w;
  w.meta.series_uid = "1.2.826.0.1.3680043.2.1125.999.4";
  auto signal_100_per_mm = [](VolumeGeometry g) {
    Volume<float> v(g);
    for (std::size_t k = 0; k < g.dims[2]; ++k)
      for (std::size_t n = 0; n < g.dims[0] * g.dims[1]; ++n)
        v.slice_data(k)[n] = float(1e5 * g.index_to_patient({0, 0, double(k)}).z());
    return v;
  };
  VolumeGeometry a = centred_geometry({4, 4, 2}, {1e-3, 1e-3, 1e-3});
  a.origin_m.z() = 0.0;
  VolumeGeometry b = a;
  b.dims[2] = 1;
  b.origin_m.z() = 2.4e-3;
  write_dicom_series(signal_100_per_mm(a), dir / "a", w);
  write_dicom_series(signal_100_per_mm(b), dir / "b", w);
  DicomReadOptions o;
  o.allow_gaps = true;
  const DicomScan s = scan_dicom(dir, o);
  ASSERT_EQ(s.series.size(), 1u);
  ASSERT_TRUE(s.series[0].readable()) << s.series[0].problems.front();
  EXPECT_TRUE(s.series[0].resampled);
  const Volume<float> v = read_volume(s.series[0], o);
  ASSERT_EQ(v.dims()[2], 3u);
  EXPECT_NEAR(v.geometry().spacing_m[2], 1.2e-3, 1e-9);
  // 16-bit storage of 0..240: steps of 240/65535.
  EXPECT_NEAR(v(1, 1, 1), 120.0, 0.01);
  EXPECT_NEAR(v(1, 1, 2), 240.0, 0.01);
}

TEST(DicomSeries, SeveralOrientationsInOneSeriesAreRefusedOrSplit) {
  const auto dir = testing::scratch_dir();
  DicomWriteOptions w;
  w.meta.series_uid = "1.2.826.0.1.3680043.2.1125.999.1";  // both planes claim one series
  write_dicom_series(make_phantom_volume(centred_geometry({8, 8, 1}, {2e-3, 2e-3, 5e-3})), dir / "axial", w);
  VolumeGeometry coronal = centred_geometry({8, 8, 1}, {2e-3, 2e-3, 5e-3});
  coronal.direction << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  write_dicom_series(make_phantom_volume(coronal), dir / "coronal", w);

  DicomScan s = scan_dicom(dir);
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_TRUE(mentions(s.series[0], "2 orientations in one series")) << s.series[0].problems.front();
  EXPECT_TRUE(mentions(s.series[0], "coronal/slice_0001.dcm"));

  DicomReadOptions split;
  split.split_orientations = true;
  s = scan_dicom(dir, split);
  ASSERT_EQ(s.series.size(), 2u);
  for (const auto& part : s.series) EXPECT_TRUE(part.readable());
}

TEST(DicomSeries, InconsistentMatrixSizesAreRefused) {
  const auto dir = testing::scratch_dir();
  DicomWriteOptions w;
  w.meta.series_uid = "1.2.826.0.1.3680043.2.1125.999.2";
  VolumeGeometry a = centred_geometry({8, 8, 1}, {1e-3, 1e-3, 2e-3});
  VolumeGeometry b = centred_geometry({10, 8, 1}, {1e-3, 1e-3, 2e-3});
  b.origin_m.z() += 2e-3;
  write_dicom_series(make_phantom_volume(a), dir / "a", w);
  write_dicom_series(make_phantom_volume(b), dir / "b", w);
  const DicomScan s = scan_dicom(dir);
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_TRUE(mentions(s.series[0], "inconsistent matrix sizes: 10x8 in")) << s.series[0].problems.front();
}

TEST(DicomSeries, DuplicatePositionsAreRefused) {
  const auto dir = testing::scratch_dir();
  DicomWriteOptions w;
  w.meta.series_uid = "1.2.826.0.1.3680043.2.1125.999.3";
  const Volume<float> v = make_phantom_volume(centred_geometry({8, 8, 2}, {1e-3, 1e-3, 2e-3}));
  write_dicom_series(v, dir / "a", w);
  write_dicom_series(v, dir / "b", w);  // same positions, new SOP instances
  const DicomScan s = scan_dicom(dir);
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_TRUE(mentions(s.series[0], "duplicate slice positions")) << s.series[0].problems.front();
}

TEST(DicomSeries, CorruptFilesAreSkippedAndNonDicomCounted) {
  const auto dir = testing::scratch_dir();
  const WrittenSeries w = write_dicom_series(make_phantom_volume(centred_geometry({16, 16, 3}, {1e-3, 1e-3, 2e-3})), dir / "s");
  std::ofstream(dir / "s" / "README.txt") << "not an image\n";
  // Cut the last slice in the middle of its header.
  fs::resize_file(w.files[2], 300);
  const DicomScan s = scan_dicom(dir);
  EXPECT_EQ(s.non_dicom_files, 1u);
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_NE(s.skipped[0].find("slice_0003.dcm"), std::string::npos) << s.skipped[0];
  ASSERT_EQ(s.series.size(), 1u);
  EXPECT_EQ(s.series[0].frames.size(), 2u);
  EXPECT_TRUE(s.series[0].readable());
}

// Issue 25: a 7 KB file claiming NumberOfFrames 999999999 made 10^9 frame records (std::bad_alloc,
// exit 1). The count is checked against the pixel data (native) and a bound, and the file skipped.
TEST(DicomSeries, AFrameCountTheFileCannotHoldIsSkippedWithTheReason) {
  const auto dir = testing::scratch_dir();
  const WrittenSeries w = write_dicom_series(make_phantom_volume(centred_geometry({16, 16, 1}, {1e-3, 1e-3, 2e-3})), dir / "s");
  for (const auto& [count, reason] : {std::pair{"999999999", "is more than 65536 frames in one file"},
                                      std::pair{"3", "but the pixel data holds 1 frame(s)"}}) {
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(w.files[0].c_str()).good());
    ASSERT_TRUE(ff.getDataset()->putAndInsertString(DCM_NumberOfFrames, count).good());
    ASSERT_TRUE(ff.saveFile(w.files[0].c_str()).good());
    const DicomScan s = scan_dicom(dir);
    ASSERT_EQ(s.skipped.size(), 1u) << count;
    EXPECT_NE(s.skipped[0].find(reason), std::string::npos) << s.skipped[0];
    EXPECT_TRUE(s.series.empty());
  }
}

TEST(DicomSeries, TruncatedPixelDataFailsTheReadNamingTheFile) {
  const auto dir = testing::scratch_dir();
  const WrittenSeries w = write_dicom_series(make_phantom_volume(centred_geometry({64, 64, 3}, {1e-3, 1e-3, 2e-3})), dir / "s");
  fs::resize_file(w.files[1], fs::file_size(w.files[1]) - 1000);  // header intact, pixels cut
  const DicomScan s = scan_dicom(dir);
  if (!s.skipped.empty()) {
    EXPECT_NE(s.skipped[0].find("slice_0002.dcm"), std::string::npos);  // caught at the header pass
    return;
  }
  ASSERT_EQ(s.series.size(), 1u);
  try {
    read_volume(s.series[0]);
    FAIL() << "truncated pixel data read without error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kDataLoss);
    EXPECT_NE(std::string(e.what()).find("slice_0002.dcm"), std::string::npos) << e.what();
  }
}

TEST(DicomSeries, MissingPathIsNotFound) {
  try {
    scan_dicom("/nonexistent/mrnav/dicom");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
  }
}

TEST(DicomSeries, MetadataSurvivesTheRoundTrip) {
  DicomWriteOptions w;
  w.meta.series_description = "capsule tracking";
  w.meta.echo_time_s = 0.0042;
  w.meta.repetition_time_s = 0.0105;
  w.meta.flip_angle_rad = units::deg_to_rad(12);
  w.meta.pixel_bandwidth_Hz_per_pixel = 390;
  w.meta.field_strength_T = 1.5;
  const auto dir = testing::scratch_dir() / "meta";
  write_dicom_series(make_phantom_volume(centred_geometry({8, 8, 2}, {1e-3, 1e-3, 2e-3})), dir, w);
  const DicomMetadata m = scan_dicom(dir).series.at(0).meta;
  EXPECT_EQ(m.series_description, "capsule tracking");
  EXPECT_EQ(m.modality, "MR");
  EXPECT_NEAR(m.echo_time_s, 0.0042, 1e-12);
  EXPECT_NEAR(m.repetition_time_s, 0.0105, 1e-12);
  EXPECT_NEAR(m.flip_angle_rad, units::deg_to_rad(12), 1e-12);
  EXPECT_NEAR(m.pixel_bandwidth_Hz_per_pixel, 390, 1e-9);
  EXPECT_NEAR(m.field_strength_T, 1.5, 1e-12);
  EXPECT_FALSE(m.frame_of_reference_uid.empty());
}

// Rewrites every file of `dir` with this Specific Character Set (none when
// empty) and this SeriesDescription, given as the file's raw bytes.
void set_description_bytes(const fs::path& dir, const std::string& charset, const std::string& bytes) {
  for (const auto& e : fs::directory_iterator(dir)) {
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(e.path().c_str()).good()) << e.path();
    DcmDataset* ds = ff.getDataset();
    if (charset.empty()) {
      ds->findAndDeleteElement(DCM_SpecificCharacterSet);
    } else {
      ASSERT_TRUE(ds->putAndInsertString(DCM_SpecificCharacterSet, charset.c_str()).good());
    }
    ASSERT_TRUE(ds->putAndInsertString(DCM_SeriesDescription, bytes.c_str()).good());
    ASSERT_TRUE(ff.saveFile(e.path().c_str()).good()) << e.path();
  }
}

// The fuzzer's finding: a Latin-1 byte in a string failed the whole listing
// (nlohmann refuses invalid UTF-8). Strings are decoded by (0008,0005), and a
// file that does not declare its set still gives valid UTF-8 (read as Latin-1).
TEST(DicomSeries, StringsAreDecodedByTheirCharacterSet) {
  const auto dir = testing::scratch_dir() / "latin1";
  write_dicom_series(make_phantom_volume(centred_geometry({8, 8, 2}, {1e-3, 1e-3, 2e-3})), dir);
  set_description_bytes(dir, "ISO_IR 100", "M\xFCller K\xF6rper");
  EXPECT_EQ(scan_dicom(dir).series.at(0).meta.series_description, "M\u00fcller K\u00f6rper");
  set_description_bytes(dir, "ISO_IR 144", "\xBC\xE0\xE2");  // Cyrillic (ISO 8859-5): "Мрт"
  EXPECT_EQ(scan_dicom(dir).series.at(0).meta.series_description, "\u041c\u0440\u0442");
  set_description_bytes(dir, "", "x\xFFy");
  EXPECT_EQ(scan_dicom(dir).series.at(0).meta.series_description, "x\u00ffy");
}

}  // namespace
}  // namespace mrnav::mri
