// The pipeline nodes added for 2D microscopy: a colour graph (rgb_input ->
// hsv -> hsv_channel -> threshold -> features with hue, texture, shape),
// ground-plane removal under a mask, a running background across frames,
// Canny; save/restore round trips and refusals at load.

#include <gtest/gtest.h>

#include <cmath>

#include "classify/pipeline.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

json::Json graph(const std::string& nodes) {
  return json::parse_text(R"({"pipeline": "test", "version": 1, "nodes": )" + nodes + "}", "test");
}

VolumeGeometry plane(std::size_t nx, std::size_t ny) {
  VolumeGeometry g;
  g.dims = {nx, ny, 1};
  g.spacing_m = {1e-6, 1e-6, 1e-6};
  return g;
}

void expect_round_trip(const Pipeline& p) {
  const json::Json saved = p.to_json();
  EXPECT_EQ(Pipeline::from_json(saved, "saved").to_json(), saved);
}

const char* kColorGraph = R"([
  {"name": "in", "op": "rgb_input"},
  {"name": "hsv", "op": "hsv", "inputs": {"rgb": "in"}},
  {"name": "sat", "op": "hsv_channel", "inputs": {"hsv": "hsv"}, "params": {"channel": "s"}},
  {"name": "val", "op": "hsv_channel", "inputs": {"hsv": "hsv"}, "params": {"channel": "v"}},
  {"name": "seg", "op": "threshold", "inputs": {"image": "sat"}, "params": {"method": "fixed", "value": 0.5}},
  {"name": "cc", "op": "connected_components", "inputs": {"mask": "seg"}, "params": {"connectivity": 8}},
  {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "val", "hsv": "hsv"},
   "params": {"features": ["area_mm2", "hue_mean_deg", "saturation_mean", "value_mean", "glcm_contrast",
                           "bending_energy_per_mm2", "projected_size_mm"],
              "magnification": 2.0, "glcm_levels": 4, "glcm_offsets": [[1, 0], [0, 1]]}}])";

TEST(PipelineNodes, ColourGraphSeparatesObjectsByHue) {
  const Pipeline p = Pipeline::from_json(graph(kColorGraph), "colour");
  expect_round_trip(p);
  const VolumeGeometry g = plane(80, 40);
  ColorImage rgb{{Volume<float>(g, 0.5f), Volume<float>(g, 0.5f), Volume<float>(g, 0.5f)}};  // grey: S = 0
  std::size_t red = 0;
  for (std::size_t j = 0; j < 40; ++j)
    for (std::size_t i = 0; i < 80; ++i) {
      if (std::hypot(double(i) - 20, double(j) - 20) <= 12) {  // red disc, V = 0.8
        rgb.planes[0](i, j, 0) = 0.8f;
        rgb.planes[1](i, j, 0) = rgb.planes[2](i, j, 0) = 0.0f;
        ++red;
      }
      if (std::hypot(double(i) - 60, double(j) - 20) <= 8) {  // blue disc, V = 0.6
        rgb.planes[2](i, j, 0) = 0.6f;
        rgb.planes[0](i, j, 0) = rgb.planes[1](i, j, 0) = 0.0f;
      }
    }
  const PipelineResult r = p.run(rgb);
  ASSERT_EQ(r.objects.size(), 2u);  // raster order of the first pixel: the red disc starts higher
  const auto& a = r.feature_rows[0];
  const auto& b = r.feature_rows[1];
  EXPECT_DOUBLE_EQ(a[0], double(red) * 1e-6);  // 1 um pixels in mm^2
  EXPECT_NEAR(std::min(a[1], 360.0 - a[1]), 0.0, 0.05);
  EXPECT_NEAR(b[1], 240.0, 0.05);
  EXPECT_NEAR(a[2], 1.0, 1e-5);
  EXPECT_NEAR(a[3], 0.8, 1e-5);
  EXPECT_NEAR(b[3], 0.6, 1e-5);
  EXPECT_DOUBLE_EQ(a[4], 0.0);  // constant V inside each object
  EXPECT_NEAR(a[5] * 0.012 * 0.012, 1.0, 2.5 / 12.0);  // 1/r^2, r = 12 um (contour.hpp's bias bound)
  EXPECT_DOUBLE_EQ(a[6], 1e-3 * std::sqrt(double(red)) / 2.0);
  EXPECT_THROW(p.run(rgb.planes[0]), Error);  // a colour pipeline refuses a grey image
  ColorImage bad = rgb;
  bad.planes[1](0, 0, 0) = 1.5f;
  EXPECT_THROW(p.run(bad), Error);
}

TEST(PipelineNodes, GroundPlaneUnderAMaskLeavesTheObjectOnZero) {
  const Pipeline p = Pipeline::from_json(graph(R"([
    {"name": "in", "op": "input"},
    {"name": "rough", "op": "threshold", "inputs": {"image": "in"}, "params": {"method": "otsu"}},
    {"name": "flat", "op": "ground_plane", "inputs": {"image": "in", "mask": "rough"}, "params": {"order": 2}},
    {"name": "seg", "op": "threshold", "inputs": {"image": "flat"}, "params": {"method": "fixed", "value": 10}},
    {"name": "cc", "op": "connected_components", "inputs": {"mask": "seg"}, "params": {"connectivity": 8}},
    {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "flat"}, "params": {"features": ["voxel_count", "mean_intensity"]}}])"),
                                         "plane");
  expect_round_trip(p);
  const VolumeGeometry g = plane(64, 48);
  Volume<float> img(g);
  std::size_t disc = 0;
  for (std::size_t j = 0; j < 48; ++j)
    for (std::size_t i = 0; i < 64; ++i) {
      const double x = double(i), y = double(j);
      // A bowed substrate spanning 0..~25, and a disc 20 above it: no global threshold splits the raw image.
      img(i, j, 0) = static_cast<float>(0.2 * x + 0.1 * y + 0.002 * x * x + 0.003 * x * y);
      if (std::hypot(x - 40, y - 24) <= 7) {
        img(i, j, 0) += 20.0f;
        ++disc;
      }
    }
  const PipelineResult r = p.run(img);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_EQ(r.feature_rows[0][0], double(disc));
  EXPECT_NEAR(r.feature_rows[0][1], 20.0, 1e-3);
}

TEST(PipelineNodes, RunningBackgroundFindsWhatMovesAcrossFrames) {
  const Pipeline p = Pipeline::from_json(graph(R"([
    {"name": "in", "op": "input"},
    {"name": "fg", "op": "running_background", "inputs": {"image": "in"}, "params": {"alpha": 0.5, "level": 0}},
    {"name": "seg", "op": "threshold", "inputs": {"image": "fg"}, "params": {"method": "fixed", "value": 25}},
    {"name": "cc", "op": "connected_components", "inputs": {"mask": "seg"}, "params": {"connectivity": 8}},
    {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "in"}, "params": {"features": ["voxel_count"]}}])"),
                                         "running");
  expect_round_trip(p);
  const VolumeGeometry g = plane(30, 20);
  Volume<float> scene(g);
  for (std::size_t j = 0; j < 20; ++j)
    for (std::size_t i = 0; i < 30; ++i) scene(i, j, 0) = static_cast<float>(100 + 2 * i);  // static shading
  PipelineState state;
  EXPECT_TRUE(p.run(scene, nullptr, &state).objects.empty());  // first frame: flat at the level
  EXPECT_TRUE(p.run(scene, nullptr, &state).objects.empty());  // nothing changed
  Volume<float> moved = scene;
  for (std::size_t j = 5; j < 9; ++j)
    for (std::size_t i = 10; i < 15; ++i) moved(i, j, 0) += 50.0f;  // a bright 5 x 4 object appears
  const PipelineResult r = p.run(moved, nullptr, &state);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_EQ(r.feature_rows[0][0], 20.0);
  // Half absorbed after one frame (alpha 0.5): 50 - 25 = 25 is not above the threshold 25 any more.
  EXPECT_TRUE(p.run(moved, nullptr, &state).objects.empty());
  EXPECT_EQ(state.running_backgrounds.at("fg").frames(), 4u);
  EXPECT_THROW(p.run(scene), Error);  // no state
}

TEST(PipelineNodes, CannyEdgesCloseIntoAFilledObject) {
  const Pipeline p = Pipeline::from_json(graph(R"([
    {"name": "in", "op": "input"},
    {"name": "edges", "op": "canny", "inputs": {"image": "in"}, "params": {"low": 2, "high": 3}},
    {"name": "filled", "op": "fill_holes", "inputs": {"mask": "edges"}, "params": {"connectivity": 8}},
    {"name": "cc", "op": "connected_components", "inputs": {"mask": "filled"}, "params": {"connectivity": 8}},
    {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "in"}, "params": {"features": ["area_mm2"]}}])"),
                                         "canny");
  expect_round_trip(p);
  const VolumeGeometry g = plane(64, 64);
  Volume<float> img(g, 0.0f);
  for (std::size_t j = 0; j < 64; ++j)
    for (std::size_t i = 0; i < 64; ++i)
      if (std::hypot(double(i) - 31.5, double(j) - 31.5) <= 20) img(i, j, 0) = 1.0f;  // Sobel step 4
  const PipelineResult r = p.run(img);
  ASSERT_EQ(r.objects.size(), 1u);
  // The ring lies within a pixel of r = 20 (edges_test): the filled area is pi (20 +- 1.3)^2.
  const double area_px = r.feature_rows[0][0] * 1e6;
  EXPECT_GT(area_px, M_PI * 18.7 * 18.7);
  EXPECT_LT(area_px, M_PI * 21.3 * 21.3);
}

TEST(PipelineNodes, BadGraphsAreRefusedAtLoad) {
  const auto refuses = [](const std::string& nodes, const std::string& fragment) {
    try {
      Pipeline::from_json(graph(nodes), "bad");
      ADD_FAILURE() << "accepted: " << nodes;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const std::string grey_in = R"({"name": "in", "op": "input"}, )";
  const std::string tail = R"({"name": "seg", "op": "threshold", "inputs": {"image": "in"}},
    {"name": "cc", "op": "connected_components", "inputs": {"mask": "seg"}})";
  refuses("[" + grey_in + tail + R"(, {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "in"},
          "params": {"features": ["hue_mean_deg"]}}])", "needs the \"hsv\" input");
  refuses("[" + grey_in + R"({"name": "e", "op": "canny", "inputs": {"image": "in"}, "params": {"low": 1}}])", "high");
  refuses("[" + grey_in + R"({"name": "e", "op": "canny", "inputs": {"image": "in"}, "params": {"low": 3, "high": 1}}])", "low <= high");
  refuses("[" + grey_in + R"({"name": "g", "op": "ground_plane", "inputs": {"image": "in"}, "params": {"order": 3}}])", "order");
  refuses("[" + grey_in + R"({"name": "g", "op": "ground_plane", "inputs": {"image": "in", "mask": "in"}}])", "wants mask");
  refuses("[" + grey_in + R"({"name": "b", "op": "running_background", "inputs": {"image": "in"}, "params": {"alpha": 0}}])", "alpha");
  refuses("[" + grey_in + R"({"name": "h", "op": "hsv", "inputs": {"rgb": "in"}}])", "wants rgb");
  refuses("[" + grey_in + R"({"name": "c", "op": "rgb_input"}])", "exactly one input");
  refuses(R"([{"name": "in", "op": "rgb_input"}, {"name": "h", "op": "hsv", "inputs": {"rgb": "in"}},
             {"name": "c", "op": "hsv_channel", "inputs": {"hsv": "h"}, "params": {"channel": "x"}}])", "channel");
  refuses("[" + grey_in + tail + R"(, {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "in"},
          "params": {"features": ["glcm_energy"], "glcm_offsets": [[0, 0]]}}])", "glcm_offsets");
  refuses("[" + grey_in + tail + R"(, {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "in"},
          "params": {"features": ["projected_size_mm"], "magnification": -1}}])", "magnification");
}

}  // namespace
}  // namespace mrnav::classify
