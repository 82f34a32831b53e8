// mrnav scanner-emulator + mrnav navigate on loopback (issue 7): the parcours
// through the network completes like `mrnav simulate` (lap within 10 %) with every
// output; with injected faults (a dropped frame every 9, a 500 ms stall, a 1.5 s
// disconnect in the middle) it stays safe -- zero propulsion after every fault,
// the watchdog's events recorded -- reconnects and completes; bad addresses are
// refused with nothing written.

#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "tests/testing/idle_connections.hpp"
#include "tests/testing/sanitizers.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_command;

using testing::mrnav_cmd;
using testing::quoted;

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// The emulator in the background (its output in a log), its port once it listens; killed at the end
// if a failed navigate left it waiting.
class Emulator {
 public:
  Emulator(const fs::path& dir, const std::string& args) : dir_(dir) {
    const auto r = run_command(mrnav_cmd("scanner-emulator --port 0 --port-file " + quoted(dir / "port") + " " + args) + " > " +
                               quoted(dir / "emulator.log") + " 2>&1 & echo $! > " + quoted(dir / "pid"));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    for (int i = 0; i < 300 && !fs::exists(dir / "port"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream(dir / "port") >> port_;
    std::ifstream(dir / "pid") >> pid_;
  }
  ~Emulator() {
    if (pid_ > 0) ::kill(pid_, SIGTERM);  // no-op when it ended after STOP
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  std::string log() const {
    std::ifstream in(dir_ / "emulator.log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  fs::path dir_;
  int port_ = 0;
  pid_t pid_ = 0;
};

double simulate_lap_s() {
  const fs::path out = testing::scratch_dir() / "sim";
  const auto r = run_command(mrnav_cmd("simulate --out " + quoted(out) + " -q"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return read_json(out / "run.json").at("outcome").at("lap_time_s").get<double>();
}

TEST(NavigateCli, ParcoursThroughTheEmulatorMatchesSimulate) {
  MRNAV_SKIP_UNDER_ASAN("two whole parcours runs (emulator and simulate); the codec and link tests run under ASan");
  const fs::path dir = testing::scratch_dir();
  const double sim_lap_s = simulate_lap_s();
  Emulator emulator(dir, "");
  ASSERT_GT(emulator.port(), 0) << emulator.log();
  const auto r = run_command(mrnav_cmd("navigate --scanner igtl://127.0.0.1:" + std::to_string(emulator.port()) + " --out " +
                                       quoted(dir / "out") + " -q"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << emulator.log();
  const json run = read_json(dir / "out" / "run.json");
  const json& o = run.at("outcome");
  EXPECT_TRUE(o.at("completed").get<bool>());
  EXPECT_EQ(o.at("waypoints_reached").get<int>(), 4);
  // Same world, seed and localiser calibration as simulate; the emulator's imager has not drawn the
  // calibration frames first, so its noise differs: the 10 %.
  EXPECT_NEAR(o.at("lap_time_s").get<double>(), sim_lap_s, 0.1 * sim_lap_s);
  EXPECT_EQ(o.at("collisions").get<int>(), 0);
  // Ground truth came over the GroundTruth device: the localisation error is measured, under a 5 mm pixel.
  EXPECT_LT(run.at("metrics").at("localization_error_mm").at("mean").get<double>(), 5.0);
  for (const char* f : {"run.json", "trajectory.csv", "trajectory.png", "timeline.png", "frames", "dicom", "report.html", "network.json"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  const json net = read_json(dir / "out" / "network.json");
  EXPECT_EQ(net.at("watchdog_events").size(), 0u);
  EXPECT_EQ(net.at("frame_round_trip").at("count").get<std::size_t>(), o.at("frames").get<std::size_t>());
  EXPECT_NE(emulator.log().find("session ended"), std::string::npos) << emulator.log();
}

// `mrnav navigate SCENARIO` against the emulator, quiet, into `out`.
testing::CommandResult navigate_against(Emulator& emulator, const fs::path& scenario, const fs::path& out) {
  return run_command(mrnav_cmd("navigate " + quoted(scenario) + " --scanner igtl://127.0.0.1:" + std::to_string(emulator.port()) +
                               " --out " + quoted(out) + " -q"));
}

// Projection tracking through the network: PROJECT and its Projection message, the ground truth at
// each echo, the fits in navigate as in simulate (the emulator at SNR 200, where they are usable:
// tests/e2e/simulate_cli_test.cpp).
TEST(NavigateCli, ProjectionsTravelOverOpenIgtLink) {
  const fs::path dir = testing::scratch_dir();
  json s = json::parse(run_command(mrnav_cmd("simulate --print-default-scenario")).out);
  s["tracking"] = {{"projections_per_frame", 6}};
  s["scanner"]["snr"] = 200;
  s["navigator"]["max_time_s"] = 6;
  s["outputs"] = {{"frames", false}, {"dicom", false}};
  std::ofstream(dir / "s.json") << s.dump(1);
  Emulator emulator(dir, quoted(dir / "s.json"));
  ASSERT_GT(emulator.port(), 0) << emulator.log();
  const auto r = navigate_against(emulator, dir / "s.json", dir / "out");
  ASSERT_EQ(r.exit_code, 3) << r.out << r.err << emulator.log();  // stopped at max_time_s
  const json run = read_json(dir / "out" / "run.json");
  const json& m = run.at("metrics").at("measurements");
  EXPECT_EQ(m.at("projection").get<std::size_t>(), 6 * m.at("frame").get<std::size_t>());
  EXPECT_GT(m.at("projection_used").get<std::size_t>(), m.at("projection").get<std::size_t>() / 2);
  EXPECT_EQ(run.at("metrics").at("projection_error_mm").at("count"), m.at("projection_fitted"));  // every truth arrived
  EXPECT_LT(run.at("metrics").at("projection_error_mm").at("mean").get<double>(), 0.6);
  EXPECT_EQ(read_json(dir / "out" / "network.json").at("watchdog_events").size(), 0u);
}

TEST(NavigateCli, SlabProjectionsTravelOverOpenIgtLink) {
  MRNAV_SKIP_UNDER_ASAN("a navigation run with 4x4x6-spin projections through the emulator");
  // PROJECT carries the protocol's excitation: the emulator plays slab projections of its frame's slice.
  const fs::path dir = testing::scratch_dir();
  json s = json::parse(run_command(mrnav_cmd("simulate --print-default-scenario")).out);
  s["tracking"] = {{"projections_per_frame", 8}, {"excitation", "slab"}, {"samples", 64}, {"fov_mm", 320},
                   {"bandwidth_hz_per_px", 260}, {"te_ms", 5}, {"tr_ms", 9}, {"flip_deg", 20}};
  s["navigator"]["max_time_s"] = 4;
  s["outputs"] = {{"frames", false}, {"dicom", false}};
  std::ofstream(dir / "s.json") << s.dump(1);
  Emulator emulator(dir, quoted(dir / "s.json"));
  ASSERT_GT(emulator.port(), 0) << emulator.log();
  const auto r = navigate_against(emulator, dir / "s.json", dir / "out");
  ASSERT_EQ(r.exit_code, 3) << r.out << r.err << emulator.log();
  const json run = read_json(dir / "out" / "run.json");
  const json& m = run.at("metrics").at("measurements");
  EXPECT_GE(m.at("projection").get<std::size_t>(), 16u);
  EXPECT_GT(m.at("projection_used").get<std::size_t>(), 9 * m.at("projection").get<std::size_t>() / 10);
  EXPECT_LT(run.at("metrics").at("projection_error_mm").at("mean").get<double>(), 1.0);
}

TEST(NavigateCli, FaultsStaySafeAndResume) {
  MRNAV_SKIP_UNDER_ASAN("a whole faulty parcours run; the navigator's fault tests run under ASan");
  const fs::path dir = testing::scratch_dir();
  Emulator emulator(dir, "--fault-disconnect-at-s 12 --fault-disconnect-s 1.5 --fault-stall-at-s 20 --fault-stall-ms 500 --fault-drop-every 9");
  ASSERT_GT(emulator.port(), 0) << emulator.log();
  const auto r = run_command(mrnav_cmd("navigate --scanner igtl://127.0.0.1:" + std::to_string(emulator.port()) + " --out " +
                                       quoted(dir / "out") + " -q --max-time-s 90"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << emulator.log();
  const json run = read_json(dir / "out" / "run.json");
  EXPECT_TRUE(run.at("outcome").at("completed").get<bool>()) << "it resumes after every fault";
  const json net = read_json(dir / "out" / "network.json");
  std::set<std::string> watchdog, link;
  for (const json& e : net.at("watchdog_events")) watchdog.insert(e.at("kind").get<std::string>());
  for (const json& e : net.at("link_events")) link.insert(e.at("kind").get<std::string>() + (e.at("detail").get<std::string>().find("reconnected") != std::string::npos ? " again" : ""));
  EXPECT_TRUE(watchdog.count("missing_frame")) << net.dump(1);
  EXPECT_TRUE(watchdog.count("late_frame")) << net.dump(1);
  EXPECT_TRUE(link.count("disconnected")) << net.dump(1);
  EXPECT_TRUE(link.count("connect_failed")) << "the outage outlasts the first attempts";
  EXPECT_TRUE(link.count("connected again")) << net.dump(1);
  // Safe: the cycle after every fault plays zero propulsion (the command columns of the next row).
  std::ifstream csv(dir / "out" / "trajectory.csv");
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(csv, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  ASSERT_GT(rows.size(), 2u);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  const std::size_t events = col("events"), gx = col("gx_mT_per_m"), gz = col("gz_mT_per_m");
  std::size_t faults = 0;
  for (std::size_t i = 1; i + 1 < rows.size(); ++i) {
    if (rows[i].size() <= events || rows[i][events].empty()) continue;
    ++faults;
    EXPECT_EQ(std::stod(rows[i + 1][gx]), 0.0) << "cycle after row " << i << " (" << rows[i][events] << ")";
    EXPECT_EQ(std::stod(rows[i + 1][gz]), 0.0) << "cycle after row " << i;
  }
  EXPECT_GE(faults, 3u);
}

// Slice following (--follow-plane): PLANE_0 before every ACQUIRE, re-centred on the capsule once its
// predicted position is a quarter field of view (80 mm) from the plane's centre. The emulator images
// the moved plane, the frames arrive with that geometry, the localiser preprocesses them on it and the
// parcours completes with the capsule near the centre of every frame.
TEST(NavigateCli, FollowPlaneMovesTheFramesWithTheCapsule) {
  MRNAV_SKIP_UNDER_ASAN("a whole parcours run with model rebuilds per plane; the plane codec and server tests run under ASan");
  const fs::path dir = testing::scratch_dir();
  Emulator emulator(dir, "");
  ASSERT_GT(emulator.port(), 0) << emulator.log();
  const auto r = run_command(mrnav_cmd("navigate --scanner igtl://127.0.0.1:" + std::to_string(emulator.port()) + " --out " +
                                       quoted(dir / "out") + " -q --follow-plane"));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << emulator.log();
  const json run = read_json(dir / "out" / "run.json");
  const json& o = run.at("outcome");
  EXPECT_TRUE(o.at("completed").get<bool>());
  EXPECT_EQ(o.at("waypoints_reached").get<int>(), 4);
  EXPECT_EQ(o.at("collisions").get<int>(), 0);
  // As on the fixed plane (under a 5 mm pixel): the moved frames are localised as well.
  EXPECT_LT(run.at("metrics").at("localization_error_mm").at("mean").get<double>(), 5.0);
  const json net = read_json(dir / "out" / "network.json");
  EXPECT_EQ(net.at("watchdog_events").size(), 0u);
  const json& plane = net.at("scan_plane");
  const std::size_t frames = o.at("frames").get<std::size_t>();
  EXPECT_TRUE(plane.at("follow").get<bool>());
  EXPECT_EQ(plane.at("planes_sent").get<std::size_t>(), frames);
  EXPECT_NE(emulator.log().find("received " + std::to_string(frames) + ": TRANSFORM PLANE_0"), std::string::npos) << emulator.log();
  EXPECT_EQ(emulator.log().find("dropped"), std::string::npos) << emulator.log();
  // The frames' centres as the IMAGE geometry gave them: on the prescription's 5 mm grid, at its slice
  // position y = -8 mm (a 2D frame does not measure the capsule's height), in several places.
  const json& centers = plane.at("frame_centers_mm");
  ASSERT_EQ(centers.size(), frames);
  std::set<std::pair<long, long>> distinct;
  for (const json& c : centers) {
    const double x = c[0].get<double>(), y = c[1].get<double>(), z = c[2].get<double>();
    EXPECT_NEAR(y, -8.0, 1e-3);
    EXPECT_NEAR(x / 5.0, std::round(x / 5.0), 1e-3) << x;  // float32 mm on the wire: 1e-5 mm
    EXPECT_NEAR(z / 5.0, std::round(z / 5.0), 1e-3) << z;
    distinct.insert({std::lround(x), std::lround(z)});
  }
  EXPECT_GE(distinct.size(), 4u) << centers.dump();  // the parcours is a 180 mm square: a move per side at least
  EXPECT_EQ(plane.at("localizer_geometries").get<std::size_t>(), distinct.size() - 1) << "one preprocessing per moved centre";
  // The true capsule lies within the recentre distance (80 mm) of every frame's centre after the first
  // (imaged at the prescription, centre 0, with the capsule starting at (-90, -90) mm), plus 5 mm for the
  // error of the tracker's one-cycle prediction (the mean localisation error is ~4 mm). On the fixed
  // plane the corners of the parcours are 90 mm out along both axes.
  std::ifstream csv(dir / "out" / "trajectory.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) header.push_back(c);
  }
  const auto col = [&](const std::string& name) { return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin()); };
  const std::size_t tx = col("true_x_mm"), tz = col("true_z_mm");
  std::size_t row = 0;
  double worst_mm = 0.0;
  for (; std::getline(csv, line) && row < centers.size(); ++row) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (row == 0) continue;
    worst_mm = std::max({worst_mm, std::abs(std::stod(cells.at(tx)) - centers[row][0].get<double>()),
                         std::abs(std::stod(cells.at(tz)) - centers[row][2].get<double>())});
  }
  EXPECT_EQ(row, frames) << "a row per frame (every cycle had one)";
  EXPECT_LT(worst_mm, 85.0);
}

// The emulator killed (-9) mid-run: navigate kept reconnecting for 567 s and then exited 0. Now a
// scanner unreachable past --reconnect-budget-s ends the run: one line saying so, the outputs up
// to then with the outcome "scanner lost", exit 3.
TEST(NavigateCli, ALostScannerEndsTheRunWithItsOutputs) {
  MRNAV_SKIP_UNDER_ASAN("the calibration and frames");
  const fs::path dir = testing::scratch_dir();
  // The link drops at scanner time 10 s and nobody can connect for 10 min; once it has, the
  // emulator is killed (-9) as well: gone for good, at a moment the test knows.
  Emulator emulator(dir, "-v --fault-disconnect-at-s 10 --fault-disconnect-s 600");
  ASSERT_GT(emulator.port(), 0) << emulator.log();
  const auto start = std::chrono::steady_clock::now();
  // In the background, its exit status into nav.rc.
  const auto nav = run_command("(" + mrnav_cmd("navigate --scanner igtl://127.0.0.1:" + std::to_string(emulator.port()) + " --out " +
                                               quoted(dir / "out") + " -q --reconnect-budget-s 2") +
                               " > " + quoted(dir / "nav.out") + " 2> " + quoted(dir / "nav.err") + "; echo $? > " + quoted(dir / "nav.rc") +
                               ") > /dev/null 2>&1 &");
  ASSERT_EQ(nav.exit_code, 0);
  for (int i = 0; i < 600 && emulator.log().find("injected disconnect") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(::kill(emulator.pid(), SIGKILL), 0) << emulator.log();
  // The shell creates nav.rc before echo writes into it: wait for its status, not for the file.
  auto status_written = [&] { return fs::exists(dir / "nav.rc") && fs::file_size(dir / "nav.rc") > 0; };
  for (int i = 0; i < 600 && !status_written(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(fs::exists(dir / "nav.rc")) << "navigate still runs after 60 s";
  int rc = -1;
  std::ifstream(dir / "nav.rc") >> rc;
  std::ifstream err_file(dir / "nav.err");
  const std::string err((std::istreambuf_iterator<char>(err_file)), std::istreambuf_iterator<char>());
  EXPECT_EQ(rc, 3) << err;
  EXPECT_LT(wall_s, 40.0) << "the run ends soon after the budget, not at max_time_s";
  ASSERT_TRUE(fs::exists(dir / "out" / "run.json")) << err;
  const json run = read_json(dir / "out" / "run.json");
  EXPECT_EQ(run.at("outcome").at("ended_by"), "scanner lost") << run.at("outcome").dump(1);
  EXPECT_FALSE(run.at("outcome").at("completed").get<bool>());
  EXPECT_EQ(read_json(dir / "out" / "network.json").at("outcome"), "scanner lost");
  EXPECT_NE(err.find("the run ended: no scanner at 127.0.0.1:"), std::string::npos) << err;
}

// Issue 25: 200 idle connections once kept navigate out of the emulator (one client at a time,
// backlog 4): navigate failed after 5 s. Now navigate is served beside them, the silent ones are
// closed, and the emulator's memory does not grow with them.
TEST(NavigateCli, IdleConnectionsDoNotLockOutNavigate) {
  const fs::path dir = testing::scratch_dir();
  json s = json::parse(run_command(mrnav_cmd("simulate --print-default-scenario")).out);
  s["navigator"]["max_time_s"] = 3;
  s["outputs"] = {{"frames", false}, {"dicom", false}};
  std::ofstream(dir / "s.json") << s.dump(1);
  Emulator emulator(dir, quoted(dir / "s.json"));
  ASSERT_GT(emulator.port(), 0) << emulator.log();
  const long before_kib = testing::resident_kib(emulator.pid());
  testing::IdleConnections idle(emulator.port(), 200);
  ASSERT_EQ(idle.size(), 200u);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // taken in (the emulator polls every 0.2 s)
  const long during_kib = testing::resident_kib(emulator.pid());
  const auto r = run_command(mrnav_cmd("navigate " + quoted(dir / "s.json") + " --scanner igtl://127.0.0.1:" +
                                       std::to_string(emulator.port()) + " --out " + quoted(dir / "out") + " -q"));
  ASSERT_EQ(r.exit_code, 3) << r.out << r.err << emulator.log();  // stopped at max_time_s, having been served
  EXPECT_GT(read_json(dir / "out" / "run.json").at("outcome").at("frames").get<int>(), 0);
  std::printf("scanner-emulator resident memory: %ld KiB before, %ld KiB with %zu idle connections\n", before_kib, during_kib,
              idle.size());
  EXPECT_LT(during_kib, before_kib + 8 * 1024) << "memory grew with idle connections";
  for (int i = 0; i < 100 && emulator.log().find("never spoke") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_NE(emulator.log().find("connection(s) that never spoke"), std::string::npos) << emulator.log();
}

TEST(NavigateCli, RefusesBadAddressesAndAbsentScanners) {
  const fs::path dir = testing::scratch_dir();
  auto r = run_command(mrnav_cmd("navigate --scanner tcp://x:1 --out " + quoted(dir / "a") + " -q"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--scanner"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "a"));
  // A port nobody listens on: not bad input (exit 1), nothing written.
  r = run_command(mrnav_cmd("navigate --scanner igtl://127.0.0.1:1 --out " + quoted(dir / "b") + " -q --connect-timeout-s 0.2"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no scanner"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "b"));
  // --follow-recentre-mm means nothing without --follow-plane.
  r = run_command(mrnav_cmd("navigate --scanner igtl://127.0.0.1:1 --follow-recentre-mm 10 --out " + quoted(dir / "c") + " -q"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--follow-plane"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "c"));
  // The emulator warns when told to bind beyond loopback.
  Emulator wide(dir, "--bind 0.0.0.0 --idle-timeout-s 1");
  EXPECT_NE(wide.log().find("warning: binding 0.0.0.0"), std::string::npos) << wide.log();
}

}  // namespace
}  // namespace mrnav
