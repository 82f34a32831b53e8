#include "core/staged_output.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>

#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;

TEST(StagedPath, NothingAppearsWithoutCommit) {
  const auto dir = testing::scratch_dir();
  {
    StagedPath staged(dir / "series", StagedPath::Kind::kDirectory);
    std::ofstream(staged.staging() / "slice_0001.dcm") << "x";
    // an error here: no commit
  }
  EXPECT_FALSE(fs::exists(dir / "series"));
  EXPECT_TRUE(fs::is_empty(dir)) << "staging folder left behind";
}

TEST(StagedPath, CommitReplacesAnOldOutput) {
  const auto dir = testing::scratch_dir();
  fs::create_directories(dir / "series");
  std::ofstream(dir / "series" / "old.dcm") << "old";
  {
    StagedPath staged(dir / "series", StagedPath::Kind::kDirectory);
    std::ofstream(staged.staging() / "new.dcm") << "new";
    staged.commit();
  }
  EXPECT_TRUE(fs::exists(dir / "series" / "new.dcm"));
  EXPECT_FALSE(fs::exists(dir / "series" / "old.dcm"));
}

// kill -9 of `simulate` left .NAME.partial-PID folders behind (17 in 40 kills): the next run
// removes those whose process is gone, and no other.
TEST(StagedPath, StaleStagingOfDeadProcessesIsRemoved) {
  const auto dir = testing::scratch_dir();
  // A pid above Linux's largest (pid_max is at most 2^22) belongs to no process.
  const fs::path dead = dir / ".run.partial-999999999-0";
  const fs::path alive = dir / (".run.partial-" + std::to_string(::getpid()) + "-99");
  const fs::path other = dir / ".other.partial-999999999-0";
  for (const fs::path& p : {dead, alive, other}) fs::create_directories(p / "frames");
  {
    StagedPath staged(dir / "run", StagedPath::Kind::kDirectory);
    staged.commit();
  }
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive)) << "a live process' staging is its own";
  EXPECT_TRUE(fs::exists(other)) << "only the staging of this output";
  EXPECT_TRUE(fs::exists(dir / "run"));
}

TEST(StagedPath, FileCommitCreatesParents) {
  const auto dir = testing::scratch_dir();
  StagedPath staged(dir / "a" / "b" / "run.json", StagedPath::Kind::kFile);
  std::ofstream(staged.staging()) << "{}";
  staged.commit();
  EXPECT_TRUE(fs::is_regular_file(dir / "a" / "b" / "run.json"));
}

}  // namespace
}  // namespace mrnav
