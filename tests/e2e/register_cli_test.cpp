// `mrnav register` end to end: a synthetic pair written as files, the real
// binary, its outputs and exit codes (0 registered, 1 none found, 2 bad input).

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "register/synthetic.hpp"
#include "register/transfer_error.hpp"
#include "register/transform_model.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::run_command;

using testing::mrnav_cmd;

Eigen::Matrix3d truth() {
  Eigen::Matrix3d T = reg::sra_matrix({1.05, 0.95, -0.25, 0, 0});
  T.block<2, 1>(0, 2) = Eigen::Vector2d(255, 250) - T.block<2, 2>(0, 0) * Eigen::Vector2d(191.5, 191.5);
  return T;
}

void write_u16(const fs::path& p, const cv::Mat& f32) {
  cv::Mat u16;
  f32.convertTo(u16, CV_16U, 65535.0);
  ASSERT_TRUE(cv::imwrite(p.string(), u16));
}

struct PairFiles {
  fs::path dir, base, target;
};

PairFiles write_pair() {
  PairFiles f;
  f.dir = testing::scratch_dir();
  const auto pair = reg::make_synthetic_pair(reg::render_scene({}), truth(), 384, 384, {.dilation_x_px = 1, .noise_sigma = 0.03});
  f.base = f.dir / "sem.png";
  f.target = f.dir / "afm.tif";
  write_u16(f.base, pair.base);
  write_u16(f.target, pair.target);  // a 16-bit TIFF: read as an AFM height map
  return f;
}

TEST(RegisterCli, RegistersASyntheticPairAndWritesItsOutputs) {
  const PairFiles f = write_pair();
  const fs::path out = f.dir / "out";
  const auto r = run_command(mrnav_cmd("register '" + f.base.string() + "' '" + f.target.string() + "' --out '" + out.string() +
                                       "' --json --base-pixel-nm 10 --target-pixel-nm 12 --prior-rot-deg -14 --prior-scale 1"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"e_consistency_px", "fused_colour", "inliers", "matrix", "model", "parameters", "timings"}));
  EXPECT_EQ(j["model"], "sra");
  Eigen::Matrix3d T;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) T(a, b) = j["matrix"][a][b].get<double>();
  EXPECT_LT(reg::rms_transfer_error(T, truth(), {512, 512}, {384, 384}), 0.5);
  EXPECT_NEAR(j["parameters"]["pixels"]["s_x"].get<double>(), 1.05, 0.005);
  EXPECT_NEAR(j["parameters"]["pixels"]["theta_deg"].get<double>(), -14.32, 0.1);
  // Physical scale: 1.05 * 10 nm / 12 nm; translation in metres = pixels * 10 nm.
  EXPECT_NEAR(j["parameters"]["metres"]["s_x"].get<double>(), 1.05 * 10.0 / 12.0, 0.005);
  EXPECT_NEAR(j["parameters"]["metres"]["t_x_m"].get<double>(), j["parameters"]["pixels"]["t_x"].get<double>() * 10e-9, 1e-15);
  EXPECT_GE(j["inliers"].get<int>(), 10);
  EXPECT_LT(j["e_consistency_px"].get<double>(), 1.0);
  EXPECT_GT(j["timings"]["total_s"].get<double>(), 0.0);
  // The file holds the same JSON; the fused views are there at the base's size.
  std::ifstream in(out / "transform.json");
  EXPECT_EQ(nlohmann::json::parse(in), j);
  for (const char* png : {"fused_colour.png", "checkerboard.png", "fused_pyramid.png"}) {
    const cv::Mat img = cv::imread((out / png).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(img.empty()) << png;
    EXPECT_EQ(img.cols, 512);
    EXPECT_EQ(img.rows, 512);
  }
  // The matches beside each other: the base (512 x 512), an 8-pixel gap, the smaller target.
  const cv::Mat matches = cv::imread((out / "matches.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(matches.empty());
  EXPECT_GT(matches.cols, 512 + 8);
  EXPECT_EQ(matches.rows, 512);
}

TEST(RegisterCli, NoRegistrationIsExitOneAndWritesNothing) {
  const PairFiles f = write_pair();
  reg::SceneOptions other;
  other.seed = 77;
  const fs::path unrelated = f.dir / "other.png";
  write_u16(unrelated, reg::make_synthetic_pair(reg::render_scene(other), Eigen::Matrix3d::Identity(), 384, 384, {}).target);
  const fs::path out = f.dir / "none";
  const auto r = run_command(mrnav_cmd("register '" + f.base.string() + "' '" + unrelated.string() + "' --out '" + out.string() + "'"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no registration found"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "transform.json"));
}

TEST(RegisterCli, BadInputIsExitTwoNamingIt) {
  const PairFiles f = write_pair();
  const fs::path flat = f.dir / "flat.png";
  ASSERT_TRUE(cv::imwrite(flat.string(), cv::Mat(64, 64, CV_8U, cv::Scalar(90))));
  std::ofstream(f.dir / "junk.tif", std::ios::binary) << "II*\x00garbage";
  struct Bad {
    std::string args, expect;
  };
  const Bad cases[] = {
      {"'" + f.base.string() + "' '" + (f.dir / "missing.gwy").string() + "'", "missing.gwy"},
      {"'" + f.base.string() + "' '" + flat.string() + "'", "constant"},
      {"'" + f.base.string() + "' '" + (f.dir / "junk.tif").string() + "'", "junk.tif"},
      {"'" + f.base.string() + "' '" + f.target.string() + "' --detectors sift,nonsense", "nonsense"},
      {"'" + f.base.string() + "' '" + f.target.string() + "' --model projective", "projective"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run_command(mrnav_cmd("register " + c.args + " --out '" + (f.dir / "bad").string() + "'"));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE((r.out + r.err).find(c.expect), std::string::npos) << r.out << r.err;
    EXPECT_FALSE(fs::exists(f.dir / "bad" / "transform.json"));
  }
}

}  // namespace
}  // namespace mrnav
