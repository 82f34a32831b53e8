#pragma once
// Paths the tests need: the shared real data (may be absent) and the built
// mrnav binary, plus a scratch folder per test.

#include <filesystem>
#include <string>

namespace mrnav::testing {

// ../shared/data beside the checkout, or $MRNAV_SHARED_DATA when set.
std::filesystem::path shared_data_dir();
// shared_data_dir()/relative if it exists, else an empty path.
std::filesystem::path shared_data(const std::string& relative);

std::filesystem::path mrnav_binary();
// A shell command line running the built mrnav with `args`, and a path quoted for it.
inline std::string mrnav_cmd(const std::string& args) { return "'" + mrnav_binary().string() + "' " + args; }
inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// A fresh empty folder under the system temp dir, named after the running test.
std::filesystem::path scratch_dir();

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs a shell command line, capturing stdout and stderr.
CommandResult run_command(const std::string& command_line);

}  // namespace mrnav::testing

// Skips the running test with the reason when a shared data file is absent.
#define MRNAV_REQUIRE_SHARED(var, relative)                                            \
  const std::filesystem::path var = ::mrnav::testing::shared_data(relative);          \
  if (var.empty()) GTEST_SKIP() << "shared data " << (relative) << " absent under "   \
                                << ::mrnav::testing::shared_data_dir()
