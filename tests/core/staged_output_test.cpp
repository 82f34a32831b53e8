#include "core/staged_output.hpp"

#include <gtest/gtest.h>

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

TEST(StagedPath, FileCommitCreatesParents) {
  const auto dir = testing::scratch_dir();
  StagedPath staged(dir / "a" / "b" / "run.json", StagedPath::Kind::kFile);
  std::ofstream(staged.staging()) << "{}";
  staged.commit();
  EXPECT_TRUE(fs::is_regular_file(dir / "a" / "b" / "run.json"));
}

}  // namespace
}  // namespace mrnav
