// Every series mrnav writes (scan with each built sequence, simulate's dynamic
// series, dicom convert) against two validators nobody here wrote: dciodvfy
// (David Clunie's dicom3tools) must report no error on any file, and dcm2niix
// no warning beyond the ones listed here with the reason they stay.

#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::mrnav_cmd;
using testing::quoted;
using testing::run_command;

bool have(const char* tool) { return run_command(std::string("command -v ") + tool).exit_code == 0; }

std::vector<std::string> lines_with(const std::string& text, const std::string& prefix) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) out.push_back(line);
  return out;
}

void expect_no_dciodvfy_error(const fs::path& folder) {
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() != ".dcm") continue;
    ++files;
    const auto r = run_command("dciodvfy " + quoted(e.path()));
    for (const std::string& error : lines_with(r.out + r.err, "Error")) ADD_FAILURE() << e.path().filename() << ": " << error;
  }
  EXPECT_GT(files, 0u) << folder;
}

// dcm2niix's warnings on `folder`, less `accepted` (each with its reason at the call).
void expect_dcm2niix_warnings_only(const fs::path& folder, const std::set<std::string>& accepted) {
  const fs::path out = folder.parent_path() / (folder.filename().string() + "_nii");
  fs::create_directories(out);
  const auto r = run_command("dcm2niix -z n -o " + quoted(out) + " " + quoted(folder));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  for (const std::string& w : lines_with(r.out + r.err, "Warning")) {
    bool known = false;
    for (const std::string& a : accepted) known = known || w.find(a) != std::string::npos;
    if (!known) ADD_FAILURE() << folder << ": dcm2niix " << w;
  }
  for (const std::string& e : lines_with(r.out + r.err, "Error")) ADD_FAILURE() << folder << ": dcm2niix " << e;
}

// dcm2niix tunes its conversion per vendor from Manufacturer (0008,0070); mrnav is none of
// them and does not claim to be one.
const std::string kNoVendor = "Unable to determine manufacturer";

TEST(DicomValidity, ScanSeriesOfEveryBuiltSequence) {
  if (!have("dciodvfy") || !have("dcm2niix")) GTEST_SKIP() << "dciodvfy (dicom3tools) or dcm2niix not installed (./run setup)";
  const fs::path dir = testing::scratch_dir();
  for (const char* sequence : {"gre", "se", "ssfse", "bssfp"}) {
    SCOPED_TRACE(sequence);
    const fs::path out = dir / sequence;
    const auto r = run_command(mrnav_cmd(std::string("scan --example ferrofluid --matrix 32x32 --sequence ") + sequence + " --out " +
                                         quoted(out)));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_no_dciodvfy_error(out / "dicom");
    expect_dcm2niix_warnings_only(out / "dicom", {kNoVendor});
  }
  // The 3D GRE too (MRAcquisitionType 3D, partitions as slices).
  const auto r3 = run_command(mrnav_cmd("scan --example ferrofluid --matrix 32x32x8 --out " + quoted(dir / "gre3d")));
  ASSERT_EQ(r3.exit_code, 0) << r3.err;
  expect_no_dciodvfy_error(dir / "gre3d" / "dicom");
  expect_dcm2niix_warnings_only(dir / "gre3d" / "dicom", {kNoVendor});
  // dicom convert of a written series writes a valid one again.
  const auto rc = run_command(mrnav_cmd("dicom convert " + quoted(dir / "gre" / "dicom") + " --format dicom --out " + quoted(dir / "converted")));
  ASSERT_EQ(rc.exit_code, 0) << rc.err;
  for (const auto& e : fs::directory_iterator(dir / "converted")) {
    expect_no_dciodvfy_error(e.path());
    expect_dcm2niix_warnings_only(e.path(), {kNoVendor});
  }
}

TEST(DicomValidity, SimulateDynamicSeries) {
  if (!have("dciodvfy") || !have("dcm2niix")) GTEST_SKIP() << "dciodvfy (dicom3tools) or dcm2niix not installed (./run setup)";
  const fs::path dir = testing::scratch_dir();
  const auto r = run_command(mrnav_cmd("simulate --max-time-s 3 -q --out " + quoted(dir / "run")));
  ASSERT_EQ(r.exit_code, 3) << "stopped before the lap ends: " << r.err;
  expect_no_dciodvfy_error(dir / "run" / "dicom");
  // dcm2niix reads a dynamic series as an fMRI time series: it expects RepetitionTime to be the
  // time between frames (it is the sequence's TR, 9 ms, as the standard defines it) and a
  // volume of several slices (the loop images one coronal slice per frame).
  expect_dcm2niix_warnings_only(dir / "run" / "dicom",
                                {kNoVendor, "Discrepancy between reported", "All images appear to be a single slice"});
}

}  // namespace
}  // namespace mrnav
