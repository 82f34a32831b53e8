// Issue 25: `kill -9` of `simulate` and `scan` at random moments never leaves a half-written
// folder at the final path: it is absent, or it holds every file of an uninterrupted run of the
// same command. The stagings a killed process leaves (.NAME.partial-PID-N) are removed by the
// next run to the same path (core/staged_output.hpp).

#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <thread>

#include "tests/testing/test_paths.hpp"

extern char** environ;

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::mrnav_cmd;
using testing::quoted;
using testing::run_command;

// Every path under `dir`, relative to it.
std::set<std::string> tree(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.insert(fs::relative(e.path(), dir).string());
  return out;
}

std::size_t stagings_beside(const fs::path& out) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    if (e.path().filename().string().rfind("." + out.filename().string() + ".partial-", 0) == 0) ++n;
  return n;
}

// Runs `sh -c 'exec CMD'` (so the pid is mrnav's) and kills it with SIGKILL after `after_s`;
// returns false when it had already ended.
bool run_and_kill(const std::string& command, double after_s) {
  const std::string line = "exec " + command + " > /dev/null 2>&1";
  const char* argv[] = {"/bin/sh", "-c", line.c_str(), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(after_s);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return true;
}

// One uninterrupted run for the reference, then kills at `kills` random moments within its wall
// time; after each the final path is absent or complete. Then one more run cleans up.
void expect_atomic_under_kill(const fs::path& dir, const std::string& command_without_out, int kills, std::uint32_t seed) {
  const fs::path reference = dir / "reference", out = dir / "out";
  const auto start = std::chrono::steady_clock::now();
  const auto r = run_command(command_without_out + " --out " + quoted(reference));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.err;
  const std::set<std::string> complete = tree(reference);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> moment(0.05 * wall_s, wall_s);
  int killed = 0;
  for (int k = 0; k < kills; ++k) {
    const double t = moment(rng);
    SCOPED_TRACE("killed at " + std::to_string(t) + " s of " + std::to_string(wall_s));
    killed += run_and_kill(command_without_out + " --out " + quoted(out), t) ? 1 : 0;
    if (fs::exists(out)) {
      EXPECT_EQ(tree(out), complete) << "a half-written output at the final path";
    }
  }
  EXPECT_GE(killed, kills / 2) << "most runs should have been killed before they ended";
  const auto last = run_command(command_without_out + " --out " + quoted(out));
  ASSERT_TRUE(last.exit_code == 0 || last.exit_code == 3) << last.err;
  EXPECT_EQ(tree(out), complete);
  EXPECT_EQ(stagings_beside(out), 0u) << "the stagings of the killed runs are removed by the next run";
}

TEST(AtomicOutputs, SimulateKilledAtRandomMomentsLeavesNothingHalfWritten) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "eight navigation runs through the ASan binary take minutes; the Release suite runs this test";
#endif
  const fs::path dir = testing::scratch_dir();
  json s = json::parse(run_command(mrnav_cmd("simulate --print-default-scenario")).out);
  s["navigator"]["max_time_s"] = 3;  // frames, DICOM, pictures and the report are all written
  std::ofstream(dir / "s.json") << s.dump(1);
  expect_atomic_under_kill(dir, mrnav_cmd("simulate " + quoted(dir / "s.json")), 6, 25);
}

TEST(AtomicOutputs, ScanKilledAtRandomMomentsLeavesNothingHalfWritten) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "six scans through the ASan binary take minutes; the Release suite runs this test";
#endif
  expect_atomic_under_kill(testing::scratch_dir(), mrnav_cmd("scan --example ferrofluid --sequence gre --matrix 64x64x8"), 5, 26);
}

}  // namespace
}  // namespace mrnav
