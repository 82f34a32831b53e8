// Every Pulseq file in ../shared/data/pulseq compiles for the engine and plays on a few spins:
// finite signals, one sample slot per ADC sample, the file's duration.

#include <gtest/gtest.h>

#include <cmath>

#include "mri/pulseq_reader.hpp"
#include "sim/bloch_engine.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::sim {
namespace {

TEST(SharedSequences, EveryFileCompilesAndPlays) {
  MRNAV_REQUIRE_SHARED(dir, "pulseq");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".seq") continue;
    ++files;
    const mri::Sequence seq = mri::read_pulseq(entry.path());
    const SequenceProgram prog = compile_program(seq);
    EXPECT_EQ(prog.samples.size(), seq.sample_count()) << entry.path();
    EXPECT_NEAR(prog.duration_s, seq.duration_s(), 1e-9) << entry.path();
    SpinSet spins;
    for (int i = 0; i < 3; ++i) spins.push_back(0.01 * (i - 1), 0.004, -0.002 * i, 1.0, 1.0, 0.1, 0.05, 1e-7 * i);
    const mri::RawData raw = simulate(prog, spins);
    for (const auto& r : raw.readouts)
      for (const auto& s : r.samples) ASSERT_TRUE(std::isfinite(s.real()) && std::isfinite(s.imag())) << entry.path();
  }
  EXPECT_GE(files, 15);
}

}  // namespace
}  // namespace mrnav::sim
