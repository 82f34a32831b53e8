#include "tests/testing/test_paths.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace mrnav::testing {
namespace fs = std::filesystem;

fs::path shared_data_dir() {
  if (const char* env = std::getenv("MRNAV_SHARED_DATA")) return env;
  return MRNAV_SHARED_DATA_DIR;
}

fs::path shared_data(const std::string& relative) {
  const fs::path p = shared_data_dir() / relative;
  return fs::exists(p) ? p : fs::path();
}

fs::path mrnav_binary() { return MRNAV_BINARY_PATH; }

fs::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "mrnav";
  for (char& c : name) if (c == '/') c = '_';
  const fs::path dir = fs::temp_directory_path() / ("mrnav-test-" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

CommandResult run_command(const std::string& command_line) {
  const fs::path dir = fs::temp_directory_path() / ("mrnav-cmd-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / "stdout", err = dir / "stderr";
  const std::string full = "(" + command_line + ") >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
  const int status = std::system(full.c_str());
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  };
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace mrnav::testing
