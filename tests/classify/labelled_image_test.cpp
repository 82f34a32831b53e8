// The labelled 2D image folder (classify/labelled_image.hpp): round trips of
// grey and colour images with their labels, the component-to-label matching,
// and refusals naming the file.

#include <gtest/gtest.h>

#include <fstream>

#include "classify/labelled_image.hpp"
#include "classify/pipeline.hpp"
#include "core/error.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::classify {
namespace {

LabelledImage two_squares() {
  LabelledImage im;
  im.name = "scene";
  im.pixel_size_m = 2e-6;
  VolumeGeometry g;
  g.dims = {40, 30, 1};
  g.spacing_m = Eigen::Vector3d::Constant(2e-6);
  im.grey = Volume<float>(g, 0.25f);
  for (std::size_t y = 5; y < 10; ++y)
    for (std::size_t x = 5; x < 12; ++x) im.grey(x, y, 0) = 3.0f;
  for (std::size_t y = 18; y < 26; ++y)
    for (std::size_t x = 25; x < 33; ++x) im.grey(x, y, 0) = 2.0f;
  im.objects.push_back({"cnt", {8.0, 7.0}, {5, 5, 11, 9}, json::Json{{"length_m", 14e-6}}});
  im.objects.push_back({"debris", {28.5, 21.5}, {25, 18, 32, 25}, nullptr});
  return im;
}

TEST(LabelledImage, GreyRoundTripKeepsValuesPixelSizeAndLabels) {
  const auto dir = testing::scratch_dir();
  write_labelled_image(two_squares(), dir);
  const auto back = read_labelled_images(dir);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].name, "scene");
  EXPECT_DOUBLE_EQ(back[0].pixel_size_m, 2e-6);
  EXPECT_NEAR(back[0].grey.geometry().spacing_m.x(), 2e-6, 1e-15);
  EXPECT_FALSE(back[0].rgb.has_value());
  // 16 bits over [0.25, 3]: one step is 4.2e-5.
  EXPECT_NEAR(back[0].grey(6, 6, 0), 3.0f, 1e-4);
  EXPECT_NEAR(back[0].grey(0, 0, 0), 0.25f, 1e-4);
  EXPECT_NEAR(back[0].grey(26, 20, 0), 2.0f, 1e-4);
  ASSERT_EQ(back[0].objects.size(), 2u);
  EXPECT_EQ(back[0].objects[0].class_name, "cnt");
  EXPECT_DOUBLE_EQ(back[0].objects[0].extra.at("length_m").get<double>(), 14e-6);
  EXPECT_EQ(back[0].objects[1].bbox_px, (std::array<int, 4>{25, 18, 32, 25}));
}

TEST(LabelledImage, ColourRoundTripKeepsThePlanes) {
  LabelledImage im = two_squares();
  ColorImage rgb;
  for (auto& p : rgb.planes) p = Volume<float>(im.grey.geometry(), 0.0f);
  rgb.planes[0](6, 6, 0) = 1.0f;
  rgb.planes[2](26, 20, 0) = 0.5f;
  im.rgb = rgb;
  const auto dir = testing::scratch_dir();
  write_labelled_image(im, dir);
  const auto back = read_labelled_images(dir);
  ASSERT_TRUE(back[0].rgb.has_value());
  EXPECT_NEAR(back[0].rgb->planes[0](6, 6, 0), 1.0f, 1e-6);
  EXPECT_NEAR(back[0].rgb->planes[1](6, 6, 0), 0.0f, 1e-6);
  EXPECT_NEAR(back[0].rgb->planes[2](26, 20, 0), 0.5f, 0.5 / 255 + 1e-6);  // half an 8-bit step
  EXPECT_NEAR(back[0].grey(6, 6, 0), 1.0f / 3, 1e-6);
}

TEST(LabelledImage, ComponentsTakeTheLabelOfTheObjectTheyHold) {
  const LabelledImage im = two_squares();
  Mask mask(im.grey.geometry(), 0);
  for (std::size_t i = 0; i < mask.voxels().size(); ++i) mask.voxels()[i] = im.grey.voxels()[i] > 1.0f;
  mask(38, 2, 0) = 1;  // an unlabelled speck
  const ComponentSet cs = label_components(mask, Connectivity::k8);
  ASSERT_EQ(cs.components.size(), 3u);
  // Raster order of first voxels: the square at y = 5, the speck at y = 2 comes first.
  EXPECT_EQ(match_labels(cs, im.objects), (std::vector<std::string>{"", "cnt", "debris"}));
  // A ring: the centroid pixel is a hole, the box still holds the component's centre.
  Mask ring(im.grey.geometry(), 0);
  for (std::size_t y = 5; y < 10; ++y)
    for (std::size_t x = 5; x < 12; ++x) ring(x, y, 0) = (y == 5 || y == 9 || x == 5 || x == 11);
  EXPECT_EQ(match_labels(label_components(ring, Connectivity::k8), im.objects), (std::vector<std::string>{"cnt"}));
}

TEST(LabelledImage, BadFoldersAndLabelsAreErrorsNamingTheFile) {
  const auto empty = testing::scratch_dir();
  EXPECT_THROW(read_labelled_images(empty), Error);
  EXPECT_THROW(read_labelled_images(empty / "absent"), Error);
  const auto dir = testing::scratch_dir();
  write_labelled_image(two_squares(), dir);
  std::ofstream(dir / "scene.json") << R"({"pixel_size_m": 2e-6, "objects": [{"class": "cnt", "centroid_px": [8, 7], "bbox_px": [5, 5, 99, 9]}]})";
  try {
    read_labelled_images(dir);
    FAIL() << "a box outside the image was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("scene.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bbox_px"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "scene.json") << R"({"objects": [], "colour": 1})";
  EXPECT_THROW(read_labelled_images(dir), Error);
  std::ofstream(dir / "scene.png") << "not a png";
  std::ofstream(dir / "scene.json") << R"({"objects": []})";
  EXPECT_THROW(read_labelled_images(dir), Error);
}

TEST(PipelineClasses, SvmNodeNamesItsClasses) {
  const json::Json graph = json::parse_text(R"({"pipeline": "t", "version": 1, "nodes": [
      {"name": "in", "op": "input"},
      {"name": "seg", "op": "threshold", "inputs": {"image": "in"}},
      {"name": "cc", "op": "connected_components", "inputs": {"mask": "seg"}, "params": {"connectivity": 8}},
      {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "in"}, "params": {"features": ["pc_e"]}},
      {"name": "svm", "op": "svm", "inputs": {"features": "f"}, "params": {"classes": {"cnt": 1, "debris": 0}}}]})",
                                            "test");
  const Pipeline p = Pipeline::from_json(graph, "test");
  EXPECT_EQ(p.class_name(1), "cnt");
  EXPECT_EQ(p.class_name(0), "debris");
  EXPECT_EQ(p.class_name(7), "7");
  EXPECT_EQ(p.class_label("debris"), 0);
  EXPECT_THROW(p.class_label("tube"), Error);
  // Round trip through to_json keeps them.
  EXPECT_EQ(Pipeline::from_json(p.to_json(), "again").class_label("cnt"), 1);
  json::Json bad = graph;
  bad["nodes"][4]["params"]["classes"] = {{"cnt", 1}, {"debris", 1}};
  EXPECT_THROW(Pipeline::from_json(bad, "test"), Error);
  bad["nodes"][4]["params"]["classes"] = {{"cnt", "one"}};
  EXPECT_THROW(Pipeline::from_json(bad, "test"), Error);
}

}  // namespace
}  // namespace mrnav::classify
