// mrnav sweep end to end: the same sweep on one process, two workers and
// three MPI ranks gives the same tables; bad input runs nothing; a failing run
// is a row; a killed sweep resumes.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/json.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::testing {
namespace {
namespace fs = std::filesystem;

// A small world that runs in well under a second: an 80 mm box, one waypoint, 32x32 frames.
constexpr const char* kBox = R"({
  "name": "box",
  "world": {
    "container": {"min_mm": [-40, -40, -40], "max_mm": [40, 20, 40], "water_surface_mm": 20},
    "capsules": [{"name": "capsule", "radius_mm": 3.0, "mass_g": 0.07, "magnetic_volume_mm3": 28,
                  "saturation_A_per_m": 23873, "floating": true, "position_mm": [-15, -20, -15]}]
  },
  "navigator": {
    "imaging": {"sequence": "gre", "plane": "coronal", "matrix": [32, 32], "fov_mm": [120, 120, 10],
                "center_mm": [0, -8, 0], "slice_thickness_mm": 10, "te_ms": 5, "tr_ms": 9, "flip_deg": 20,
                "bandwidth_hz_per_px": 260},
    "controlled_axes": ["x", "z"],
    "waypoints_mm": [[15, -20, 15]], "acceptance_radius_mm": 6, "max_time_s": 6
  },
  "scanner": {"b0_T": 3.0, "snr": 40},
  "localizer": {"calibration_frames": 8, "roi_margin_voxels": 2}
})";

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

struct SweepFiles {
  fs::path dir = scratch_dir();
  fs::path sweep = dir / "sweep.json";
  explicit SweepFiles(const std::string& sweep_text) {
    std::ofstream(dir / "box.json") << kBox;
    std::ofstream(sweep) << sweep_text;
  }
  CommandResult run(const std::string& out, const std::string& flags = "") const {
    return run_command(mrnav_cmd("sweep " + quoted(sweep) + " --out " + quoted(dir / out) + " -q " + flags));
  }
};

constexpr const char* kGrid = R"({"scenario": "box.json", "grid": {"/navigator/gains/kp_mT_per_m_per_mm": [0.25, 1.0]}, "repeats": 2})";

std::string mpirun() {
  // Under ASan the ranks run without LeakSanitizer: Open MPI's plugins allocate and are unloaded
  // by MPI_Finalize, so their blocks cannot even be attributed to a library (an unknown module)
  // to suppress. mrnav's own code in these commands is leak-checked by the single-process runs.
  std::string cmd = "ASAN_OPTIONS=detect_leaks=0 mpirun --oversubscribe -np 3";
  if (geteuid() == 0) cmd += " --allow-run-as-root";
  return cmd;
}

TEST(SweepCli, OneProcessTwoWorkersAndThreeMpiRanksWriteTheSameTables) {
  const SweepFiles f(kGrid);
  const CommandResult one = f.run("j1", "-j 1");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_NE(one.out.find("4 runs (2 points x 2 repeats)"), std::string::npos) << one.out;
  const CommandResult two = f.run("j2", "-j 2");
  ASSERT_EQ(two.exit_code, 0) << two.err;
  ASSERT_EQ(system("command -v mpirun > /dev/null"), 0) << "mpirun is missing: ./run setup installs openmpi-bin";
  const CommandResult mpi = run_command(mpirun() + " " + mrnav_cmd("sweep " + quoted(f.sweep) + " --out " + quoted(f.dir / "mpi") + " -q"));
  ASSERT_EQ(mpi.exit_code, 0) << mpi.out << mpi.err;
  for (const char* name : {"sweep.csv", "sweep.json", "plan.json"}) {
    const std::string reference = read_text(f.dir / "j1" / name);
    ASSERT_FALSE(reference.empty()) << name;
    EXPECT_EQ(read_text(f.dir / "j2" / name), reference) << name << ": -j 2 differs from -j 1";
    EXPECT_EQ(read_text(f.dir / "mpi" / name), reference) << name << ": mpirun -np 3 differs from -j 1";
  }
  for (const char* name : {"sweep.png", "report.html", "runs/00003/run.json", "runs/00003/trajectory.csv"})
    EXPECT_TRUE(fs::exists(f.dir / "mpi" / name)) << name;
  EXPECT_FALSE(fs::exists(f.dir / "j1" / "runs/00000/frames")) << "frames are kept only with --keep frames";

  // The tables agree with the runs' records: point 1 is kp 1.0, runs 2 and 3, seeds 1 and 2.
  const json::Json summary = json::parse_file(f.dir / "j1" / "sweep.json");
  const json::Json& p1 = summary.at("points").at(1);
  EXPECT_EQ(p1.at("parameters").at("/navigator/gains/kp_mT_per_m_per_mm"), 1.0);
  EXPECT_EQ(p1.at("runs"), json::Json::parse("[2, 3]"));
  EXPECT_EQ(p1.at("seeds"), json::Json::parse("[1, 2]"));
  const json::Json r2 = json::parse_file(f.dir / "j1" / "runs/00002/run.json");
  const json::Json r3 = json::parse_file(f.dir / "j1" / "runs/00003/run.json");
  EXPECT_EQ(r3.at("scenario").at("scanner").at("seed"), 2);
  EXPECT_EQ(r3.at("sweep").at("parameters").at("/navigator/gains/kp_mT_per_m_per_mm"), 1.0);
  const double e2 = r2.at("metrics").at("localization_error_mm").at("mean"), e3 = r3.at("metrics").at("localization_error_mm").at("mean");
  EXPECT_DOUBLE_EQ(p1.at("localization_error_mean_mm").at("mean").get<double>(), (e2 + e3) / 2);
  const double completed = (r2.at("outcome").at("completed").get<bool>() ? 0.5 : 0.0) + (r3.at("outcome").at("completed").get<bool>() ? 0.5 : 0.0);
  EXPECT_DOUBLE_EQ(p1.at("completion_rate").get<double>(), completed);
}

TEST(SweepCli, ABadKeyOrValueIsRefusedBeforeAnyRun) {
  const SweepFiles f(R"({"scenario": "box.json", "grid": {"/navigator/gainz/kp": [1], "/scanner/snr": [20, -5]}})");
  const CommandResult r = f.run("out");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("sweep.json: run 0 (/navigator/gainz/kp = 1, /scanner/snr = 20)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gainz"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(f.dir / "out")) << "nothing may be written for a sweep that is refused";
  const SweepFiles g(R"({"scenario": "nowhere.json"})");
  const CommandResult missing = g.run("out");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("\"nowhere.json\" is neither a built-in scenario (parcours) nor a file"), std::string::npos) << missing.err;
}

// In 7.5 mm pixels an ROI margin of 10 voxels leaves nothing of this 80 mm box: the run fails when
// it sets up its localiser (the scenario's reader cannot know), and the sweep records it and goes on.
TEST(SweepCli, ARunThatFailsIsARowWithItsError) {
  const SweepFiles f(R"({"scenario": "box.json",
                         "grid": {"/localizer/roi_margin_voxels": [2, 10], "/navigator/imaging/fov_mm": [[240, 240, 10]]}})");
  const CommandResult r = f.run("out", "-j 2 --keep frames");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 failed"), std::string::npos) << r.out;
  for (const char* kept : {"frames", "dicom", "trajectory.png", "report.html"})  // --keep frames: all simulate writes
    EXPECT_TRUE(fs::exists(f.dir / "out/runs/00000" / kept)) << kept;
  EXPECT_EQ(json::parse_file(f.dir / "out/runs/00000/run.json").at("sweep").at("run"), 0);
  EXPECT_FALSE(fs::exists(f.dir / "out/runs/00001/frames")) << "a failed run holds its record only";
  const std::string csv = read_text(f.dir / "out" / "sweep.csv");
  EXPECT_NE(csv.find("localizer.roi_margin_voxels: no voxel of the frame is left in the fluid"), std::string::npos) << csv;
  const json::Json summary = json::parse_file(f.dir / "out" / "sweep.json");
  EXPECT_EQ(summary.at("failed"), 1);
  EXPECT_EQ(summary.at("points").at(1).at("failed"), 1);
  EXPECT_EQ(summary.at("points").at(1).at("completion_rate"), 0.0);
  EXPECT_TRUE(summary.at("points").at(1).at("lap_s").at("mean").is_null());
}

TEST(SweepCli, AKilledSweepResumesWithWhatItHadAndEndsAsAnUninterruptedOne) {
  const SweepFiles f(R"({"scenario": "box.json", "grid": {"/scanner/snr": [20, 30, 40, 50, 60, 70]}})");
  ASSERT_EQ(f.run("whole").exit_code, 0);
  // Killed (SIGKILL, no chance to tidy up) once its first run is recorded.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string bin = mrnav_binary().string(), sweep = f.sweep.string(), out = (f.dir / "cut").string();
    execl(bin.c_str(), bin.c_str(), "sweep", sweep.c_str(), "--out", out.c_str(), "-q", static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(f.dir / "cut/runs/00000/run.json") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep ended before it was killed: make it longer";
  EXPECT_FALSE(fs::exists(f.dir / "cut/sweep.csv"));

  const CommandResult resumed = run_command(mrnav_cmd("sweep " + quoted(f.sweep) + " --out " + quoted(f.dir / "cut")));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find("6 runs, 6 to run"), std::string::npos) << "the recorded run was run again: " << resumed.err;
  EXPECT_EQ(read_text(f.dir / "cut/sweep.csv"), read_text(f.dir / "whole/sweep.csv"));
  EXPECT_EQ(read_text(f.dir / "cut/sweep.json"), read_text(f.dir / "whole/sweep.json"));

  // Another sweep into the same folder is refused, not mixed in.
  std::ofstream(f.sweep) << R"({"scenario": "box.json", "grid": {"/scanner/snr": [25]}})";
  const CommandResult other = f.run("cut");
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.err.find("holds another sweep"), std::string::npos) << other.err;
}

}  // namespace
}  // namespace mrnav::testing
