// The exact engine against the closed forms of PHYSICS.md.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "core/constants.hpp"
#include "core/units.hpp"
#include "sim/bloch_engine.hpp"
#include "tests/sim/test_sequences.hpp"

namespace mrnav::sim {
namespace {

using testing::adc_block;
using testing::delay_block;
using testing::hard_pulse;
using testing::rf_block;

SpinSet one_spin(double df_Hz, double t1_s, double t2_s) {
  SpinSet s;
  s.push_back(0.0, 0.0, 0.0, 1.0, t1_s, t2_s, t2_s, df_Hz / kGammaBarProton_Hz_per_T);
  return s;
}

TEST(BlochClosedForm, FreePrecessionSignAndDecay) {
  // 90 deg at phase 0 takes +z to +y (Mxy = +i); then Mxy ~ exp(-i 2 pi df t) exp(-t/T2).
  mri::Sequence seq;
  seq.blocks = {rf_block(hard_pulse(kPi / 2)), adc_block(200, 1e-4)};
  const double df = 100.0, t2 = 0.05;
  const auto raw = simulate(seq, one_spin(df, 1.0, t2));
  const auto& r = raw.readouts.at(0);
  // The first sample is 50 us after a 10 us pulse: check the direction loosely, then the evolution exactly.
  EXPECT_NEAR(std::arg(r.samples[0]) + 2 * kPi * df * (r.time_s[0] - 5e-6), kPi / 2, 2e-3);
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    const double dt = r.time_s[i] - r.time_s[0];
    const std::complex<double> expected = r.samples[0] * std::polar(std::exp(-dt / t2), -2 * kPi * df * dt);
    // Closed-form steps: only rounding remains (PHYSICS.md: < 1e-9 relative).
    EXPECT_LT(std::abs(r.samples[i] - expected), 1e-9 * std::abs(expected)) << i;
  }
}

TEST(BlochClosedForm, SpoiledGreErnstApproachAndSteadyState) {
  // Ideal spoiling by a T2 far below TR (exp(-TR/T2) = e^-20): the Mz recursion is exact.
  const double t1 = 0.5, t2 = 0.005, tr = 0.1, alpha = units::deg_to_rad(30.0);
  const double pulse = 1e-6, te = 2e-4;
  mri::Sequence seq;
  const int n = 80;
  for (int i = 0; i < n; ++i) {
    seq.blocks.push_back(rf_block(hard_pulse(alpha, 0.0, pulse)));
    seq.blocks.push_back(delay_block(te - 0.5 * pulse - 0.5e-5));
    seq.blocks.push_back(adc_block(1, 1e-5));
    seq.blocks.push_back(delay_block(tr - pulse - (te - 0.5 * pulse - 0.5e-5) - 1e-5));
  }
  const auto raw = simulate(seq, one_spin(0.0, t1, t2));
  const double e1 = std::exp(-tr / t1);
  double mz = 1.0;
  for (int i = 0; i < n; ++i) {
    // TE from the pulse centre. The formulas assume an instantaneous pulse; T2 decay during the
    // real 1 us one costs ~ R2 tau (1 - cos a) / 2 / (1 - cos a E1) ~ 7e-5 of the signal, hence 1e-4.
    const double expected = mz * std::sin(alpha) * std::exp(-te / t2);
    EXPECT_NEAR(std::abs(raw.readouts[i].samples[0]) / expected, 1.0, 1e-4) << "TR " << i;
    mz = mz * std::cos(alpha) * e1 + (1.0 - e1);
  }
  const double ernst = std::sin(alpha) * (1 - e1) / (1 - std::cos(alpha) * e1) * std::exp(-te / t2);
  EXPECT_NEAR(std::abs(raw.readouts.back().samples[0]) / ernst, 1.0, 1e-4);
}

TEST(BlochClosedForm, SpinEchoRefocusesStaticOffsetsAndMatchesSteadyState) {
  const double t1 = 0.5, t2 = 0.1, te = 0.02, tr = 2.0, pulse = 1e-5;
  SpinSet spins;
  const int n_spins = 101;  // static offsets spread over +-200 Hz
  for (int j = 0; j < n_spins; ++j)
    spins.push_back(0, 0, 0, 1.0, t1, t2, t2, (-200.0 + 4.0 * j) / kGammaBarProton_Hz_per_T);
  mri::Sequence seq;
  const int n = 4;
  for (int i = 0; i < n; ++i) {
    seq.blocks.push_back(rf_block(hard_pulse(kPi / 2, 0.0, pulse)));
    seq.blocks.push_back(delay_block(te / 2 - pulse));
    seq.blocks.push_back(rf_block(hard_pulse(kPi, kPi / 2, pulse)));
    seq.blocks.push_back(delay_block(te / 2 - 0.5 * pulse - 0.5e-5));
    seq.blocks.push_back(adc_block(1, 1e-5));                 // at TE
    seq.blocks.push_back(delay_block(5e-3 - 1e-5));
    seq.blocks.push_back(adc_block(1, 1e-5));                 // 5 ms after TE: dephased
    seq.blocks.push_back(delay_block(tr - te - 5e-3 - 0.5e-5 - 0.5 * pulse - 1e-5));
  }
  EngineOptions o;
  o.mean_over_spins = true;
  const auto raw = simulate(seq, spins, o);
  const double steady = (1 - 2 * std::exp(-(tr - te / 2) / t1) + std::exp(-tr / t1)) * std::exp(-te / t2);
  // Steady state from the second TR on (Mz = 0 after every ideal 90 makes the first TR the same
  // except that it starts from M0). 1e-3 covers the hard pulses' off-resonance error (df/B1 < 0.01).
  EXPECT_NEAR(std::abs(raw.readouts[0].samples[0]), std::exp(-te / t2), 1e-3);
  for (int i = 1; i < n; ++i) EXPECT_NEAR(std::abs(raw.readouts[2 * i].samples[0]), steady, 1e-3) << i;
  // 400 Hz spread x 5 ms = 2 cycles: the echo is gone again (a sinc zero).
  EXPECT_LT(std::abs(raw.readouts[1].samples[0]), 0.02);
}

TEST(BlochClosedForm, BssfpOffResonanceProfile) {
  const double t1 = 0.8, t2 = 0.08, tr = 0.005, alpha = units::deg_to_rad(60.0), pulse = 1e-6;
  const double e1 = std::exp(-tr / t1), e2 = std::exp(-tr / t2);
  const double c = e2 * (e1 - 1) * (1 + std::cos(alpha));
  const double d = (1 - e1 * std::cos(alpha)) - (e1 - std::cos(alpha)) * e2 * e2;
  for (double df : {0.0, 17.0, 50.0, 100.0, 150.0, 199.0}) {
    mri::Sequence seq;
    const int n = 1500;  // 7.5 s: 30 times the transient's time constant for these values
    for (int i = 0; i < n; ++i) {
      const double phase = (i % 2) ? kPi : 0.0;
      seq.blocks.push_back(rf_block(hard_pulse(alpha, phase, pulse)));
      seq.blocks.push_back(delay_block(tr / 2 - pulse - 0.5e-6));
      mri::Block adc = adc_block(1, 1e-6, phase);
      seq.blocks.push_back(adc);
      seq.blocks.push_back(delay_block(tr / 2 - 0.5e-6));
    }
    const auto raw = simulate(seq, one_spin(df, t1, t2));
    // theta: the precession over TR plus the pi of the phase cycling (on resonance is theta = pi).
    const double theta = 2 * kPi * df * tr + kPi;
    const std::complex<double> m =
        (1 - e1) * std::sin(alpha) * (1.0 - e2 * std::polar(1.0, theta)) / (c * std::cos(theta) + d);
    const double expected = std::abs(m) * std::exp(-(tr / 2 - 0.5 * pulse) / t2);
    // A 1 us pulse instead of an instantaneous one: relative error ~ pulse / TR = 2e-4.
    EXPECT_NEAR(std::abs(raw.readouts.back().samples[0]) / expected, 1.0, 1e-3) << "df " << df;
    if (df == 0.0) {
      const double on = std::sin(alpha) * (1 - e1) / (1 - (e1 - e2) * std::cos(alpha) - e1 * e2);
      EXPECT_NEAR(std::abs(m), on, 1e-12);
    }
  }
}

TEST(BlochClosedForm, LinearFieldInVoxelGivesSincDephasing) {
  // Spins across D = 3 mm with dB = g x: S/S0 = sin(pi u)/(pi u), u = gamma_bar g D t.
  const double d = 3e-3, g = 2e-6;  // T/m: gamma_bar g D = 255 Hz
  SpinSet spins;
  const int n = 2000;
  for (int j = 0; j < n; ++j) {
    const double x = -0.5 * d + (j + 0.5) * d / n;
    spins.push_back(x, 0, 0, 1.0, 1e3, 1e3, 1e3, g * x);
  }
  mri::Sequence seq;
  seq.blocks = {rf_block(hard_pulse(kPi / 2, 0.0, 1e-6)), adc_block(100, 1e-4)};
  EngineOptions o;
  o.mean_over_spins = true;
  const auto raw = simulate(seq, spins, o);
  for (std::size_t i = 0; i < raw.readouts[0].samples.size(); ++i) {
    const double t = raw.readouts[0].time_s[i] - 0.5e-6;
    const double u = kGammaBarProton_Hz_per_T * g * d * t;
    const double expected = u == 0 ? 1.0 : std::sin(kPi * u) / (kPi * u);
    // Midpoint sum of 2000 spins vs the integral: error ~ (pi u / n)^2 / 24 < 1e-6.
    EXPECT_NEAR(std::abs(raw.readouts[0].samples[i]), std::abs(expected), 1e-5) << t;
  }
}

// The sum over spins is split over threads in a fixed way: the same inputs and thread count give
// the same bits (a run-to-run reordering of the additions moved the 16th digit before).
TEST(BlochEngine, SameBitsOnEveryRunForAThreadCount) {
  SpinSet spins;
  for (int j = 0; j < 4000; ++j) spins.push_back(1e-6 * j, 0, 0, 1.0, 1.0, 0.1, 0.05, 1e-7 * std::sin(0.37 * j));
  mri::Sequence seq;
  seq.blocks = {rf_block(hard_pulse(kPi / 2, 0.0, 1e-6)), adc_block(64, 1e-4)};
  for (unsigned threads : {2u, 3u}) {
    EngineOptions o;
    o.threads = threads;
    const auto first = simulate(seq, spins, o);
    for (int run = 0; run < 5; ++run) {
      const auto again = simulate(seq, spins, o);
      ASSERT_EQ(again.readouts[0].samples.size(), first.readouts[0].samples.size());
      for (std::size_t i = 0; i < first.readouts[0].samples.size(); ++i)
        ASSERT_EQ(again.readouts[0].samples[i], first.readouts[0].samples[i]) << threads << " threads, run " << run << ", sample " << i;
    }
  }
}

}  // namespace
}  // namespace mrnav::sim
