// `mpirun -np 3 mrnav scan --engine exact` shares the spins among the ranks and sums their signals
// on rank 0: the raw signal equals the single process's within 1e-12 relative (the summation order
// differs, nothing else), and only rank 0 writes.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "mri/raw_data.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::testing {
namespace {
namespace fs = std::filesystem;

std::string mpirun(int ranks) {
  // Under ASan the ranks run without LeakSanitizer: Open MPI's plugins allocate and are unloaded
  // by MPI_Finalize, so their blocks cannot even be attributed to a library (an unknown module)
  // to suppress. mrnav's own code in these commands is leak-checked by the single-process runs.
  std::string cmd = "ASAN_OPTIONS=detect_leaks=0 mpirun --oversubscribe -np " + std::to_string(ranks);
  if (geteuid() == 0) cmd += " --allow-run-as-root";
  return cmd + " ";
}

void expect_same_signal(const fs::path& single, const fs::path& shared) {
  const mri::RawData a = mri::read_raw_csv(single), b = mri::read_raw_csv(shared);
  ASSERT_EQ(a.sample_count(), b.sample_count());
  // Double sums of up to 1e5 terms in another order: a few ulps of the largest sample.
  EXPECT_LT(mri::nrmse(b, a), 1e-12);
  EXPECT_GT(a.sample_count(), 0u);
}

TEST(MpiScan, ThreeRanksGiveTheSingleProcessSignalOfASceneAndOnlyRankZeroWrites) {
  const fs::path dir = scratch_dir();
  const std::string args = "scan --example ferrofluid --sequence gre --engine exact --matrix 24x24 --threads 1 ";
  const CommandResult one = run_command(mrnav_cmd(args + "--out " + quoted(dir / "one") + " --raw-out " + quoted(dir / "one.csv")));
  ASSERT_EQ(one.exit_code, 0) << one.err;
  ASSERT_EQ(system("command -v mpirun > /dev/null"), 0) << "mpirun is missing: ./run setup installs openmpi-bin";
  const CommandResult three =
      run_command(mpirun(3) + mrnav_cmd(args + "--out " + quoted(dir / "three") + " --raw-out " + quoted(dir / "three.csv")));
  ASSERT_EQ(three.exit_code, 0) << three.out << three.err;
  expect_same_signal(dir / "one.csv", dir / "three.csv");
  EXPECT_EQ(std::count(three.out.begin(), three.out.end(), '\n'), 1) << "only rank 0 reports: " << three.out;
  EXPECT_TRUE(fs::exists(dir / "three" / "scan.json"));
  EXPECT_NE(run_command("grep -c '\"mpi_ranks\": 3' " + quoted(dir / "three" / "scan.json")).out, "0\n");

  const CommandResult fast = run_command(mpirun(2) + mrnav_cmd("scan --example ferrofluid --sequence gre --matrix 24x24 --out " +
                                                               quoted(dir / "fast")));
  EXPECT_NE(fast.exit_code, 0);
  EXPECT_NE(fast.err.find("under mpirun give --engine exact"), std::string::npos) << fast.err;
  EXPECT_FALSE(fs::exists(dir / "fast"));
}

TEST(MpiScan, TwoRanksGiveTheSingleProcessSignalOfTheJemrisTimingCase) {
  MRNAV_REQUIRE_SHARED(jemris, "jemris/timing_gre64");
  const fs::path dir = scratch_dir();
  const std::string args = "scan --spins " + quoted(jemris / "phantom.csv") + " --sequence " + quoted(jemris / "sequence.seq") + " --raw-out ";
  ASSERT_EQ(run_command(mrnav_cmd(args + quoted(dir / "one.csv"))).exit_code, 0);
  const CommandResult two = run_command(mpirun(2) + mrnav_cmd(args + quoted(dir / "two.csv")));
  ASSERT_EQ(two.exit_code, 0) << two.out << two.err;
  expect_same_signal(dir / "one.csv", dir / "two.csv");
}

}  // namespace
}  // namespace mrnav::testing
