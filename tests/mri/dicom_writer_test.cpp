// Written series read back by other programs with the same geometry:
// dcmdump (DCMTK), pydicom and dcm2niix, each skipped with the reason when
// the program is absent (all are Debian packages in cmake/debian-packages.txt).

#include "mri/dicom_writer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

#include "mri/dicom_series.hpp"
#include "mri/phantom_volume.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::mri {
namespace {
namespace fs = std::filesystem;
using testing::run_command;

bool have(const std::string& probe) { return run_command(probe).exit_code == 0; }

VolumeGeometry oblique_grid() {
  VolumeGeometry g = centred_geometry({20, 12, 5}, {0.7e-3, 1.1e-3, 2.4e-3}, 0.35);
  g.origin_m += Eigen::Vector3d(12.3e-3, -45.6e-3, 78.9e-3);
  return g;
}

TEST(DecimalString, FitsSixteenCharactersAndKeepsPrecision) {
  for (double v : {0.0, 1.0, -83.90625, 123456.789012345, -0.000123456789012, 1e-20, -1.25e15, 0.1 + 0.2}) {
    const std::string s = format_decimal_string(v);
    EXPECT_LE(s.size(), 16u) << s;
    EXPECT_NEAR(std::stod(s), v, std::abs(v) * 1e-9 + 1e-300) << s;
  }
}

TEST(DicomWriter, WritesIntoPlaceOnlyWhenComplete) {
  const auto dir = testing::scratch_dir();
  Volume<float> bad(oblique_grid(), 1.0f);
  bad.voxels()[37] = std::nanf("");
  EXPECT_THROW(write_dicom_series(bad, dir / "series"), Error);
  EXPECT_FALSE(fs::exists(dir / "series"));
  EXPECT_TRUE(fs::is_empty(dir)) << "staging left behind";
}

TEST(DicomWriter, TimeSeriesReadsBackOneVolumePerFrameInTimeOrder) {
  // Three 2D frames at the same place: the reader must split them by temporal position, each with
  // its own voxels (one rescale for all: values within one 16-bit step of the largest range).
  VolumeGeometry g = centred_geometry({8, 6, 1}, {1e-3, 1e-3, 5e-3}, 0.0);
  std::vector<Volume<float>> frames;
  for (int n = 0; n < 3; ++n) {
    Volume<float> f(g, 0.0f);
    for (std::size_t i = 0; i < f.voxels().size(); ++i) f.voxels()[i] = static_cast<float>(i + 100 * n);
    frames.push_back(f);
  }
  const auto dir = testing::scratch_dir() / "dyn";
  const WrittenSeries w = write_dicom_time_series(frames, {10.0, 11.25, 12.5}, dir);
  ASSERT_EQ(w.files.size(), 3u);
  const DicomScan scan = scan_dicom(dir);
  ASSERT_EQ(scan.series.size(), 3u);
  std::vector<int> positions;
  for (const DicomSeries& s : scan.series) {
    ASSERT_TRUE(s.readable()) << s.name();
    const int tp = s.frames.front().temporal_position;
    positions.push_back(tp);
    const Volume<float> v = read_volume(s);
    const double step = (247.0) / 65535.0;  // the shared range 0..247 over 16 bits
    for (std::size_t i = 0; i < v.voxels().size(); ++i)
      EXPECT_NEAR(v.voxels()[i], frames[static_cast<std::size_t>(tp - 1)].voxels()[i], step) << tp;
  }
  std::sort(positions.begin(), positions.end());
  EXPECT_EQ(positions, (std::vector<int>{1, 2, 3}));
  EXPECT_THROW(write_dicom_time_series(frames, {0.0, 1.0}, testing::scratch_dir() / "bad"), Error);
}

TEST(DicomWriter, DcmdumpReadsTheGeometry) {
  if (!have("command -v dcmdump")) GTEST_SKIP() << "dcmdump (Debian dcmtk) not installed";
  const VolumeGeometry g = oblique_grid();
  const WrittenSeries w = write_dicom_series(make_phantom_volume(g), testing::scratch_dir() / "s");
  const auto r = run_command("dcmdump +P 0020,0032 +P 0020,0037 +P 0028,0030 +P 0008,0016 '" + w.files[3].string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Eigen::Vector3d ipp = g.index_to_patient({0, 0, 3}) * 1e3;
  const std::string expected = format_decimal_string(ipp[0]) + "\\" + format_decimal_string(ipp[1]) + "\\" +
                               format_decimal_string(ipp[2]);
  EXPECT_NE(r.out.find("[" + expected + "]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[1.1\\0.7]"), std::string::npos) << "PixelSpacing is (row, column): " << r.out;
  EXPECT_NE(r.out.find("=MRImageStorage"), std::string::npos) << r.out;
}

TEST(DicomWriter, PydicomReadsGeometryAndRescaledPixels) {
  if (!have("/usr/bin/python3 -c 'import pydicom' 2>/dev/null")) GTEST_SKIP() << "pydicom (Debian python3-pydicom) not installed";
  const VolumeGeometry g = oblique_grid();
  const Volume<float> phantom = make_phantom_volume(g);
  const fs::path dir = testing::scratch_dir();
  const WrittenSeries w = write_dicom_series(phantom, dir / "s");
  // Debian's python3 (where python3-pydicom installs), not one earlier on PATH.
  // Without numpy: unpack the 16-bit pixels with struct and apply the rescale.
  const std::string script =
      "import sys, struct, pydicom\n"
      "for f in sys.argv[1:]:\n"
      "    d = pydicom.dcmread(f)\n"
      "    n = d.Rows * d.Columns\n"
      "    px = struct.unpack('<%dH' % n, d.PixelData)\n"
      "    s, b = float(d.RescaleSlope), float(d.RescaleIntercept)\n"
      "    print(*[float(x) for x in d.ImagePositionPatient], *[float(x) for x in d.ImageOrientationPatient],\n"
      "          *[float(x) for x in d.PixelSpacing], d.Rows, d.Columns, px[5 + 7 * d.Columns] * s + b)\n";
  const fs::path py = dir / "read.py";
  std::ofstream(py) << script;
  std::string cmd = "/usr/bin/python3 '" + py.string() + "'";
  for (const auto& f : w.files) cmd += " '" + f.string() + "'";
  const auto r = run_command(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  const double step = 1600.0 / 65535.0;  // one stored step of the phantom's range
  for (std::size_t k = 0; k < w.files.size(); ++k) {
    double v[14];
    for (double& x : v) lines >> x;
    ASSERT_TRUE(lines) << r.out;
    const Eigen::Vector3d ipp = g.index_to_patient({0, 0, double(k)}) * 1e3;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(v[a], ipp[a], 1e-6);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(v[3 + a], g.direction(a, 0), 1e-9);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(v[6 + a], g.direction(a, 1), 1e-9);
    EXPECT_NEAR(v[9], 1.1, 1e-12);
    EXPECT_NEAR(v[10], 0.7, 1e-12);
    EXPECT_EQ(v[11], 12);
    EXPECT_EQ(v[12], 20);
    EXPECT_NEAR(v[13], phantom(5, 7, k), step);
  }
}

// The voxel-centre corners of a grid, in LPS metres.
std::vector<Eigen::Vector3d> corners(const Eigen::Affine3d& X, std::array<std::size_t, 3> dims) {
  std::vector<Eigen::Vector3d> out;
  for (double i : {0.0, double(dims[0] - 1)})
    for (double j : {0.0, double(dims[1] - 1)})
      for (double k : {0.0, double(dims[2] - 1)}) out.push_back(X * Eigen::Vector3d(i, j, k));
  return out;
}

TEST(DicomWriter, Dcm2niixBuildsTheSameGrid) {
  if (!have("command -v dcm2niix")) GTEST_SKIP() << "dcm2niix (Debian dcm2niix) not installed";
  const VolumeGeometry g = oblique_grid();
  const auto dir = testing::scratch_dir();
  write_dicom_series(make_phantom_volume(g), dir / "s");
  fs::create_directories(dir / "nii");
  const auto r = run_command("dcm2niix -z n -b n -f vol -o '" + (dir / "nii").string() + "' '" + (dir / "s").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  std::ifstream in(dir / "nii" / "vol.nii", std::ios::binary);
  ASSERT_TRUE(in) << r.out;
  char header[348];
  in.read(header, sizeof header);
  std::int16_t dim[8];
  float srow[12];
  std::memcpy(dim, header + 40, sizeof dim);
  std::memcpy(srow, header + 280, sizeof srow);
  // NIfTI sform: voxel -> RAS mm. dcm2niix may flip index axes, so compare the
  // set of corner points, which any correct reading shares.
  Eigen::Affine3d X_ras = Eigen::Affine3d::Identity();
  for (int row = 0; row < 3; ++row)
    for (int c = 0; c < 4; ++c) X_ras.matrix()(row, c) = srow[4 * row + c];
  Eigen::Affine3d X_lps_m = Eigen::Affine3d(Eigen::Scaling(Eigen::Vector3d(-1e-3, -1e-3, 1e-3))) * X_ras;
  ASSERT_EQ(dim[0], 3);
  const std::array<std::size_t, 3> nii_dims{std::size_t(dim[1]), std::size_t(dim[2]), std::size_t(dim[3])};
  EXPECT_EQ(nii_dims, g.dims);
  const auto ours = corners(g.X_patient_voxel(), g.dims);
  for (const Eigen::Vector3d& p : corners(X_lps_m, nii_dims)) {
    double nearest = 1e9;
    for (const auto& q : ours) nearest = std::min(nearest, (p - q).norm());
    EXPECT_LT(nearest, 1e-6) << "dcm2niix corner " << p.transpose() * 1e3 << " mm is not one of ours";  // float32 sform
  }
}

}  // namespace
}  // namespace mrnav::mri
