#include "runs/process_pool.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

namespace mrnav::runs {
namespace {
namespace fs = std::filesystem;

// Jobs write a file each (the pool's workers are processes: memory is not shared).
struct Scratch {
  fs::path dir = fs::temp_directory_path() / ("mrnav_pool_" + std::to_string(getpid()));
  Scratch() { fs::create_directories(dir); }
  ~Scratch() { fs::remove_all(dir); }
  std::set<std::size_t> written() const {
    std::set<std::size_t> s;
    for (const auto& e : fs::directory_iterator(dir)) s.insert(std::stoul(e.path().filename().string()));
    return s;
  }
};

TEST(ProcessPool, EveryJobRunsOnceOnSeveralWorkers) {
  Scratch scratch;
  const std::vector<std::size_t> jobs = {3, 5, 8, 13, 21, 34, 55};
  std::size_t last_done = 0;
  const PoolReport r = run_process_pool(
      jobs, 3, [&](std::size_t j) { std::ofstream(scratch.dir / std::to_string(j)) << getpid(); },
      [&](std::size_t done, std::size_t total) {
        EXPECT_EQ(total, jobs.size());
        EXPECT_GE(done, last_done);
        last_done = done;
      });
  EXPECT_EQ(r.done, jobs.size());
  EXPECT_TRUE(r.lost.empty());
  EXPECT_EQ(last_done, jobs.size());
  EXPECT_EQ(scratch.written(), std::set<std::size_t>(jobs.begin(), jobs.end()));
}

TEST(ProcessPool, AWorkerThatDiesLosesItsJobAndTheOthersGoOn) {
  Scratch scratch;
  const std::vector<std::size_t> jobs = {0, 1, 2, 3, 4, 5};
  const PoolReport r = run_process_pool(
      jobs, 2,
      [&](std::size_t j) {
        if (j == 2) raise(SIGKILL);
        std::ofstream(scratch.dir / std::to_string(j)) << j;
      },
      [](std::size_t, std::size_t) {});
  ASSERT_EQ(r.lost.size(), 1u);
  EXPECT_NE(r.lost[0].find("ended by signal 9 during job 2"), std::string::npos) << r.lost[0];
  EXPECT_EQ(scratch.written(), (std::set<std::size_t>{0, 1, 3, 4, 5}));
}

TEST(ProcessPool, OneWorkerRunsInThisProcessInOrder) {
  std::vector<std::size_t> order;
  const PoolReport r = run_process_pool({4, 2, 9}, 1, [&](std::size_t j) { order.push_back(j); }, [](std::size_t, std::size_t) {});
  EXPECT_EQ(order, (std::vector<std::size_t>{4, 2, 9}));
  EXPECT_EQ(r.done, 3u);
}

}  // namespace
}  // namespace mrnav::runs
