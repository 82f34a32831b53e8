// The per-spin signal models of the fast model's SSFSE and bSSFP (sim/echo_train.hpp,
// sim/balanced_ssfp.hpp) against closed forms (PHYSICS.md) and against brute-force isochromat
// simulations written here with nothing but rotations.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "core/constants.hpp"
#include "sim/balanced_ssfp.hpp"
#include "sim/echo_train.hpp"
#include "sim/rotation.hpp"

namespace mrnav::sim {
namespace {

Rotation ideal(double flip, double phase) { return bloch_rotation(std::polar(flip / (2 * kPi), phase), 0.0, 1.0); }

struct Spin {
  double mx = 0, my = 0, mz = 1;
};

// Free precession by f over t plus an extra turn `dephase_rad` (a gradient moment at this isochromat's
// place), with relaxation.
void evolve(Spin& s, double t, double t1, double t2, double f, double dephase_rad) {
  apply(z_rotation(-2 * kPi * f * t + dephase_rad), s.mx, s.my, s.mz);
  const double e1 = std::exp(-t / t1), e2 = std::exp(-t / t2);
  s.mx *= e2;
  s.my *= e2;
  s.mz = s.mz * e1 + 1 - e1;
}

// The CPMG train on M isochromats spread uniformly over one cycle of the crusher's dephasing: the voxel
// average the phase graph computes in closed form (exact once M exceeds twice the highest order).
std::vector<std::complex<double>> isochromat_echoes(const EchoTrain& t, double t1, double t2, double f) {
  const int m = 8 * static_cast<int>(t.echoes) + 16;
  std::vector<std::complex<double>> echoes(t.echoes, 0.0);
  for (int q = 0; q < m; ++q) {
    const double unit = 2 * kPi * q / m;
    Spin s;
    const double half = t.echo_spacing_s / 2;
    apply(t.excitation, s.mx, s.my, s.mz);
    evolve(s, half - 0.5 * (t.excitation_duration_s + t.refocusing_duration_s), t1, t2, f, unit);
    for (std::size_t n = 0; n < t.echoes; ++n) {
      apply(t.refocusing, s.mx, s.my, s.mz);
      evolve(s, half - 0.5 * t.refocusing_duration_s, t1, t2, f, unit);
      echoes[n] += std::complex<double>(s.mx, s.my) / double(m);
      evolve(s, half - 0.5 * t.refocusing_duration_s, t1, t2, f, unit);
    }
  }
  return echoes;
}

TEST(EchoTrain, IdealCpmgDecaysWithT2AtEveryEchoAndAnyOffResonance) {
  EchoTrain t;
  t.excitation = ideal(kPi / 2, 0.0);
  t.refocusing = ideal(kPi, kPi / 2);
  t.echo_spacing_s = 0.006;
  t.echoes = 24;
  for (double f : {0.0, 37.0, 900.0}) {
    const std::vector<std::complex<double>> e = cpmg_echoes(t, 1.0, 0.08, f);
    for (std::size_t n = 0; n < t.echoes; ++n) {
      const double expected = std::exp(-(static_cast<double>(n) + 1) * t.echo_spacing_s / 0.08);  // PHYSICS.md spin echo, refocused
      EXPECT_NEAR(e[n].real(), 0.0, 1e-12) << f << " Hz, echo " << n;
      EXPECT_NEAR(e[n].imag(), expected, 1e-12) << f << " Hz, echo " << n;  // +z -> +y: Mxy = +i
    }
  }
}

TEST(EchoTrain, EveryPathwayMatchesTheIsochromatAverage) {
  // Refocusing below 180 deg (stimulated echoes), off resonance, and hard pulses whose own rotation is
  // tilted and includes the precession over them: the phase graph against the explicit voxel average.
  struct Case {
    Rotation ex, re;
    double ex_s, re_s, f;
  };
  const std::complex<double> b1_90(2500.0, 0.0), b1_180(0.0, 5000.0);  // 100 us hard pulses
  const std::vector<Case> cases = {
      {ideal(kPi / 2, 0.0), ideal(2 * kPi / 3, kPi / 2), 0.0, 0.0, 0.0},
      {ideal(kPi / 2, 0.0), ideal(2 * kPi / 3, kPi / 2), 0.0, 0.0, 60.0},
      {ideal(kPi / 2, 0.0), ideal(kPi, 0.0), 0.0, 0.0, 25.0},  // CP, not CPMG: the echoes alternate
      {bloch_rotation(b1_90, 1800.0, 1e-4), bloch_rotation(b1_180, 1800.0, 1e-4), 1e-4, 1e-4, 1800.0},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    EchoTrain t;
    t.excitation = cases[c].ex;
    t.refocusing = cases[c].re;
    t.excitation_duration_s = cases[c].ex_s;
    t.refocusing_duration_s = cases[c].re_s;
    t.echo_spacing_s = 0.005;
    t.echoes = 16;
    const std::vector<std::complex<double>> graph = cpmg_echoes(t, 0.9, 0.07, cases[c].f);
    const std::vector<std::complex<double>> brute = isochromat_echoes(t, 0.9, 0.07, cases[c].f);
    for (std::size_t n = 0; n < t.echoes; ++n) EXPECT_LT(std::abs(graph[n] - brute[n]), 1e-10) << "case " << c << ", echo " << n;
  }
}

TEST(EchoTrain, CpmgHoldsTheEchoesThatReducedRefocusingWouldLose) {
  // 120 deg CPMG: after the first echoes the train settles near its pseudo-steady state, far above
  // sin^2(60 deg)^n (the echo pathway alone), as stimulated echoes add in phase.
  EchoTrain t;
  t.excitation = ideal(kPi / 2, 0.0);
  t.refocusing = ideal(2 * kPi / 3, kPi / 2);
  t.echo_spacing_s = 0.005;
  t.echoes = 20;
  const std::vector<std::complex<double>> e = cpmg_echoes(t, 1e6, 1e6, 0.0);  // no relaxation
  EXPECT_GT(std::abs(e[19]), 0.6);
  EXPECT_LT(std::abs(e[19]), 1.0);
  EXPECT_LT(std::pow(std::sin(kPi / 3), 2 * 20), 0.01);
}

double closed_form_bssfp(double flip, double tr, double te, double t1, double t2, double theta) {
  // PHYSICS.md "bSSFP off resonance": M(theta) = M0 (1-E1) sin a (1 - E2 e^{i theta}) / (C cos theta + D)
  // right after the pulse; times exp(-TE/T2) at the echo.
  const double e1 = std::exp(-tr / t1), e2 = std::exp(-tr / t2), ca = std::cos(flip);
  const double c = e2 * (e1 - 1) * (1 + ca), d = (1 - e1 * ca) - (e1 - ca) * e2 * e2;
  return (1 - e1) * std::sin(flip) * std::abs(1.0 - e2 * std::polar(1.0, theta)) / (c * std::cos(theta) + d) * std::exp(-te / t2);
}

TEST(BalancedSsfp, MatchesTheClosedFormOnAndOffResonance) {
  BalancedSsfp b;
  b.pulse = ideal(50 * kPi / 180, 0.0);
  b.tr_s = 0.005;
  b.te_s = 0.0025;
  const double t1 = 0.8, t2 = 0.09;
  const double e1 = std::exp(-b.tr_s / t1), e2 = std::exp(-b.tr_s / t2), a = 50 * kPi / 180;
  const double on = std::sin(a) * (1 - e1) / (1 - (e1 - e2) * std::cos(a) - e1 * e2) * std::exp(-b.te_s / t2);
  EXPECT_NEAR(std::abs(balanced_ssfp_echo(b, t1, t2, 0.0)), on, 1e-12);
  for (double f : {0.0, 13.0, 50.0, 99.0, 100.0, 150.0, -71.0}) {
    // 0/pi cycling puts the pass band on resonance: the closed form's theta is 2 pi f TR + pi.
    const double expected = closed_form_bssfp(a, b.tr_s, b.te_s, t1, t2, 2 * kPi * f * b.tr_s + kPi);
    EXPECT_NEAR(std::abs(balanced_ssfp_echo(b, t1, t2, f)), expected, 1e-12) << f << " Hz";
  }
  // Near the band (f = 1/(2 TR) = 100 Hz) the signal is a small fraction of the pass band's.
  EXPECT_LT(std::abs(balanced_ssfp_echo(b, t1, t2, 100.0)), 0.2 * on);
  // Without the cycling the band moves to resonance.
  b.alternating = false;
  EXPECT_NEAR(std::abs(balanced_ssfp_echo(b, t1, t2, 100.0)), on, 1e-12);
}

TEST(BalancedSsfp, IsWhereThePhaseCycledSequenceSettles) {
  // A hard 200 us pulse played TR after TR at RF phase 0, pi, 0, ... from equilibrium, each echo
  // demodulated with its pulse's phase (what the builders' ADC does): 3000 TRs reach the fixed point.
  const double tr = 0.004, te = 0.002, t1 = 0.5, t2 = 0.1, d = 2e-4, flip = 40 * kPi / 180;
  for (double f : {0.0, 40.0, 160.0, 2000.0}) {
    Spin s;
    std::complex<double> last;
    for (int n = 0; n < 3000; ++n) {
      const double phase = n % 2 ? kPi : 0.0;
      apply(bloch_rotation(std::polar(flip / (2 * kPi * d), phase), f, d), s.mx, s.my, s.mz);
      Spin echo = s;
      evolve(echo, te - d / 2, t1, t2, f, 0.0);
      last = std::complex<double>(echo.mx, echo.my) * std::polar(1.0, -phase);
      evolve(s, tr - d, t1, t2, f, 0.0);
    }
    BalancedSsfp b;
    b.pulse = bloch_rotation(std::polar(flip / (2 * kPi * d), 0.0), f, d);
    b.pulse_duration_s = d;
    b.tr_s = tr;
    b.te_s = te;
    EXPECT_LT(std::abs(balanced_ssfp_echo(b, t1, t2, f) - last), 1e-9) << f << " Hz";
  }
}

}  // namespace
}  // namespace mrnav::sim
