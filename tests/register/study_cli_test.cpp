// `mrnav register-study` and `mrnav register --profile` end to end: synthetic
// pairs, the real binary, its outputs and exit codes.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "register/synthetic.hpp"
#include "register/transform_model.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::run_command;

using testing::mrnav_cmd;

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
}

TEST(RegisterStudyCli, WritesTheStudyAndAProfileThatRegisterUses) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "a full study through the ASan binary takes minutes (the Release suite runs this test)";
#endif
  const fs::path dir = testing::scratch_dir();
  write_text(dir / "pairs.json", R"({"profile": "test-samples", "detectors": ["sift", "mser"], "descriptors": ["sift", "ncc"],
    "pairs": [{"synthetic": {"count": 2, "seed": 3, "size_px": 256}}]})");
  const auto r = run_command("MRNAV_PROFILE_DIR='" + (dir / "profiles").string() + "' " +
                             mrnav_cmd("register-study '" + (dir / "pairs.json").string() + "' --out '" + (dir / "out").string() + "' --install"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"study.json", "profile.json", "repeatability.png", "descriptors.png", "recall_precision.png", "e_rms.png"})
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / f)) << f;
  ASSERT_TRUE(fs::is_regular_file(dir / "profiles" / "test-samples.json"));
  std::ifstream pf(dir / "out" / "profile.json");
  const auto profile = nlohmann::json::parse(pf);
  EXPECT_EQ(profile["profile"], "test-samples");
  EXPECT_EQ(profile["detectors"].size(), 2u);  // sift and mser: the only 2-combination
  std::ifstream sf(dir / "out" / "study.json");
  const auto study = nlohmann::json::parse(sf);
  EXPECT_EQ(study["detectors"].size(), 2u);
  EXPECT_EQ(study["descriptors"].size(), 2u);

  // mrnav register --profile NAME (from the profile folder) and --profile FILE.
  Eigen::Matrix3d T = reg::sra_matrix({1.0, 1.0, 0.2, 0, 0});
  T.block<2, 1>(0, 2) = Eigen::Vector2d(200, 200) - T.block<2, 2>(0, 0) * Eigen::Vector2d(160, 160);
  const auto pair = reg::make_synthetic_pair(reg::render_scene({}), T, 320, 320, {.noise_sigma = 0.02});
  cv::Mat b, t;
  pair.base.convertTo(b, CV_8U, 255.0);
  pair.target.convertTo(t, CV_8U, 255.0);
  ASSERT_TRUE(cv::imwrite((dir / "base.png").string(), b));
  ASSERT_TRUE(cv::imwrite((dir / "target.png").string(), t));
  const std::string images = "'" + (dir / "base.png").string() + "' '" + (dir / "target.png").string() + "'";
  const auto by_name = run_command("MRNAV_PROFILE_DIR='" + (dir / "profiles").string() + "' " +
                                   mrnav_cmd("register " + images + " --out '" + (dir / "reg1").string() + "' --profile test-samples"));
  EXPECT_EQ(by_name.exit_code, 0) << by_name.err;
  const std::string used = profile["detectors"][0].get<std::string>() + "+" + profile["detectors"][1].get<std::string>();
  EXPECT_NE(by_name.err.find("(" + used + ")"), std::string::npos) << by_name.err;  // the profile's union registered
  const auto by_file = run_command(mrnav_cmd("register " + images + " --out '" + (dir / "reg2").string() + "' --profile '" +
                                             (dir / "out" / "profile.json").string() + "'"));
  EXPECT_EQ(by_file.exit_code, 0) << by_file.err;
  const auto missing = run_command("MRNAV_PROFILE_DIR='" + (dir / "profiles").string() + "' " +
                                   mrnav_cmd("register " + images + " --out '" + (dir / "reg3").string() + "' --profile nope"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir / "reg3"));
}

// `mrnav register --fused-3d`: a 16-bit TIFF target is read as an AFM height map; the
// PNG base textures it.
TEST(RegisterCliFused3d, WritesATexturedMeshAndARenderedView) {
  const fs::path dir = testing::scratch_dir();
  Eigen::Matrix3d T = reg::sra_matrix({1.0, 1.0, 0.15, 0, 0});
  T.block<2, 1>(0, 2) = Eigen::Vector2d(200, 200) - T.block<2, 2>(0, 0) * Eigen::Vector2d(150, 150);
  const auto pair = reg::make_synthetic_pair(reg::render_scene({}), T, 300, 300, {.dilation_x_px = 1, .noise_sigma = 0.02});
  cv::Mat b, t;
  pair.base.convertTo(b, CV_8U, 255.0);
  pair.target.convertTo(t, CV_16U, 65535.0);
  ASSERT_TRUE(cv::imwrite((dir / "sem.png").string(), b));
  ASSERT_TRUE(cv::imwrite((dir / "afm.tif").string(), t));
  const auto r = run_command(mrnav_cmd("register '" + (dir / "sem.png").string() + "' '" + (dir / "afm.tif").string() + "' --out '" +
                                       (dir / "out").string() + "' --fused-3d"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream g(dir / "out" / "fused_3d.gltf");
  const auto gltf = nlohmann::json::parse(g);
  EXPECT_EQ(gltf["asset"]["version"], "2.0");
  EXPECT_EQ(gltf["accessors"][0]["count"], 256 * 256);  // 300 px decimated to the 256-vertex limit
  const cv::Mat view = cv::imread((dir / "out" / "fused_3d.png").string());
  EXPECT_EQ(view.cols, 1000);
}

TEST(RegisterStudyCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path dir = testing::scratch_dir();
  write_text(dir / "unknown.json", R"({"profile": "x", "pairs": [{"synthetic": {"count": 1}}], "detector": ["sift"]})");
  write_text(dir / "singular.json", R"({"profile": "x", "pairs": [{"name": "a", "base": "a.png", "target": "b.png",
    "T_base_target": [[0, 0, 0], [0, 0, 0], [0, 0, 1]]}]})");
  write_text(dir / "detector.json", R"({"profile": "x", "detectors": ["nope"], "pairs": [{"synthetic": {"count": 1, "size_px": 128}}]})");
  for (const char* f : {"unknown.json", "singular.json", "detector.json"}) {
    const auto r = run_command(mrnav_cmd("register-study '" + (dir / f).string() + "' --out '" + (dir / "out").string() + "'"));
    EXPECT_EQ(r.exit_code, 2) << f << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << f;
  }
}

}  // namespace
}  // namespace mrnav
