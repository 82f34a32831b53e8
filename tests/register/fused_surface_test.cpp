// The 3D fused view: the texture lands where the transform says, the glTF
// document is self-consistent, and the rendering shows the textured surface.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "register/fused_surface.hpp"

namespace mrnav::reg {
namespace {

cv::Mat bump(int n) {
  cv::Mat h(n, n, CV_32F);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) h.at<float>(y, x) = static_cast<float>(50e-9 * std::exp(-((x - n / 2.0) * (x - n / 2.0) + (y - n / 2.0) * (y - n / 2.0)) / (n * n / 16.0)));
  return h;
}

TEST(FusedSurface, TextureIsResampledByTheTransform) {
  cv::Mat tex(100, 100, CV_32F, cv::Scalar(0.2f));
  tex(cv::Rect(10, 20, 5, 5)).setTo(0.9f);
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();  // texture pixels -> height pixels: a shift by (30, 7)
  T(0, 2) = 30;
  T(1, 2) = 7;
  const FusedSurface s = make_fused_surface(bump(120), tex, T, 10e-9, 10e-9);
  EXPECT_NEAR(s.texture.at<float>(22 + 7, 12 + 30), 0.9f, 1e-5);
  EXPECT_NEAR(s.texture.at<float>(50, 50), 0.2f, 1e-5);
  EXPECT_TRUE(std::isnan(s.texture.at<float>(115, 5)));  // outside the texture: uncovered
}

TEST(FusedSurface, GltfIsSelfConsistent) {
  cv::Mat tex(64, 64, CV_32F);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) tex.at<float>(y, x) = ((x / 8 + y / 8) % 2) ? 1.0f : 0.0f;
  FusedSurface s = make_fused_surface(bump(64), tex, Eigen::Matrix3d::Identity(), 10e-9, 10e-9);
  s.max_vertices_per_side = 40;
  const auto j = nlohmann::json::parse(fused_surface_gltf(s));
  EXPECT_EQ(j["asset"]["version"], "2.0");
  EXPECT_EQ(j["accessors"][0]["count"], 40 * 40);
  EXPECT_EQ(j["accessors"][2]["count"], 39 * 39 * 6);
  const std::size_t bytes = 40 * 40 * (12 + 8) + 39 * 39 * 6 * 4;
  EXPECT_EQ(j["buffers"][0]["byteLength"], bytes);
  const std::string uri = j["buffers"][0]["uri"];
  const std::string prefix = "data:application/octet-stream;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0u);
  EXPECT_EQ(uri.size() - prefix.size(), (bytes + 2) / 3 * 4);
  // The relief: 15 % of the lateral extent (630 nm), the peak in glTF's y (up).
  EXPECT_NEAR(j["accessors"][0]["max"][1].get<double>(), 0.15 * 630e-9, 1e-9);
}

TEST(FusedSurface, RenderingShowsTheTexturedSurface) {
  cv::Mat tex(64, 64, CV_32F);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) tex.at<float>(y, x) = ((x / 8 + y / 8) % 2) ? 1.0f : 0.0f;
  const FusedSurface s = make_fused_surface(bump(64), tex, Eigen::Matrix3d::Identity(), 1.0, 1.0);
  const cv::Mat img = render_fused_surface(s, {.width_px = 400, .height_px = 300});
  ASSERT_EQ(img.type(), CV_8UC3);
  int white = 0, dark = 0, bright = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const auto p = img.at<cv::Vec3b>(y, x);
      if (p == cv::Vec3b(255, 255, 255)) ++white;
      else if (p[0] < 40) ++dark;
      else if (p[0] > 120) ++bright;
    }
  const double n = img.total();
  EXPECT_GT(1 - white / n, 0.3);  // the surface fills a good part of the view
  EXPECT_GT(dark / n, 0.1);       // both checker colours are seen, shaded
  EXPECT_GT(bright / n, 0.1);
}

}  // namespace
}  // namespace mrnav::reg
