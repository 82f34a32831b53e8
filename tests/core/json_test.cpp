#include "core/json.hpp"

#include <gtest/gtest.h>

namespace mrnav::json {
namespace {

struct Sphere {
  double radius_mm = 1.0;
  std::string material = "water";
};

Sphere read_sphere(const Json& j) {
  ObjectReader r(j, "scene.json: objects[0]");
  Sphere s;
  r.optional("radius_mm", s.radius_mm);
  s.material = r.required<std::string>("material");
  r.finish();
  return s;
}

TEST(ObjectReader, ReadsKnownKeysAndKeepsDefaults) {
  const Sphere s = read_sphere(parse_text(R"({"material": "chrome_steel"})", "test"));
  EXPECT_EQ(s.material, "chrome_steel");
  EXPECT_EQ(s.radius_mm, 1.0);
}

TEST(ObjectReader, RejectsUnknownKeysNamingThem) {
  try {
    read_sphere(parse_text(R"({"material": "iron", "radius": 2, "colour": "red"})", "test"));
    FAIL() << "unknown keys accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("scene.json: objects[0]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("\"radius\""), std::string::npos) << msg;
    EXPECT_NE(msg.find("\"colour\""), std::string::npos) << msg;
  }
}

TEST(ObjectReader, TypeMismatchNamesTheField) {
  try {
    read_sphere(parse_text(R"({"material": "iron", "radius_mm": "big"})", "test"));
    FAIL() << "string accepted as a number";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("objects[0].radius_mm"), std::string::npos) << e.what();
  }
}

TEST(ObjectReader, MissingRequiredKeyAndNonObject) {
  EXPECT_THROW(read_sphere(parse_text(R"({"radius_mm": 2})", "test")), Error);
  EXPECT_THROW(read_sphere(parse_text(R"([1, 2])", "test")), Error);
}

TEST(ParseText, BadJsonNamesTheSource) {
  try {
    parse_text("{\"a\": ", "config.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("config.json"), std::string::npos);
  }
  EXPECT_THROW(parse_file("/nonexistent/mrnav.json"), Error);
}

}  // namespace
}  // namespace mrnav::json
