// mrnav simulate as a user runs it: the built-in thesis parcours end to end
// (the lap completes within the stated time and errors, every output is there
// and readable), and the scenario refusals (exit 2, nothing written).

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mri/dicom_series.hpp"
#include "tests/testing/sanitizers.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_command;

using testing::mrnav_cmd;
using testing::quoted;

json default_scenario() {
  const auto r = run_command(mrnav_cmd("simulate --print-default-scenario"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out);
}

bool is_png(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in && std::string(sig + 1, 3) == "PNG";
}

// A PNG's width and height from its IHDR chunk.
std::pair<int, int> png_size(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  unsigned char h[24] = {};
  in.read(reinterpret_cast<char*>(h), sizeof h);
  const auto be32 = [&](int at) { return (h[at] << 24) | (h[at + 1] << 16) | (h[at + 2] << 8) | h[at + 3]; };
  return {be32(16), be32(20)};
}

std::size_t lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// The parcours once for the whole suite (about 4 s of wall time for ~37 s of scanner time).
class SimulateParcours : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = new fs::path(testing::scratch_dir() / "run");
    const auto r = run_command(mrnav_cmd("simulate --out " + quoted(*out_) + " -q"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    stdout_ = new std::string(r.out);
  }
  static void TearDownTestSuite() {
    delete out_;
    delete stdout_;
  }
  static json run_json() {
    std::ifstream in(*out_ / "run.json");
    return json::parse(in);
  }
  static fs::path* out_;
  static std::string* stdout_;
};
fs::path* SimulateParcours::out_ = nullptr;
std::string* SimulateParcours::stdout_ = nullptr;

TEST_F(SimulateParcours, CompletesTheLapLikeTheThesis) {
  const json run = run_json();
  const json& o = run.at("outcome");
  EXPECT_TRUE(o.at("completed").get<bool>());
  EXPECT_EQ(o.at("waypoints_reached").get<int>(), 4);
  // The thesis lapped its parcours in 37 s, stopping at each waypoint; flying by them the loop laps
  // in 31.7 s (bench/lap_table.sh, docs/navigation.md). No controller beats the physical bound of
  // bench/lap_bound_bench (21.7 s); 10 % over allows other noise seeds and calibration draws.
  EXPECT_GT(o.at("lap_time_s").get<double>(), 21.7);
  EXPECT_LT(o.at("lap_time_s").get<double>(), 1.1 * 31.7);
  // Flown by or stopped at, the capsule itself came within the acceptance radius of every waypoint.
  for (const json& d : run.at("metrics").at("waypoint_closest_mm")) EXPECT_LE(d.get<double>(), 20.0);
  EXPECT_EQ(o.at("collisions").get<int>(), 0) << "the path keeps 60 mm from every wall";
  const json& m = run.at("metrics");
  // The frames have 5 mm pixels: a mean localisation error below one pixel, every frame detected
  // bar two. The path error is measured from the polyline through the waypoints' centres, whose
  // corners a fly-by cuts inside the 20 mm acceptance balls by design: RMS within that radius
  // (10.5 mm measured), and no more than one frame's travel (25 mm) beyond it anywhere.
  EXPECT_LT(m.at("localization_error_mm").at("mean").get<double>(), 5.0);
  EXPECT_LT(m.at("path_error_mm").at("rms").get<double>(), 20.0);
  EXPECT_LT(m.at("path_error_mm").at("max").get<double>(), 45.0);
  const double frames = o.at("frames").get<double>();
  EXPECT_GE(m.at("detection_rate").get<double>(), (frames - 2.0) / frames);
  EXPECT_LE(m.at("duty_cycle").at("max").get<double>(), m.at("duty_cycle").at("budget").get<double>() + 1e-9);
  EXPECT_GT(run.at("realtime_factor").get<double>(), 0.0);
  for (const char* stage : {"acquire_wall", "localize_wall", "track_wall", "control_wall", "image_age_at_command"})
    EXPECT_TRUE(m.at("latency_ms").contains(stage)) << stage;
  EXPECT_EQ(run.at("scenario").at("name"), "parcours");
  EXPECT_NE(stdout_->find("completed"), std::string::npos) << *stdout_;
}

TEST_F(SimulateParcours, WritesEveryOutput) {
  const json run = run_json();
  const std::size_t cycles = run.at("outcome").at("cycles").get<std::size_t>();
  const std::size_t frames = run.at("outcome").at("frames").get<std::size_t>();
  EXPECT_EQ(lines_of(*out_ / "trajectory.csv"), cycles + 1);
  std::ifstream csv(*out_ / "trajectory.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* col : {"time_s", "true_x_mm", "est_x_mm", "gx_mT_per_m", "events"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  EXPECT_TRUE(is_png(*out_ / "trajectory.png"));
  EXPECT_TRUE(is_png(*out_ / "timeline.png"));
  EXPECT_EQ(png_size(*out_ / "axes.png"), std::make_pair(1000, 840));  // x and z, the parcours' controlled axes
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(*out_ / "frames")) pngs += is_png(e.path());
  EXPECT_EQ(pngs, frames);
  // dicom/: one dynamic series, read back split into one volume per temporal position.
  const mri::DicomScan scan = mri::scan_dicom(*out_ / "dicom");
  EXPECT_EQ(scan.series.size(), frames);
  for (const mri::DicomSeries& s : scan.series) EXPECT_TRUE(s.readable()) << s.name();
  std::ifstream html(*out_ / "report.html");
  std::stringstream text;
  text << html.rdbuf();
  for (const char* ref : {"trajectory.png", "timeline.png", "axes.png", "frames/", "run.json", "<h2>Scenario</h2>", "kp 0.5 mT/m per mm",
                          "id=\"play\"", "\"0000.png\""})
    EXPECT_NE(text.str().find(ref), std::string::npos) << ref;
}

// The true vertical position of the target (mm) at every cycle of a run of `scenario`.
std::vector<double> true_y_mm(const json& scenario) {
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "s.json") << scenario.dump(1);
  const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "s.json") + " --out " + quoted(dir / "out") + " -q"));
  EXPECT_EQ(r.exit_code, 3) << "the run stops before its waypoint (exit 3, outputs written): " << r.err;
  EXPECT_NE(r.out.find("NOT completed, 0/1 waypoints, no lap (stopped at 1"), std::string::npos) << r.out;
  std::ifstream csv(dir / "out" / "trajectory.csv");
  std::string line;
  std::getline(csv, line);  // header
  std::vector<double> y;
  while (std::getline(csv, line)) {
    std::stringstream fields(line);
    std::string cell;
    for (int column = 0; column < 4; ++column) std::getline(fields, cell, ',');  // cycle, time_s, true_x, true_y
    y.push_back(std::stod(cell));
  }
  return y;
}

TEST(SimulateCli, GravityFeedForwardHoldsASinkingCapsule) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "two 3D runs through the ASan binary take minutes; the Release suite runs this test (the parcours runs under ASan)";
#endif
  // rise-3d's capsule is denser than water (floor at y = 40 mm, +y is down; resting, its centre is
  // at 37 mm). The first frame is played without propulsion, so it starts sinking; from then on the
  // "gravity" feed-forward alone must stop it (drag takes the speed it gained), while without it
  // it settles on the floor.
  std::ifstream in(fs::path(MRNAV_SOURCE_DIR) / "examples" / "scenarios" / "rise-3d.json");
  json s = json::parse(in);
  // Feedback only in the horizontal plane, weak, towards a waypoint it cannot reach in the run:
  // the vertical command is the feed-forward alone.
  s["navigator"]["controlled_axes"] = {"x", "z"};
  s["navigator"]["gains"] = {{"kp_mT_per_m_per_mm", 0.001}, {"ki_mT_per_m_per_mm_s", 0.0}};
  s["navigator"]["waypoints_mm"] = {{15, 0, 15}};
  s["navigator"]["max_time_s"] = 14;
  s["outputs"] = {{"frames", false}, {"dicom", false}};
  s["localizer"]["calibration_frames"] = 12;
  const std::vector<double> held = true_y_mm(s);
  s["navigator"]["feedforward_mT_per_m"] = {0, 0, 0};
  const std::vector<double> free = true_y_mm(s);
  ASSERT_GE(held.size(), 5u);
  ASSERT_GE(free.size(), 5u);
  EXPECT_GT(free.back(), 36.5) << "without the feed-forward it lies on the floor";
  EXPECT_LT(held.back(), 35.5) << "with it, it stays off the floor";
  // Once the speed gained in the first frame has decayed (three cycles, ~7 s: the drag time constant
  // m_eff / (6 pi mu r Schiller-Naumann factor) is ~1 s at these speeds), it is held within 1.5 mm
  // over the rest of the run; the pulsed lobes ripple by a few 0.1 mm.
  EXPECT_LT(std::abs(held.back() - held[3]), 1.5) << held[3] << " -> " << held.back() << " mm";
}

// A bad scenario is refused before anything runs: exit 2, the message names the key, no output.
void expect_refused(const json& scenario, const std::string& message_part) {
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "s.json") << scenario.dump(1);
  const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "s.json") + " --out " + quoted(dir / "out") + " -q"));
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find(message_part), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// A capsule pushed along B0 (+z, the frames' phase axis) moves 5 voxels during each frame: fitted
// from rest, the motion fell into a wrong minimum on half the frames (4-8 mm off, 2.66 mm mean over
// the run); the localiser now also starts from the track's velocity (0.41 mm mean, measured).
TEST(SimulateCli, ACapsuleMovingAlongB0IsFittedFromItsTracksMotion) {
  MRNAV_SKIP_UNDER_ASAN("a 12 s navigation run");
  json s = default_scenario();
  s["world"]["capsules"][0]["position_mm"] = {-85, -20, -90};
  s["navigator"]["waypoints_mm"] = {{-85, -20, 90}};
  s["navigator"]["max_time_s"] = 12;
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "s.json") << s.dump(1);
  const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "s.json") + " --out " + quoted(dir / "out") + " -q"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  std::ifstream in(dir / "out" / "run.json");
  const json m = json::parse(in).at("metrics");
  EXPECT_LT(m.at("localization_error_mm").at("mean").get<double>(), 1.0);
  EXPECT_LT(m.at("localization_error_mm").at("max").get<double>(), 3.0);
}

TEST(SimulateCli, RefusesBadScenarios) {
  const json base = default_scenario();
  json s = base;
  s["colour"] = "red";
  expect_refused(s, "colour");
  s = base;
  s["navigator"]["waypoints_mm"][1] = {400, -20, 0};
  expect_refused(s, "waypoints_mm[1]: outside the phantom");
  s = base;
  s["navigator"]["waypoints_mm"][2] = {0, -20, 0};
  expect_refused(s, "waypoints_mm[2]: inside or touching obstacle 0");
  s = base;
  s["navigator"]["gains"]["kp_mT_per_m_per_mm"] = -1;
  expect_refused(s, "kp_mT_per_m_per_mm");
  s = base;
  s["navigator"]["duty_cycle"] = 1.5;
  expect_refused(s, "duty_cycle");
  s = base;
  s["navigator"]["waypoint_passing"] = "flyby";
  expect_refused(s, "navigator.waypoint_passing: \"flyby\": expected stop or fly_by");
  s = base;  // contradictory limits: the ramps at this slew do not fit the lobe the duty cycle leaves
  s["navigator"]["limits"]["max_slew_T_per_m_per_s"] = 0.5;
  expect_refused(s, "navigator");
  s = base;  // a capsule heavier than water on the floor that 20 mT/m cannot push past friction
  s["world"]["capsules"][0]["floating"] = false;
  s["world"]["capsules"][0]["mass_g"] = 1.0;
  s["world"]["capsules"][0]["position_mm"] = {-90, 17, -90};
  for (json& w : s["navigator"]["waypoints_mm"]) w[1] = 17;  // on the floor, where it lies
  expect_refused(s, "cannot");
  s = base;  // projection tracking: strict keys, named ranges, and its lobe against the slew
  s["tracking"] = {{"projections_per_frame", 4}, {"colour", 1}};
  expect_refused(s, ".tracking: unknown key");
  s["tracking"] = {{"projections_per_frame", 4}, {"offset_hz", 100}};
  expect_refused(s, ".tracking.offset_hz (offset_Hz)");
  s["tracking"] = {{"projections_per_frame", 4}, {"axes", {"x", "w"}}};
  expect_refused(s, ".tracking.axes");
  s["tracking"] = {{"projections_per_frame", 4}};
  s["navigator"]["limits"]["max_slew_T_per_m_per_s"] = 1.5;  // 27 ms of ramps: the frames' lobe fits, a 10 ms one does not
  s["navigator"]["imaging"]["tr_ms"] = 60;
  expect_refused(s, ".tracking.tr_ms");
  const auto r = run_command(mrnav_cmd("simulate /nonexistent/s.json -q"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

// Projections between frames (scenario "tracking"): played after every frame along the controlled
// axes in turn, each fitted and recorded in run.json with its truth; the rates and counts agree. At
// the parcours' own receiver (frames at SNR 40) this capsule's lobes lie below the projections' noise
// (docs/navigation.md); at SNR 200 they are fitted to 0.24-0.31 mm along their axes over the whole
// lap (bench/projection_tracking_table.sh) and used: here 8 s of it, bounds twice what it measured.
// A noiseless scanner ("snr": 0) and a very clean one (SNR 1000) once lost the capsule on every
// frame: the EM segmentation merged its void into a large region (or found no object at all), so
// no candidate lay near it. The artifact's template match now gives candidates whenever no
// segmented one matches.
TEST(SimulateCli, ANoiselessOrVeryCleanScannerStillFindsTheCapsule) {
  for (const double snr : {0.0, 1000.0}) {
    SCOPED_TRACE("snr " + std::to_string(snr));
    json s = default_scenario();
    s["scanner"]["snr"] = snr;
    s["navigator"]["max_time_s"] = 6;
    s["outputs"] = {{"frames", false}, {"dicom", false}};
    const auto dir = testing::scratch_dir();
    std::ofstream(dir / "s.json") << s.dump(1);
    const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "s.json") + " --out " + quoted(dir / "out") + " -q"));
    ASSERT_EQ(r.exit_code, 3) << r.err;  // stopped at max_time_s
    std::ifstream in(dir / "out" / "run.json");
    const json m = json::parse(in).at("metrics");
    EXPECT_EQ(m.at("detection_rate").get<double>(), 1.0);
    EXPECT_LT(m.at("localization_error_mm").at("max").get<double>(), 5.0);  // under the 5 mm pixel
  }
}

// A 3D run's climb is seen from the side too (issue 22: rise-3d's trajectory.png showed only the
// horizontal plane): a second panel below the top view.
TEST(SimulateCli, A3dRunIsPlottedFromAboveAndFromTheSide) {
  std::ifstream in(fs::path(MRNAV_SOURCE_DIR) / "examples" / "scenarios" / "rise-3d.json");
  json s = json::parse(in);
  s["navigator"]["max_time_s"] = 2;
  s["outputs"] = {{"frames", false}, {"dicom", false}};
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "s.json") << s.dump(1);
  const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "s.json") + " --out " + quoted(dir / "out") + " -q"));
  ASSERT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(png_size(dir / "out" / "trajectory.png"), std::make_pair(1100, 1500));
}

TEST(SimulateCli, ProjectionTrackingIsPlayedAndRecorded) {
  json s = default_scenario();
  s["tracking"] = {{"projections_per_frame", 6}};
  s["scanner"]["snr"] = 200;
  s["navigator"]["max_time_s"] = 8;
  s["outputs"] = {{"frames", false}, {"dicom", false}};
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "s.json") << s.dump(1);
  const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "s.json") + " --out " + quoted(dir / "out") + " -q"));
  ASSERT_EQ(r.exit_code, 3) << r.err;  // stopped at max_time_s, the outputs written
  std::ifstream in(dir / "out" / "run.json");
  const json run = json::parse(in);
  const json& m = run.at("metrics");
  const std::size_t frames = m.at("measurements").at("frame").get<std::size_t>();
  const std::size_t projections = m.at("measurements").at("projection").get<std::size_t>();
  ASSERT_GE(frames, 2u);
  EXPECT_EQ(projections, 6 * frames);  // the route is not done in 4 s: every frame is followed by its six
  ASSERT_EQ(run.at("projections").size(), projections);
  EXPECT_EQ(run.at("scenario").at("tracking").at("projections_per_frame"), 6);
  std::size_t used = 0;
  for (std::size_t i = 0; i < projections; ++i) {
    const json& p = run.at("projections")[i];
    EXPECT_EQ(p.at("axis"), i % 2 == 0 ? "x" : "z");
    EXPECT_TRUE(p.contains("truth_mm"));
    used += p.at("used").get<bool>();
  }
  EXPECT_EQ(m.at("measurements").at("projection_used").get<std::size_t>(), used);
  std::printf("%zu of %zu projections used, fit error mean %.2f mm, estimate error mean %.2f mm\n", used, projections,
              m.at("projection_error_mm").at("mean").get<double>(), m.at("estimate_error_mm").at("mean").get<double>());
  EXPECT_GT(used, projections / 2);
  EXPECT_LT(m.at("projection_error_mm").at("mean").get<double>(), 0.6);
  const double simulated_s = run.at("outcome").at("simulated_s").get<double>();
  EXPECT_NEAR(m.at("update_rate_hz").get<double>(), static_cast<double>(frames + used) / simulated_s, 1e-9);
  EXPECT_TRUE(is_png(dir / "out" / "timeline.png"));
}

TEST(SimulateCli, SlabProjectionsTrackAtTheFramesReceiver) {
  MRNAV_SKIP_UNDER_ASAN("a navigation run with 4x4x6-spin projections");
  // At SNR 40, where the off-resonance projections' lobes are below the noise (docs/navigation.md),
  // the dent in a projection of the whole slice is 15-45 noise units deep.
  json s = default_scenario();
  s["tracking"] = {{"projections_per_frame", 16}, {"excitation", "slab"}, {"samples", 64}, {"fov_mm", 320},
                   {"bandwidth_hz_per_px", 260}, {"te_ms", 5}, {"tr_ms", 9}, {"flip_deg", 20}};
  s["navigator"]["max_time_s"] = 6;
  s["outputs"] = {{"frames", false}, {"dicom", false}};
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "s.json") << s.dump(1);
  const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "s.json") + " --out " + quoted(dir / "out") + " -q"));
  ASSERT_EQ(r.exit_code, 3) << r.err;
  std::ifstream in(dir / "out" / "run.json");
  const json run = json::parse(in);
  const json& m = run.at("metrics");
  EXPECT_EQ(run.at("scenario").at("tracking").at("excitation"), "slab");
  const std::size_t projections = m.at("measurements").at("projection").get<std::size_t>();
  const std::size_t used = m.at("measurements").at("projection_used").get<std::size_t>();
  // Measured: 80 of 80 used, fits 0.46 mm off on average, 11.8 Hz (the whole parcours: 352 of 352, 0.33 mm).
  EXPECT_GE(projections, 48u);
  EXPECT_GT(used, 9 * projections / 10);
  EXPECT_LT(m.at("projection_error_mm").at("mean").get<double>(), 1.0);
  EXPECT_GT(m.at("update_rate_hz").get<double>(), 8.0);

  // A slab reads along the frame's own plane: y is the coronal frame's slice normal.
  s["tracking"]["axes"] = {"x", "y"};
  std::ofstream(dir / "bad.json") << s.dump(1);
  const auto bad = run_command(mrnav_cmd("simulate " + quoted(dir / "bad.json") + " --out " + quoted(dir / "bad") + " -q"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("tracking.axes"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad" / "run.json"));
}

}  // namespace
}  // namespace mrnav
