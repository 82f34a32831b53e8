// The real mrnav binary on real files: exit codes, --json keys, conversions.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/nrrd.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::run_command;

using testing::mrnav_cmd;

TEST(Cli, NoArgumentsIsAUsageError) {
  const auto r = run_command(mrnav_cmd(""));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE((r.out + r.err).find("dicom"), std::string::npos) << r.out << r.err;
}

TEST(Cli, HelpExitsZeroAndShowsUnits) {
  const auto r = run_command(mrnav_cmd("dicom info --help"));
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("spacing (mm)"), std::string::npos) << r.out;
}

TEST(Cli, VersionAndVerboseAnywhere) {
  const auto v = run_command(mrnav_cmd("--version"));
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.out.rfind("mrnav 0.", 0), 0u) << v.out;
  // -v before or after the subcommand (issue 22: "one way through every command").
  EXPECT_EQ(run_command(mrnav_cmd("-v dicom info --help")).exit_code, 0);
  const auto after = run_command(mrnav_cmd("dicom info /nonexistent/folder -v"));
  EXPECT_EQ(after.exit_code, 2);
  EXPECT_EQ(after.err.find("not expected"), std::string::npos) << after.err;
}

TEST(Cli, QuietAnywhere) {
  // -q before or after any subcommand (issue 22: `scan -q` was refused); before a command with its own -q
  // it silences that command's progress too.
  const auto dir = testing::scratch_dir();
  const auto scan = run_command(mrnav_cmd("scan --example ferrofluid --matrix 16x16 --out '" + (dir / "scan").string() + "' -q"));
  EXPECT_EQ(scan.exit_code, 0) << scan.err;
  const auto simulate = run_command(mrnav_cmd("-q simulate --max-time-s 2 --out '" + (dir / "simulate").string() + "'"));
  EXPECT_EQ(simulate.exit_code, 3) << simulate.err;  // stopped before the route was done
  EXPECT_EQ(simulate.err.find("setting up"), std::string::npos) << simulate.err;
  const auto loud = run_command(mrnav_cmd("simulate --max-time-s 2 --out '" + (dir / "loud").string() + "'"));
  EXPECT_NE(loud.err.find("setting up"), std::string::npos) << loud.err;
}

TEST(Cli, BadArgumentsExitTwoNamingThem) {
  auto r = run_command(mrnav_cmd("dicom info /nonexistent/folder"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent/folder"), std::string::npos) << r.err;
  r = run_command(mrnav_cmd("dicom convert /tmp --out /tmp/x --format jpeg"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("jpeg"), std::string::npos) << r.err;
}

TEST(Cli, DemoRoundTripSucceeds) {
  const auto dir = testing::scratch_dir();
  const auto r = run_command(mrnav_cmd("demo --out '" + dir.string() + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("geometry identical"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "phantom.nrrd"));
}

TEST(Cli, ConvertWritesNrrdPngAndDicomThatReadBack) {
  const auto dir = testing::scratch_dir();
  ASSERT_EQ(run_command(mrnav_cmd("demo --out '" + dir.string() + "'")).exit_code, 0);
  const Volume<float> reference = read_nrrd(dir / "phantom.nrrd");
  for (const char* format : {"nrrd", "png", "dicom"}) {
    SCOPED_TRACE(format);
    const fs::path out = dir / (std::string("out_") + format);
    const auto r = run_command(mrnav_cmd("dicom convert '" + (dir / "dicom").string() + "' --out '" + out.string() +
                                         "' --format " + format));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
    const fs::path written = fs::directory_iterator(out)->path();
    if (std::string(format) == "nrrd") {
      EXPECT_TRUE(read_nrrd(written).geometry().approx_equal(reference.geometry(), 1e-9, 1e-9));
    } else if (std::string(format) == "png") {
      EXPECT_TRUE(fs::exists(written / "slice_0032.png"));
    } else {
      const auto info = run_command(mrnav_cmd("dicom info --json '" + written.string() + "'"));
      ASSERT_EQ(info.exit_code, 0) << info.err;
      const auto j = nlohmann::json::parse(info.out);
      ASSERT_EQ(j.size(), 1u);
      EXPECT_EQ(j[0]["dims"], nlohmann::json({128, 128, 32}));
      EXPECT_TRUE(j[0]["problems"].empty());
    }
  }
}

TEST(Cli, InfoJsonOnSharedDataNamesEveryProblem) {
  MRNAV_REQUIRE_SHARED(dir, "dicom");
  const auto r = run_command(mrnav_cmd("dicom info --json '" + dir.string() + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_array());
  EXPECT_EQ(j.size(), 13u);
  int refused = 0;
  for (const auto& s : j) {
    for (const char* key : {"series_uid", "dims", "spacing_mm", "origin_mm", "direction", "problems", "files"})
      EXPECT_TRUE(s.contains(key)) << key;
    EXPECT_EQ(s["direction"].size(), 3u);
    EXPECT_EQ(s["dims"].size(), 3u);
    if (!s["problems"].empty()) ++refused;
  }
  // triplane x2, radial, MR_small x3 copies, missing echo-1 slice, 2 mosaics, JPEG 2000.
  EXPECT_EQ(refused, 8);
  EXPECT_NE(r.err.find("non-DICOM files ignored"), std::string::npos);
}

TEST(Cli, ConvertOfARefusedSeriesExitsTwoAndWritesNothing) {
  MRNAV_REQUIRE_SHARED(dir, "dicom/pydicom/MR700_radial");
  const auto out = testing::scratch_dir() / "out";
  const auto r = run_command(mrnav_cmd("dicom convert '" + dir.string() + "' --out '" + out.string() + "'"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("7 orientations"), std::string::npos) << r.err;
  EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
}

}  // namespace
}  // namespace mrnav
