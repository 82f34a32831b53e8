#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/json.hpp"
#include "sim/scene.hpp"

namespace mrnav::sim {
namespace {

json::Json parse(const char* text) { return json::parse_text(text, "test.json"); }

TEST(Scene, AcceptsTheIssueExampleAsIs) {
  const Scene s = read_scene(parse(R"({"b0_T": 3.0,
   "bodies": [{"shape": "box", "size_mm": [120, 120, 60], "center_mm": [0, 0, 0],
               "material": {"pd": 1.0, "t1_ms": 2000, "t2_ms": 80, "t2star_ms": 60, "chi_ppm": -9.05}}],
   "objects": [{"shape": "sphere", "radius_mm": 1.0, "center_mm": [10, -5, 0], "material": "chrome_steel"}]})"),
                             "scene");
  ASSERT_EQ(s.bodies.size(), 1u);
  EXPECT_DOUBLE_EQ(s.bodies[0].material.t2star_s, 0.06);
  EXPECT_DOUBLE_EQ(s.bodies[0].material.chi, -9.05e-6);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].magnetisation, MagneticObject::Magnetisation::kSaturated);
  EXPECT_NEAR(s.objects[0].magnetisation_A_per_m(3.0) * 1.25663706212e-6, 1.7, 1e-9);
  EXPECT_TRUE(s.inside_object({10e-3, -5e-3, 0.5e-3}));
  EXPECT_EQ(s.material_at({0, 0, 0}).pd, 1.0);
  EXPECT_EQ(s.material_at({0, 0, 0.031}).name, "air");
}

TEST(Scene, NestedBodiesReplaceOuterOnes) {
  const Scene s = read_scene(example_scene("agarose-spheres"), "example");
  EXPECT_EQ(s.material_at({-80e-3, 5e-3, 0}).name, "agarose");
  EXPECT_EQ(s.material_at({-40e-3, 5e-3, 0}).name, "water");
  EXPECT_EQ(s.objects.size(), 3u);
}

TEST(Scene, ExamplesRoundTripThroughJson) {
  for (const std::string& name : example_scene_names()) {
    const Scene a = read_scene(example_scene(name), name);
    const Scene b = read_scene(scene_to_json(a), name);
    ASSERT_EQ(a.objects.size(), b.objects.size()) << name;
    for (std::size_t i = 0; i < a.objects.size(); ++i)
      EXPECT_NEAR(a.objects[i].moment_A_m2(3.0), b.objects[i].moment_A_m2(3.0), 1e-12) << name;
  }
}

void expect_invalid(const char* text, const std::string& fragment) {
  try {
    read_scene(parse(text), "scene");
    FAIL() << "accepted: " << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Scene, RefusesBadInputNamingTheField) {
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [1,1,1], "material": "water"}], "colour": 1})",
                 "colour");
  expect_invalid(R"({"bodies": [{"shape": "box", "size_mm": [1,1,1], "material": "water"}]})", "b0_T");
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [1,1,1], "material": {"t1_ms": -5}}]})",
                 "bodies[0].material.t1_ms");
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size": [1,1,1], "material": "water"}]})", "size_mm");
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [0,1,1], "material": "water"}]})", "size_mm");
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [10,10,10], "material": "unobtainium"}]})",
                 "unobtainium");
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [10,10,10], "material": "water"}],
                     "objects": [{"shape": "sphere", "radius_mm": 1, "center_mm": [6, 0, 0], "material": "iron"}]})",
                 "outside the phantom");
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [10,10,10], "material": "water"}],
                     "objects": [{"shape": "sphere", "radius_mm": 1, "material": "water", "magnetisation": "saturated"}]})",
                 "magnetisation");
  expect_invalid(R"({"b0_T": 3, "bodies": [{"shape": "box", "size_mm": [10,10,10],
                     "material": {"t2_ms": 50, "t2star_ms": 60}}]})", "t2star_ms");
}

}  // namespace
}  // namespace mrnav::sim
