// Preprocessing and edge segmentation against hand-computed values: HSV of
// primaries and mixed colours, ground planes of order 1 and 2 recovered
// exactly, the running average's closed form, Canny on a step and a disc.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>

#include "classify/background_subtraction.hpp"
#include "classify/color_space.hpp"
#include "classify/edges.hpp"
#include "classify/ground_plane.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

VolumeGeometry plane_grid(std::size_t nx, std::size_t ny) {
  VolumeGeometry g;
  g.dims = {nx, ny, 1};
  return g;
}

TEST(RgbToHsv, MatchesTheDefinitionsOnHandComputedColours) {
  // R, G, B (8-bit) -> H [deg], S, V by hand from the header's formulas.
  struct Case {
    cv::Vec3b rgb;
    double h, s, v;
  };
  const std::vector<Case> cases{
      {{255, 0, 0}, 0.0, 1.0, 1.0},       {{0, 255, 0}, 120.0, 1.0, 1.0},  {{0, 0, 255}, 240.0, 1.0, 1.0},
      {{255, 255, 0}, 60.0, 1.0, 1.0},    {{0, 255, 255}, 180.0, 1.0, 1.0}, {{255, 0, 255}, 300.0, 1.0, 1.0},
      {{128, 128, 128}, 0.0, 0.0, 128 / 255.0},
      // max R = 200, min B = 50: V = 200/255, S = 150/200, H = 60 (100 - 50)/150 = 20
      {{200, 100, 50}, 20.0, 0.75, 200 / 255.0},
      // max B = 200, min G = 40: H = 240 + 60 (R - G)/(max - min) = 240 + 60 * 60/160 = 262.5
      {{100, 40, 200}, 262.5, 0.8, 200 / 255.0},
      {{0, 0, 0}, 0.0, 0.0, 0.0},
  };
  cv::Mat rgb(1, static_cast<int>(cases.size()), CV_8UC3);
  for (std::size_t i = 0; i < cases.size(); ++i) rgb.at<cv::Vec3b>(0, static_cast<int>(i)) = cases[i].rgb;
  const ColorImage hsv = rgb_to_hsv(color_image_from_mat(Image2D{rgb, {2e-6, 2e-6}}, ChannelOrder::kRgb));
  EXPECT_DOUBLE_EQ(hsv.planes[0].geometry().spacing_m[0], 2e-6);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    // float arithmetic in OpenCV: 1e-4 relative of the ranges.
    EXPECT_NEAR(hsv.planes[0](i, 0, 0), cases[i].h, 0.05) << i;
    EXPECT_NEAR(hsv.planes[1](i, 0, 0), cases[i].s, 1e-4) << i;
    EXPECT_NEAR(hsv.planes[2](i, 0, 0), cases[i].v, 1e-4) << i;
  }
}

TEST(RgbToHsv, BgrOrderAndRefusals) {
  cv::Mat bgr(1, 1, CV_8UC3, cv::Scalar(255, 0, 0));  // blue in BGR
  const ColorImage hsv = rgb_to_hsv(color_image_from_mat(Image2D{bgr, {}}, ChannelOrder::kBgr));
  EXPECT_NEAR(hsv.planes[0](0, 0, 0), 240.0, 0.05);
  EXPECT_THROW(color_image_from_mat(Image2D{cv::Mat(2, 2, CV_8UC1), {}}, ChannelOrder::kRgb), Error);
  EXPECT_THROW(color_image_from_mat(Image2D{cv::Mat(), {}}, ChannelOrder::kRgb), Error);
  EXPECT_THROW(color_image_from_mat(Image2D{cv::Mat(1, 1, CV_32FC3, cv::Scalar(2.0, 0, 0)), {}}, ChannelOrder::kRgb), Error);
}

TEST(GroundPlane, OrderOneAndTwoAreRecoveredExactlyUnderObjects) {
  const VolumeGeometry g = plane_grid(41, 31);
  for (int order : {1, 2}) {
    Volume<float> image(g);
    Volume<std::uint8_t> substrate(g, 1);
    for (std::size_t j = 0; j < 31; ++j)
      for (std::size_t i = 0; i < 41; ++i) {
        const double x = double(i), y = double(j);
        double v = 10.0 + 0.3 * x - 0.2 * y;
        if (order == 2) v += 0.01 * x * x - 0.02 * x * y + 0.015 * y * y;
        // A raised object that the fit must not see.
        if (std::hypot(x - 20, y - 15) < 6) {
          v += 50.0;
          substrate(i, j, 0) = 0;
        }
        image(i, j, 0) = static_cast<float>(v);
      }
    const GroundPlane p = fit_ground_plane(image, order, &substrate);
    EXPECT_EQ(p.coefficients.size(), order == 1 ? 3u : 6u);
    EXPECT_LT(p.rms_residual, 1e-4);  // float storage of values up to ~60: 4e-6 relative
    const Volume<float> flat = subtract_ground_plane(image, p);
    EXPECT_NEAR(flat(0, 0, 0), 0.0, 1e-3);
    EXPECT_NEAR(flat(40, 30, 0), 0.0, 1e-3);
    EXPECT_NEAR(flat(20, 15, 0), 50.0, 1e-3);
    // Order 1 on a bowed image leaves a residual; fitting all pixels includes the object.
    if (order == 2) {
      EXPECT_GT(fit_ground_plane(image, 1, &substrate).rms_residual, 0.1);
      EXPECT_GT(fit_ground_plane(image, 2).rms_residual, 1.0);
    }
  }
}

TEST(GroundPlane, VolumesUseThreeCoordinatesAndRefuseBadInput) {
  VolumeGeometry g;
  g.dims = {8, 7, 6};
  Volume<float> v(g);
  for (std::size_t k = 0; k < 6; ++k)
    for (std::size_t j = 0; j < 7; ++j)
      for (std::size_t i = 0; i < 8; ++i) v(i, j, k) = static_cast<float>(1.0 + i - 2.0 * j + 0.5 * k + 0.1 * double(k * k));
  const GroundPlane p = fit_ground_plane(v, 2);
  EXPECT_EQ(p.coefficients.size(), 10u);
  EXPECT_LT(p.rms_residual, 1e-5);
  EXPECT_THROW(fit_ground_plane(v, 3), Error);
  Volume<std::uint8_t> two(g, 0);
  two(0, 0, 0) = two(1, 0, 0) = 1;
  EXPECT_THROW(fit_ground_plane(v, 1, &two), Error);  // 2 voxels for 4 terms
  Volume<std::uint8_t> line(g, 0);
  for (std::size_t i = 0; i < 8; ++i) line(i, 0, 0) = 1;
  EXPECT_THROW(fit_ground_plane(v, 1, &line), Error);  // collinear: y and z undetermined
}

TEST(RunningBackground, FollowsTheExponentialClosedForm) {
  const VolumeGeometry g = plane_grid(3, 2);
  RunningBackground bg(0.25);
  bg.update(Volume<float>(g, 0.0f));
  // After n frames of value c on top of an initial 0: B = c (1 - (1 - alpha)^n).
  for (int n = 1; n <= 10; ++n) {
    bg.update(Volume<float>(g, 8.0f));
    EXPECT_NEAR(bg.background()(2, 1, 0), 8.0 * (1.0 - std::pow(0.75, n)), 1e-5) << n;
  }
  RunningBackground sub(0.5);
  const Volume<float> first = sub.subtract_and_update(Volume<float>(g, 4.0f), 100.0f);
  EXPECT_FLOAT_EQ(first(0, 0, 0), 100.0f);
  const Volume<float> second = sub.subtract_and_update(Volume<float>(g, 6.0f), 100.0f);
  EXPECT_FLOAT_EQ(second(0, 0, 0), 102.0f);  // 6 - 4 + 100
  EXPECT_FLOAT_EQ(sub.background()(0, 0, 0), 5.0f);
  EXPECT_THROW(RunningBackground(0.0), Error);
  EXPECT_THROW(RunningBackground(1.5), Error);
  EXPECT_THROW(sub.update(Volume<float>(plane_grid(2, 2), 0.0f)), Error);
}

TEST(Canny, AStepGivesOneEdgePerRowOnlyAboveItsGradient) {
  const VolumeGeometry g = plane_grid(20, 12);
  Volume<float> step(g, 0.0f);
  for (std::size_t j = 0; j < 12; ++j)
    for (std::size_t i = 10; i < 20; ++i) step(i, j, 0) = 5.0f;
  // The Sobel gradient across a step of 5 is 4 * 5 = 20 on columns 9 and 10.
  const Mask edges = canny_edges(step, {10.0, 15.0, true});
  for (std::size_t j = 0; j < 12; ++j) {
    std::size_t count = 0;
    for (std::size_t i = 0; i < 20; ++i) {
      if (edges(i, j, 0)) {
        ++count;
        EXPECT_TRUE(i == 9 || i == 10) << i;
      }
    }
    EXPECT_EQ(count, 1u) << "row " << j;  // non-maximum suppression keeps one of the two
  }
  const Mask none = canny_edges(step, {10.0, 21.0, true});
  EXPECT_EQ(std::count(none.voxels().begin(), none.voxels().end(), 1), 0);
  const Mask flat = canny_edges(Volume<float>(g, 3.0f), {1, 2, true});
  EXPECT_EQ(std::count(flat.voxels().begin(), flat.voxels().end(), 1), 0);
  EXPECT_THROW(canny_edges(step, {5.0, 1.0, true}), Error);
}

TEST(Canny, ADiscGivesAClosedRingAtItsRadius) {
  const VolumeGeometry g = plane_grid(64, 64);
  Volume<float> disc(g, 0.0f);
  const double r = 20.0;
  for (std::size_t j = 0; j < 64; ++j)
    for (std::size_t i = 0; i < 64; ++i)
      if (std::hypot(double(i) - 31.5, double(j) - 31.5) <= r) disc(i, j, 0) = 1.0f;
  const Mask edges = canny_edges(disc, {0.5, 1.0, true});
  std::size_t count = 0;
  for (std::size_t j = 0; j < 64; ++j)
    for (std::size_t i = 0; i < 64; ++i) {
      if (!edges(i, j, 0)) continue;
      ++count;
      // The edge lies on one side of the boundary: within a pixel of r (plus the diagonal half pixel).
      EXPECT_NEAR(std::hypot(double(i) - 31.5, double(j) - 31.5), r, 1.3);
    }
  // A thin 8-connected ring of radius 20 has between 2 pi r / sqrt(2) and 2 pi r pixels.
  EXPECT_GT(count, 2 * std::numbers::pi * r / std::sqrt(2.0));
  EXPECT_LT(count, 2 * std::numbers::pi * r * 1.1);
  const ComponentSet ring = label_components(edges, Connectivity::k8);
  EXPECT_EQ(ring.components.size(), 1u);
}

}  // namespace
}  // namespace mrnav::classify
