// `mrnav scan` end to end: outputs, the spin-set mode against JEMRIS, and bad input.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "mri/dicom_series.hpp"
#include "mri/raw_data.hpp"
#include "tests/testing/test_paths.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::run_command;

using testing::mrnav_cmd;

TEST(Scan, ExampleWritesDicomReportAndPng) {
  const fs::path dir = testing::scratch_dir();
  const fs::path out = dir / "steel";
  const auto r = run_command(mrnav_cmd("scan --example steel-in-tissue --sequence gre --te-ms 8 --tr-ms 40 "
                                       "--matrix 32x32 --fov-mm 128 --write-seq gre.seq --out '" + out.string() + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "central_slice.png"));
  EXPECT_TRUE(fs::exists(out / "gre.seq"));
  std::ifstream in(out / "scan.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"scene", "sequence", "spins", "engine", "wall_s", "conventions", "outputs"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_NEAR(j["sequence"]["te_ms"].get<double>(), 8.0, 1e-6);
  EXPECT_GT(j["spins"]["count"].get<int>(), 1000);
  for (const char* stage : {"compile", "field", "spins", "simulate", "reconstruct"})
    EXPECT_TRUE(j["wall_s"].contains(stage)) << stage;
  const mri::DicomScan scan = mri::scan_dicom(out / "dicom");
  ASSERT_EQ(scan.series.size(), 1u);
  EXPECT_NEAR(scan.series[0].meta.echo_time_s, 0.008, 1e-6);
  EXPECT_NEAR(scan.series[0].meta.repetition_time_s, 0.040, 1e-6);
  EXPECT_NEAR(scan.series[0].meta.field_strength_T, 3.0, 1e-9);
  // The written sequence runs again from its file.
  const auto again = run_command(mrnav_cmd("scan --example steel-in-tissue --sequence '" + (out / "gre.seq").string() +
                                           "' --out '" + (dir / "again").string() + "'"));
  EXPECT_EQ(again.exit_code, 0) << again.err;
}

TEST(Scan, PrintDefaultConfigIsACompleteScene) {
  const auto r = run_command(mrnav_cmd("scan --print-default-config"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j.contains("b0_T") && j.contains("bodies") && j.contains("objects"));
  EXPECT_TRUE(j["bodies"][0]["material"].contains("t2star_ms"));
}

TEST(Scan, SpinSetModeReproducesJemris) {
  MRNAV_REQUIRE_SHARED(dir, "jemris/gre_sphere");
  const fs::path out = testing::scratch_dir() / "signal.csv";
  const auto r = run_command(mrnav_cmd("scan --spins '" + (dir / "phantom.csv").string() + "' --sequence '" +
                                       (dir / "sequence.seq").string() + "' --raw-out '" + out.string() + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The issue's 0.5 % (JEMRIS's own floor against the exact solution is 3.2e-3 in this case).
  EXPECT_LT(mri::nrmse(mri::read_raw_csv(out), mri::read_raw_csv(dir / "signal.csv")), 5e-3);
}

void expect_refused(const std::string& args, const std::string& fragment, const fs::path& out) {
  const auto r = run_command(mrnav_cmd(args));
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << args << "\n" << r.err;
  EXPECT_FALSE(fs::exists(out)) << "written despite the error: " << args;
}

TEST(Scan, BadInputExitsTwoNamingItAndWritesNothing) {
  const fs::path dir = testing::scratch_dir();
  const fs::path out = dir / "out";
  const std::string o = " --out '" + out.string() + "'";
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return "'" + (dir / name).string() + "'";
  };
  expect_refused("scan " + write("a.json", R"({"b0_T": 3, "bodies": [], "shine": 1})") + o, "bodies", out);
  expect_refused("scan " + write("b.json", R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [10,10,10],
                 "material": "water"}], "shine": 1})") + o, "shine", out);
  expect_refused("scan " + write("c.json", R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [10,10,10],
                 "material": {"t1_ms": -1}}]})") + o, "t1_ms", out);
  expect_refused("scan --example ferrofluid --fov-mm 0" + o, "--fov-mm", out);
  expect_refused("scan --example ferrofluid --matrix 0x64" + o, "--matrix", out);
  expect_refused("scan --example ferrofluid --sequence flash" + o, "flash", out);
  expect_refused("scan --example ferrofluid --max-grad-mT-per-m 1" + o, "mT", out);
  expect_refused("scan --example ferrofluid --sequence " + write("t.seq", "[VERSION]\nmajor 1\nminor 4\n[BLOCKS]\n 1 10 1") + o,
                 "t.seq", out);
  expect_refused("scan --example nonesuch" + o, "nonesuch", out);
}

}  // namespace
}  // namespace mrnav

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::run_command;

std::string engine_cmd(const std::string& args) { return "'" + testing::mrnav_binary().string() + "' " + args; }

nlohmann::json read_report(const fs::path& dir) {
  std::ifstream in(dir / "scan.json");
  return nlohmann::json::parse(in);
}

TEST(ScanEngine, GreDefaultsToTheFastModelAndRecordsIt) {
  MRNAV_SKIP_UNDER_ASAN("an exact and a fast scan of the example phantom run 45 s; the other Scan tests cover the CLI");
  const fs::path dir = testing::scratch_dir();
  const std::string common = "scan --example steel-in-tissue --sequence gre --te-ms 8 --tr-ms 40 --matrix 32x32 --fov-mm 128 ";
  const auto fast = run_command(engine_cmd(common + "--out '" + (dir / "fast").string() + "'"));
  ASSERT_EQ(fast.exit_code, 0) << fast.err;
  EXPECT_NE(fast.out.find("fast model"), std::string::npos) << fast.out;
  const nlohmann::json jf = read_report(dir / "fast");
  EXPECT_EQ(jf["engine"]["name"], "fast");
  EXPECT_NEAR(jf["engine"]["region_cutoff_px"].get<double>(), 0.05, 1e-12);
  for (const char* stage : {"compile", "field", "spins", "simulate", "reconstruct", "objects"})
    EXPECT_TRUE(jf["wall_s"].contains(stage)) << stage;
  const auto exact = run_command(engine_cmd(common + "--engine exact --out '" + (dir / "exact").string() + "'"));
  ASSERT_EQ(exact.exit_code, 0) << exact.err;
  EXPECT_EQ(read_report(dir / "exact")["engine"]["name"], "exact");
  // Both DICOM series have the same geometry (voxel for voxel comparable).
  const mri::DicomScan a = mri::scan_dicom(dir / "fast" / "dicom"), b = mri::scan_dicom(dir / "exact" / "dicom");
  ASSERT_EQ(a.series.size(), 1u);
  ASSERT_EQ(b.series.size(), 1u);
  EXPECT_EQ(a.series[0].frames.size(), b.series[0].frames.size());
}

TEST(ScanEngine, SsfseAndBssfpDefaultToTheFastModel) {
  const fs::path dir = testing::scratch_dir();
  for (const char* sequence : {"ssfse", "bssfp"}) {
    const fs::path out = dir / sequence;
    const auto r = run_command(engine_cmd(std::string("scan --example steel-in-tissue --matrix 32x32 --fov-mm 128 --sequence ") +
                                          sequence + " --out '" + out.string() + "'"));
    ASSERT_EQ(r.exit_code, 0) << sequence << ": " << r.err;
    const nlohmann::json j = read_report(out);
    EXPECT_EQ(j["engine"]["name"], "fast") << sequence;
    const mri::DicomScan d = mri::scan_dicom(out / "dicom");
    ASSERT_EQ(d.series.size(), 1u) << sequence;
  }
}

TEST(ScanEngine, FastWhereItDoesNotApplyIsExitTwoNamingTheReason) {
  const fs::path dir = testing::scratch_dir();
  for (const std::string& args : {std::string("--sequence gre --spoiling none"), std::string("--sequence bssfp --spoiling ideal"),
                                  std::string("--sequence gre --raw-out '") + (dir / "raw.csv").string() + "'"}) {
    const fs::path out = dir / "x";
    const auto r = run_command(engine_cmd("scan --example steel-in-tissue --matrix 32x32 --engine fast " + args +
                                          " --out '" + out.string() + "'"));
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_NE(r.err.find("--engine fast"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--engine exact"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "nothing written";
  }
  const auto bad = run_command(engine_cmd("scan --example steel-in-tissue --engine quick --out '" + (dir / "y").string() + "'"));
  EXPECT_EQ(bad.exit_code, 2);
}

// --raw-out PATH writes that path (it wrote OUT/raw.csv, whatever the folder given), and says so;
// a format mrnav does not write is refused before anything runs (x.h5 got CSV text).
TEST(ScanRawOut, APathMeansThatPathAndOnlyCsv) {
  const fs::path dir = testing::scratch_dir();
  const auto r = run_command(engine_cmd("scan --example ferrofluid --matrix 16x16 --engine exact --raw-out '" + (dir / "results" / "raw.csv").string() +
                                        "' --out '" + (dir / "out").string() + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "results" / "raw.csv"));
  EXPECT_FALSE(fs::exists(dir / "out" / "raw.csv"));
  EXPECT_NE(r.out.find("and " + (dir / "results" / "raw.csv").string()), std::string::npos) << r.out;
  EXPECT_EQ(read_report(dir / "out")["outputs"]["raw"], (dir / "results" / "raw.csv").string());
  const auto h5 = run_command(engine_cmd("scan --example ferrofluid --matrix 16x16 --raw-out '" + (dir / "x.h5").string() + "' --out '" +
                                         (dir / "out2").string() + "'"));
  EXPECT_EQ(h5.exit_code, 2);
  EXPECT_NE(h5.err.find("only CSV raw data"), std::string::npos) << h5.err;
  EXPECT_FALSE(fs::exists(dir / "x.h5") || fs::exists(dir / "out2"));
}

}  // namespace
}  // namespace mrnav
