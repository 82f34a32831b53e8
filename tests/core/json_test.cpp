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

// The fuzzer's crash: a value nested 10^5 deep overflowed the stack of
// nlohmann's recursive dump() in the type-mismatch message. It is now refused
// before parsing, naming the field, in one line.
TEST(ParseText, DeepNestingIsRefusedNamingTheField) {
  const std::size_t depth = 100000;
  const std::string text = R"({"objects": [{"center_mm": )" + std::string(depth, '[') + std::string(depth, ']') + "}]}";
  try {
    parse_text(text, "scene.json");
    FAIL() << "nesting " << depth << " deep accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(msg.rfind("scene.json: objects[0].center_mm: nesting deeper than 64 at line 1, column", 0), 0u) << msg;
    EXPECT_LT(msg.size(), 200u);
  }
  // The limit itself is allowed: 64 levels in all.
  const std::string at_limit = std::string(kMaxNesting, '[') + std::string(kMaxNesting, ']');
  EXPECT_NO_THROW(parse_text(at_limit, "limit.json"));
  EXPECT_THROW(parse_text("[" + at_limit + "]", "limit.json"), Error);
}

TEST(ParseText, LongStringsAndBadBytesGiveOneShortLine) {
  const std::string huge = "{\"name\": \"" + std::string(kMaxStringBytes + 1, 'a') + "\"}";
  try {
    parse_text(huge, "pipeline.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pipeline.json: name: a string longer than"), std::string::npos) << e.what();
  }
  try {
    parse_text("{\"a\": [1, 2,\n \"x\xff\"]}", "config.json");
    FAIL();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("config.json: not valid JSON at line 2, column", 0), 0u) << msg;
    EXPECT_EQ(msg.find("json.exception"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\xff'), std::string::npos) << "raw byte echoed: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(ObjectReader, TypeMismatchSaysWhatWasExpectedAndFound) {
  const auto message = [](const std::string& text) {
    try {
      read_sphere(parse_text(text, "test"));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(R"({"material": "iron", "radius_mm": false})"),
            "scene.json: objects[0].radius_mm: expected a number, got false");
  EXPECT_EQ(message(R"({"material": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17]})"),
            "scene.json: objects[0].material: expected a string, got an array of 17 ([1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,...)");
  struct Centre {
    std::array<double, 3> mm{};
  } c;
  const Json centre = parse_text(R"({"mm": [1, "x", 3]})", "t");
  ObjectReader r(centre, "scene.json: objects[1]");
  try {
    r.optional("mm", c.mm);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "scene.json: objects[1].mm: expected an array of 3 numbers, got an array of 3 ([1,\"x\",3])");
  }
}

// nlohmann's get<T>() casts numbers unchecked: a float too large for an
// integer key is undefined behaviour (found by the scenario_json fuzzer), a
// negative wraps around in an unsigned one. The reader refuses both, and a
// fraction in a whole-number key, naming the key and the value found.
TEST(ObjectReader, NumbersOutsideTheKeysTypeAreRefused) {
  const auto read = [](const std::string& text, auto value) -> std::string {
    const Json j = parse_text(text, "t");
    ObjectReader r(j, "scenario.json: navigator.imaging");
    try {
      r.optional("matrix", value);
      return "read";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      return e.what();
    }
  };
  EXPECT_EQ(read(R"({"matrix": 64})", std::size_t{0}), "read");
  EXPECT_EQ(read(R"({"matrix": 64.0})", std::size_t{0}), "read");
  EXPECT_EQ(read(R"({"matrix": -3})", int{0}), "read");
  EXPECT_EQ(read(R"({"matrix": 3.3e58})", std::size_t{0}),
            "scenario.json: navigator.imaging.matrix: expected a whole number >= 0, got 3.3e+58");
  EXPECT_EQ(read(R"({"matrix": -64})", std::size_t{0}),
            "scenario.json: navigator.imaging.matrix: expected a whole number >= 0, got -64");
  EXPECT_EQ(read(R"({"matrix": 2.5})", std::size_t{0}),
            "scenario.json: navigator.imaging.matrix: expected a whole number >= 0, got 2.5");
  EXPECT_EQ(read(R"({"matrix": 18446744073709551615})", std::size_t{0}), "read");
  EXPECT_EQ(read(R"({"matrix": 18446744073709551616.0})", std::size_t{0}),
            "scenario.json: navigator.imaging.matrix: expected a whole number >= 0, got 1.8446744073709552e+19");
  EXPECT_EQ(read(R"({"matrix": 2147483648})", int{0}),
            "scenario.json: navigator.imaging.matrix: expected a whole number, got 2147483648");
  EXPECT_EQ(read(R"({"matrix": -2147483648})", int{0}), "read");
  EXPECT_EQ(read(R"({"matrix": 1e300})", float{0}),
            "scenario.json: navigator.imaging.matrix: expected a number, got 1e+300");
  EXPECT_EQ(read(R"({"matrix": 1e300})", double{0}), "read");
  EXPECT_EQ(read(R"({"matrix": [64, 64, -1]})", std::array<std::size_t, 3>{}),
            "scenario.json: navigator.imaging.matrix: expected an array of 3 whole numbers >= 0, got an array of 3 ([64,64,-1])");
  EXPECT_EQ(read(R"({"matrix": [[1, 2], [3, 1e40]]})", std::vector<std::vector<int>>{}),
            "scenario.json: navigator.imaging.matrix: expected an array of arrays of whole numbers, got an array of 2 ([[1,2],[3,1e+40]])");
}

}  // namespace
}  // namespace mrnav::json
