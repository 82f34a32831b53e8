#include "runs/sweep_plan.hpp"

#include <gtest/gtest.h>

#include <set>

#include "core/error.hpp"

namespace mrnav::runs {
namespace {

const SeedKey kSeed{"/scanner/seed", 1};

json::Json base() {
  return json::parse_text(R"({"name": "b", "scanner": {"snr": 40}, "navigator": {"gains": {"kp": 0.5}, "waypoints_mm": [[1, 2, 3]]}})",
                          "base");
}

SweepPlan plan(const std::string& text) { return plan_sweep(json::parse_text(text, "sweep.json"), "sweep.json", base(), kSeed); }

std::string refusal(const std::string& text) {
  try {
    plan(text);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return e.what();
  }
  return "accepted";
}

TEST(SweepPlan, TheGridIsTheProductOfItsListsTheLastKeyFastestTimesTheRepeats) {
  const SweepPlan p = plan(R"({"scenario": "parcours", "grid": {"/scanner/snr": [20, 40], "/navigator/gains/kp": [0.25, 0.5, 1.0]},
                               "repeats": 2})");
  ASSERT_EQ(p.keys, (std::vector<std::string>{"/navigator/gains/kp", "/scanner/snr"}));  // sorted pointers
  EXPECT_EQ(p.grid_keys, 2u);
  EXPECT_EQ(p.points, 6u);
  ASSERT_EQ(p.runs.size(), 12u);
  // run k: point k / 2, repeat k % 2; the seeds s, s + 1 from the base's default 1.
  EXPECT_EQ(p.runs[3].point, 1u);
  EXPECT_EQ(p.runs[3].repeat, 1u);
  EXPECT_EQ(p.runs[3].seed, 2u);
  EXPECT_EQ(p.runs[3].parameters[0].second, 0.25);
  EXPECT_EQ(p.runs[3].parameters[1].second, 40);
  EXPECT_EQ(p.runs[4].parameters[0].second, 0.5);
  EXPECT_EQ(p.runs[4].parameters[1].second, 20);
  const json::Json s = p.scenario_of(p.runs[11]);
  EXPECT_EQ(s.at("navigator").at("gains").at("kp"), 1.0);
  EXPECT_EQ(s.at("scanner").at("snr"), 40);
  EXPECT_EQ(s.at("scanner").at("seed"), 2);
  EXPECT_EQ(s.at("name"), "b");  // the rest is the base's
}

TEST(SweepPlan, RepeatsStartFromTheSeedThePointGives) {
  const SweepPlan p = plan(R"({"scenario": "x", "grid": {"/scanner/seed": [10, 20]}, "repeats": 3})");
  std::vector<std::uint64_t> seeds;
  for (const SweepRun& r : p.runs) seeds.push_back(r.seed);
  EXPECT_EQ(seeds, (std::vector<std::uint64_t>{10, 11, 12, 20, 21, 22}));
}

TEST(SweepPlan, DrawsAreReproducibleWithinTheirRangesAndIndependentOfTheSampleCount) {
  const std::string draws = R"("draws": {"/scanner/snr": {"uniform": [10, 20]}, "/navigator/gains/kp": {"normal": [0.5, 0.1]},
                                         "/name": {"choice": ["a", "b", "c"]}})";
  const SweepPlan p8 = plan(R"({"scenario": "x", "random": {"samples": 8, "seed": 7, )" + draws + "}}");
  const SweepPlan p3 = plan(R"({"scenario": "x", "random": {"samples": 3, "seed": 7, )" + draws + "}}");
  const SweepPlan other = plan(R"({"scenario": "x", "random": {"samples": 3, "seed": 8, )" + draws + "}}");
  ASSERT_EQ(p8.runs.size(), 8u);
  EXPECT_EQ(p8.grid_keys, 0u);
  std::set<std::string> names;
  for (const SweepRun& r : p8.runs) {
    // keys in sorted order: /name, /navigator/gains/kp, /scanner/snr
    names.insert(r.parameters[0].second.get<std::string>());
    const double snr = r.parameters[2].second.get<double>();
    EXPECT_GE(snr, 10.0);
    EXPECT_LT(snr, 20.0);
  }
  EXPECT_GE(names.size(), 2u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(p8.runs[i].parameters, p3.runs[i].parameters);
  EXPECT_NE(p3.runs[0].parameters, other.runs[0].parameters);
}

TEST(SweepPlan, GridPointsEachTakeTheSameDraws) {
  const SweepPlan p = plan(R"({"scenario": "x", "grid": {"/scanner/snr": [20, 40]},
                               "random": {"samples": 2, "seed": 1, "draws": {"/navigator/gains/kp": {"uniform": [0, 1]}}}})");
  ASSERT_EQ(p.runs.size(), 4u);
  EXPECT_EQ(p.runs[0].parameters[1].second, p.runs[2].parameters[1].second);
  EXPECT_EQ(p.runs[1].parameters[1].second, p.runs[3].parameters[1].second);
  EXPECT_NE(p.runs[0].parameters[1].second, p.runs[1].parameters[1].second);
}

TEST(SweepPlan, NoAxesIsOneRunOfTheBase) {
  const SweepPlan p = plan(R"({"scenario": "x"})");
  ASSERT_EQ(p.runs.size(), 1u);
  EXPECT_TRUE(p.runs[0].parameters.empty());
  EXPECT_EQ(describe_parameters(p.runs[0].parameters), "the base scenario");
}

TEST(SweepPlan, BadSweepsAreRefusedNamingTheKey) {
  EXPECT_EQ(refusal(R"({"scenario": "x", "grid": {"scanner/snr": [1]}})"),
            "sweep.json.grid[\"scanner/snr\"]: \"scanner/snr\" is not a JSON pointer (it starts with /, as \"/scanner/snr\")");
  EXPECT_EQ(refusal(R"({"scenario": "x", "grid": {"/scanner/snr": []}})"),
            "sweep.json.grid[\"/scanner/snr\"]: expected a non-empty list of values, got an array of 0 ([])");
  EXPECT_EQ(refusal(R"({"scenario": "x", "grids": {}})"), "sweep.json: unknown key(s) \"grids\"");
  EXPECT_EQ(refusal(R"({"scenario": "x", "repeats": 0})"), "sweep.json.repeats: must be 1 to 1000, got 0");
  EXPECT_EQ(refusal(R"({"scenario": "x", "repeats": -2})"), "sweep.json.repeats: expected a whole number >= 0, got -2");
  EXPECT_EQ(refusal(R"({"scenario": "x", "random": {"samples": 2, "draws": {"/a": {"gauss": [0, 1]}}}})"),
            "sweep.json.random.draws[\"/a\"]: unknown key(s) \"gauss\"");
  EXPECT_EQ(refusal(R"({"scenario": "x", "random": {"samples": 2, "draws": {"/a": {"uniform": [2, 1]}}}})"),
            "sweep.json.random.draws[\"/a\"].uniform: lo > hi");
  EXPECT_EQ(refusal(R"({"scenario": "x", "random": {"samples": 0, "draws": {"/a": {"uniform": [0, 1]}}}})"),
            "sweep.json.random.samples: draws are given but no samples (set samples >= 1)");
  EXPECT_EQ(refusal(R"({"scenario": "x", "grid": {"/navigator/waypoints_mm/3/0": [1]}})"),
            "sweep.json: \"/navigator/waypoints_mm/3/0\": element 3 of an array of 1");
  EXPECT_EQ(refusal(R"({"scenario": "x", "grid": {"/name/x": [1]}})"),
            "sweep.json: \"/name/x\": \"x\" is inside the string \"b\", not an object or array");
  EXPECT_EQ(refusal(R"({"scenario": "x", "grid": {"/a": [1, 2, 3], "/b": [1, 2, 3], "/c": [1, 2, 3], "/d": [1, 2, 3],
                        "/e": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10], "/f": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}, "repeats": 1000})"),
            "sweep.json: 8100000 runs, more than the limit of 20000");
  EXPECT_EQ(refusal(R"({"grid": {}})"), "sweep.json: missing key \"scenario\"");
}

TEST(SetAtPointer, CreatesMissingSectionsAndUnescapesTokens) {
  json::Json j = json::Json::object();
  set_at_pointer(j, "/tracking/projections_per_frame", 16, "w");
  set_at_pointer(j, "/a~1b/~0c", true, "w");
  EXPECT_EQ(j.at("tracking").at("projections_per_frame"), 16);
  EXPECT_EQ(j.at("a/b").at("~c"), true);
  EXPECT_THROW(set_at_pointer(j, "/x/~2", 1, "w"), Error);
}

}  // namespace
}  // namespace mrnav::runs
