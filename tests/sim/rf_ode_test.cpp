// Two methods, one answer (PHYSICS.md): the closed-form engine (with its
// tabulated shaped-pulse rotations) against SUNDIALS CVODE on the full Bloch ODE.

#include <gtest/gtest.h>

#include <cmath>

#include "core/constants.hpp"
#include "sim/bloch_engine.hpp"
#include "sim/bloch_ode.hpp"
#include "sim/rf_table.hpp"
#include "tests/sim/test_sequences.hpp"

namespace mrnav::sim {
namespace {

// A Hamming-windowed sinc of time-bandwidth 4 over 2 ms under a slice gradient, then a readout.
mri::Sequence slice_selective_fid(double flip_rad, double phase_rad) {
  mri::RfPulse rf;
  const std::size_t n = 2000;
  const double dur = 2e-3, tbw = 4.0;
  double area = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = (i + 0.5) * 1e-6 - dur / 2;
    const double x = tbw * t / dur;
    const double sinc = x == 0 ? 1.0 : std::sin(kPi * x) / (kPi * x);
    const double w = 0.54 + 0.46 * std::cos(2 * kPi * t / dur);
    rf.magnitude.push_back(std::abs(sinc * w));
    rf.phase_rad.push_back(sinc * w < 0 ? kPi : 0.0);
    rf.t_s.push_back((i + 0.5) * 1e-6);
    area += sinc * w * 1e-6;
  }
  rf.amplitude_Hz = flip_rad / (2 * kPi * area);
  rf.shape_duration_s = dur;
  rf.phase_offset_rad = phase_rad;
  rf.delay_s = 2e-4;
  mri::Block ex;
  ex.rf = rf;
  mri::Gradient gz = testing::trapezoid(0.0, dur, 2e-4);
  gz.amplitude_Hz_per_m = tbw / dur / 5e-3;  // 5 mm slice
  ex.gz = gz;
  ex.duration_s = gz.duration_s();
  mri::Block refocus;
  mri::Gradient back = testing::trapezoid(-0.5 * gz.amplitude_Hz_per_m * (dur + 2e-4), 4e-4, 2e-4);
  refocus.gz = back;
  refocus.duration_s = back.duration_s();
  mri::Sequence seq;
  seq.blocks = {ex, refocus, testing::adc_block(32, 2e-5)};
  return seq;
}

SpinSet slice_spins() {
  SpinSet s;
  // Across the slice and its edges, some off resonance, with short and long T2.
  for (int i = 0; i < 13; ++i) {
    const double z = -4.5e-3 + 0.75e-3 * i;
    s.push_back(0.0, 0.0, z, 1.0, 0.8, i % 2 ? 0.02 : 0.1, i % 2 ? 0.02 : 0.1, (i % 3 - 1) * 1e-7);
  }
  return s;
}

TEST(RfOdeCrossCheck, ShapedPulseTableAgreesWithCvode) {
  const mri::Sequence seq = slice_selective_fid(kPi / 2, 0.3);
  const SequenceProgram prog = compile_program(seq);
  ASSERT_EQ(prog.pulses.size(), 1u);  // the sinc became one tabulated op
  const SpinSet spins = slice_spins();
  EngineOptions one_thread;
  one_thread.threads = 1;
  const mri::RawData engine = simulate(prog, spins, one_thread);
  const mri::RawData ode = simulate_ode(prog, spins);
  // The table interpolates (~1e-4) and splits relaxation around the 2 ms pulse
  // (O((T/T2)^2 / 12) ~ 1e-3 for T2 = 20 ms); CVODE runs at rtol 1e-10.
  EXPECT_LT(mri::nrmse(engine, ode), 2e-3);
}

TEST(RfOdeCrossCheck, TableRotationMatchesExactProduct) {
  const mri::Sequence seq = slice_selective_fid(kPi / 2, 0.0);
  const SequenceProgram prog = compile_program(seq);
  const ShapedPulse& pulse = prog.pulses.at(0);
  const RfTable table(pulse, -5000.0, 5000.0);
  double worst = 0.0;
  for (double df = -4900.0; df < 4900.0; df += 37.3) {
    const Rotation exact = RfTable::exact(pulse, df);
    const double half = kPi * df * pulse.duration_s;
    const Rotation r = compose(z_rotation(-half), compose(table.tilde(df), z_rotation(-half)));
    for (int k = 0; k < 9; ++k) worst = std::max(worst, std::abs(r[k] - exact[k]));
  }
  // Linear interpolation at h = 1/(40 T): second-order error (h d/ddf)^2 / 8 ~ 1e-4.
  EXPECT_LT(worst, 5e-4);
}

TEST(RfOdeCrossCheck, HardPulsesAndPrecessionAgreeWithCvode) {
  mri::Sequence seq;
  for (int i = 0; i < 3; ++i) {
    seq.blocks.push_back(testing::rf_block(testing::hard_pulse(0.5 + i, 0.7 * i, 1e-4)));
    mri::Block b = testing::adc_block(16, 5e-5);
    b.gx = testing::trapezoid(300.0, 6e-4, 1e-4);
    b.duration_s = b.gx->duration_s();
    seq.blocks.push_back(b);
  }
  SpinSet spins;
  for (int i = 0; i < 5; ++i) spins.push_back(-2e-3 + 1e-3 * i, 0, 0, 1.0, 0.3, 0.05, 0.05, 3e-7 * (i - 2));
  const SequenceProgram prog = compile_program(seq);
  // Precession is exact in both; relaxation during a hard pulse is Strang-split into sub-steps
  // composed by squaring to ~1e-9 of M0 per pulse (bloch_engine.cpp); CVODE runs at rtol 1e-10.
  EXPECT_LT(mri::nrmse(simulate(prog, spins), simulate_ode(prog, spins)), 1e-7);
}

}  // namespace
}  // namespace mrnav::sim
