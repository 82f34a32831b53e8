// Against JEMRIS 2.9.2 (PHYSICS.md, issue: "Against JEMRIS"): mrnav reads the
// case's own spins and JEMRIS's own Pulseq export and must reproduce the ADC
// signal signal for signal. Sign conventions are in ../shared/data/jemris/README.md.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "mri/pulseq_reader.hpp"
#include "mri/raw_data.hpp"
#include "sim/bloch_engine.hpp"
#include "sim/spin_set.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::sim {
namespace {

struct CaseResult {
  double vs_jemris = 0.0, vs_exact = 0.0, wall_s = 0.0;
};

CaseResult run_case(const std::filesystem::path& dir) {
  const mri::Sequence seq = mri::read_pulseq(dir / "sequence.seq");
  const SpinSet spins = read_spins_csv(dir / "phantom.csv");
  EngineOptions o;
  o.mean_over_spins = true;  // JEMRIS normalisation (README convention 5)
  EngineStats stats;
  const mri::RawData ours = simulate(seq, spins, o, &stats);
  const mri::RawData jemris = mri::read_raw_csv(dir / "signal.csv");
  const mri::RawData exact = mri::read_raw_csv(dir / "signal_exact_check.csv");
  // The time stamps agree with JEMRIS's own (README: identical to < 1e-13 s).
  EXPECT_EQ(ours.readouts.size(), jemris.readouts.size());
  for (std::size_t r = 0; r < std::min(ours.readouts.size(), jemris.readouts.size()); ++r)
    for (std::size_t s = 0; s < ours.readouts[r].time_s.size(); ++s)
      EXPECT_NEAR(ours.readouts[r].time_s[s], jemris.readouts[r].time_s[s], 1e-9) << dir << " " << r << " " << s;
  return {mri::nrmse(ours, jemris), mri::nrmse(ours, exact), stats.wall_s};
}

class JemrisReference : public ::testing::TestWithParam<std::string> {};

TEST_P(JemrisReference, ReproducesTheSignal) {
  MRNAV_REQUIRE_SHARED(dir, "jemris/" + GetParam());
  const CaseResult r = run_case(dir);
  std::printf("%s: NRMSE vs JEMRIS %.2e, vs exact check %.2e, %.3f s\n", GetParam().c_str(), r.vs_jemris, r.vs_exact,
              r.wall_s);
  // The bound: 0.5 % against JEMRIS, whose own distance from the exact solution is
  // 0.7-3.2e-3 (README caveat 2). Against the independent exact solver (same closed forms, same
  // Strang split of relaxation in the RF) we reach 1e-6 (bSSFP 1.5e-5: its 100 dummies of 60 deg
  // accumulate the split error): 5e-5 leaves a margin that still catches any convention slip.
  EXPECT_LT(r.vs_jemris, 5e-3);
  EXPECT_LT(r.vs_exact, 5e-5);
}

INSTANTIATE_TEST_SUITE_P(Cases, JemrisReference,
                         ::testing::Values("gre_disc", "gre_sphere", "se_sphere", "bssfp_offres", "timing_gre64"));

}  // namespace
}  // namespace mrnav::sim
