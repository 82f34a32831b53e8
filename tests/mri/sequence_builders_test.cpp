// Sequence builders, measured from the blocks they build: TE (excitation RF centre to the k = 0
// sample) and TR, the Cartesian k-space grid at every ADC sample (gamma_bar * integral of G since
// the excitation, negated at each refocusing pulse), balanced moments of bSSFP, RF spoiling phases,
// limit refusals naming the parameter, and write -> read round trips.

#include "mri/sequence_builders.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <functional>
#include <algorithm>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "mri/pulseq_reader.hpp"
#include "mri/pulseq_writer.hpp"
#include "tests/mri/sequence_compare.hpp"

namespace mrnav::mri {
namespace {

// Integral of a gradient from its block's start to t (piecewise linear through the breakpoints).
double area_until(const Gradient& g, double t) {
  const std::vector<Gradient::Point> p = g.breakpoints();
  double a = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double t0 = p[i - 1].t_s, t1 = p[i].t_s;
    if (t <= t0) break;
    const double te = std::min(t, t1);
    if (t1 <= t0) continue;
    const double v0 = p[i - 1].value_Hz_per_m, v1 = p[i].value_Hz_per_m;
    const double ve = v0 + (v1 - v0) * (te - t0) / (t1 - t0);
    a += 0.5 * (v0 + ve) * (te - t0);
  }
  return a;
}

struct Sample {
  double time_s;          // absolute
  double since_excitation_s;
  Eigen::Vector3d k;      // physical, 1/m
  std::size_t index, num_samples;
  int lin = -1, par = -1;
  double adc_phase_rad;
};

struct Trace {
  std::vector<Sample> samples;
  std::vector<double> excitations_s;  // absolute RF centre times
  std::vector<double> refocusings_s;
  std::vector<double> excitation_phase_rad;
  std::vector<double> excitation_amplitude_Hz;
};

Trace trace(const Sequence& s) {
  Trace tr;
  Eigen::Vector3d k = Eigen::Vector3d::Zero();
  double t_exc = 0.0, start = 0.0;
  for (const Block& b : s.blocks) {
    auto area = [&](double t) {
      Eigen::Vector3d a = Eigen::Vector3d::Zero();
      for (int ax = 0; ax < 3; ++ax)
        if (b.gradient(ax)) a[ax] = area_until(*b.gradient(ax), t);
      return a;
    };
    // k(t) inside the block: before the RF centre k0 + area(t); after it, reset or negated.
    double t_rf = -1.0;
    Eigen::Vector3d k_after_rf = Eigen::Vector3d::Zero();
    if (b.rf) {
      t_rf = b.rf->delay_s + b.rf->center_s;
      const Eigen::Vector3d at = k + area(t_rf);
      if (b.rf->use == 'e') {
        k_after_rf = Eigen::Vector3d::Zero();
        t_exc = start + t_rf;
        tr.excitations_s.push_back(t_exc);
        tr.excitation_phase_rad.push_back(b.rf->phase_offset_rad);
        tr.excitation_amplitude_Hz.push_back(b.rf->amplitude_Hz);
      } else {
        k_after_rf = -at;
        tr.refocusings_s.push_back(start + t_rf);
      }
    }
    auto k_at = [&](double t) -> Eigen::Vector3d {
      if (t_rf < 0.0 || t < t_rf) return k + area(t);
      return k_after_rf + area(t) - area(t_rf);
    };
    if (b.adc) {
      int lin = -1, par = -1;
      for (const Label& l : b.labels) {
        if (l.name == "LIN") lin = l.value;
        if (l.name == "PAR") par = l.value;
      }
      for (std::size_t i = 0; i < b.adc->num_samples; ++i) {
        const double t = b.adc->sample_time_s(i);
        tr.samples.push_back({start + t, start + t - t_exc, k_at(t), i, b.adc->num_samples, lin, par, b.adc->phase_offset_rad});
      }
    }
    k = k_at(b.duration_s);
    start += b.duration_s;
  }
  return tr;
}

SequenceParams base_params(Plane plane = Plane::kAxial) {
  SequenceParams p;
  p.encoding.plane = plane;
  p.encoding.matrix = {64, 48, 1};
  p.encoding.fov_m = {0.200, 0.150, 0.005};
  p.encoding.slice_thickness_m = 0.005;
  p.bandwidth_Hz_per_px = 250.0;
  return p;
}

// k-space grid: kx = (i - N/2)/FOVread, ky = (LIN - Ny/2)/FOVphase, kz = (PAR - Nz/2)/FOVslab (0 in 2D),
// each (LIN, PAR) once. The builders' moments are exact sums of trapezoids: 1e-6 of a k step covers
// double rounding of areas of order 1e3 /m.
void expect_cartesian_grid(const BuiltSequence& b) {
  const Encoding& e = b.encoding;
  const PlaneAxes axes = plane_axes(e.plane);
  const Trace t = trace(b.sequence);
  const std::size_t nz = e.matrix[2];
  ASSERT_EQ(t.samples.size(), e.matrix[0] * e.matrix[1] * nz);
  const double dk[3] = {1 / e.fov_m[0], 1 / e.fov_m[1], 1 / e.fov_m[2]};
  std::set<std::pair<int, int>> lines;
  for (const Sample& s : t.samples) {
    const double kr = s.k.dot(axes.read), kp = s.k.dot(axes.phase), ks = s.k.dot(axes.slice);
    const double ex = (static_cast<double>(s.index) - static_cast<double>(e.matrix[0] / 2)) * dk[0];
    ASSERT_GE(s.lin, 0);
    const double ey = (s.lin - static_cast<double>(e.matrix[1] / 2)) * dk[1];
    const double ez = nz > 1 ? (s.par - static_cast<double>(nz / 2)) * dk[2] : 0.0;
    ASSERT_NEAR(kr, ex, 1e-6 * dk[0]) << "sample " << s.index << " line " << s.lin;
    ASSERT_NEAR(kp, ey, 1e-6 * dk[1]) << "line " << s.lin;
    ASSERT_NEAR(ks, ez, 1e-6 * dk[2]) << "partition " << s.par;
    if (nz > 1) {
      ASSERT_GE(s.par, 0);
    }
    if (s.index == 0) {
      EXPECT_TRUE(lines.insert({s.lin, s.par}).second) << "line " << s.lin << " twice";
    }
  }
  EXPECT_EQ(lines.size(), e.matrix[1] * nz);
}

// TE: the k = 0 sample (centre of the central line and partition) lies te_s after its
// excitation's RF centre; so does the centre sample of every other line (same timing per TR).
void expect_te(const BuiltSequence& b) {
  const Trace t = trace(b.sequence);
  const Encoding& e = b.encoding;
  std::size_t found = 0;
  for (const Sample& s : t.samples) {
    if (s.index != e.matrix[0] / 2) continue;
    if (b.echo_spacing_s == 0.0) {
      EXPECT_NEAR(s.since_excitation_s, b.te_s, 1e-9);  // times are raster multiples
    }
    if (s.lin == static_cast<int>(e.matrix[1] / 2) && (e.matrix[2] == 1 || s.par == static_cast<int>(e.matrix[2] / 2))) {
      EXPECT_NEAR(s.since_excitation_s, b.te_s, 1e-9);
      EXPECT_NEAR(s.k.norm(), 0.0, 1e-6 / e.fov_m[0]);
      ++found;
    }
  }
  EXPECT_EQ(found, 1u);
}

// `first`: the excitation TR counting starts at (bSSFP: 1, after the alpha/2 preparation).
void expect_tr(const BuiltSequence& b, std::size_t first = 0) {
  const Trace t = trace(b.sequence);
  ASSERT_GE(t.excitations_s.size(), first + 2);
  for (std::size_t i = first + 1; i < t.excitations_s.size(); ++i)
    EXPECT_NEAR(t.excitations_s[i] - t.excitations_s[i - 1], b.tr_s, 1e-9) << "TR " << i;
}

void expect_round_trip(const BuiltSequence& b) {
  const std::string text = write_pulseq_text(b.sequence);
  PulseqReadReport report;
  const Sequence back = read_pulseq_text(text, "built.seq", &report);
  EXPECT_TRUE(report.signature_matches);
  EXPECT_TRUE(report.warnings.empty());
  expect_same_sequence(b.sequence, back, true);
}

TEST(GreBuilder, TimingGridSpoilingAndRoundTripInEveryPlane) {
  for (Plane plane : {Plane::kAxial, Plane::kCoronal, Plane::kSagittal}) {
    SCOPED_TRACE(plane_name(plane));
    SequenceParams p = base_params(plane);
    p.te_s = 5e-3;
    p.tr_s = 12e-3;
    p.flip_rad = 20.0 * kPi / 180.0;
    const BuiltSequence b = build_gre(p);
    EXPECT_DOUBLE_EQ(b.te_s, 5e-3);
    EXPECT_DOUBLE_EQ(b.tr_s, 12e-3);
    EXPECT_NEAR(b.bandwidth_Hz_per_px, 250.0, 1.0);  // dwell on a 0.2 us grid
    expect_te(b);
    expect_tr(b);
    expect_cartesian_grid(b);
    expect_round_trip(b);
    // RF spoiling: phase_n = 117 deg * n (n + 1) / 2, the ADC following the RF.
    const Trace t = trace(b.sequence);
    for (std::size_t n = 0; n < t.excitation_phase_rad.size(); ++n) {
      const double expected = std::fmod(117.0 * static_cast<double>(n * (n + 1) / 2), 360.0) * kPi / 180.0;
      EXPECT_NEAR(std::remainder(t.excitation_phase_rad[n] - expected, 2 * kPi), 0.0, 1e-9) << n;
    }
    for (const Sample& s : t.samples) {
      const std::size_t line = static_cast<std::size_t>(s.lin);
      EXPECT_DOUBLE_EQ(s.adc_phase_rad, t.excitation_phase_rad[line]);
    }
    // Flip angle: 2 pi * integral of B1 = 20 deg.
    const RfPulse& rf = *b.sequence.blocks[0].rf;
    double integral = 0.0;
    for (std::size_t i = 0; i < rf.magnitude.size(); ++i)
      integral += rf.amplitude_Hz * rf.magnitude[i] * std::cos(rf.phase_rad[i]) * rf.raster_s;
    EXPECT_NEAR(2 * kPi * integral, p.flip_rad, 1e-9);
  }
}

TEST(GreBuilder, ThreeDimensionalWithPartitionLabels) {
  SequenceParams p = base_params(Plane::kCoronal);
  p.encoding.matrix = {32, 24, 8};
  p.encoding.fov_m = {0.16, 0.12, 0.04};
  p.dummy_scans = 3;
  const BuiltSequence b = build_gre(p);
  EXPECT_EQ(b.sequence.adc_count(), 24u * 8u);
  expect_te(b);
  expect_tr(b);
  expect_cartesian_grid(b);
  expect_round_trip(b);
  EXPECT_EQ(trace(b.sequence).excitations_s.size(), 24u * 8u + 3u);
}

// Issue 28: a 3D GRE plays one excitation in every TR, and a copy of its samples per block held
// about 100 KB per TR. The blocks now share one array; a write to one pulse copies its own.
TEST(GreBuilder, EveryTrSharesThePulsesSamplesAndAWriteCopiesOnlyItsOwn) {
  SequenceParams p = base_params(Plane::kCoronal);
  p.encoding.matrix = {32, 24, 8};
  p.encoding.fov_m = {0.16, 0.12, 0.04};
  BuiltSequence b = build_gre(p);
  std::vector<RfPulse*> pulses;
  for (Block& block : b.sequence.blocks)
    if (block.rf) pulses.push_back(&*block.rf);
  ASSERT_GT(pulses.size(), 100u);
  ASSERT_GT(pulses.front()->magnitude.size(), 100u);
  for (const RfPulse* rf : pulses) {
    EXPECT_TRUE(rf->magnitude.shares_with(pulses.front()->magnitude));
    EXPECT_TRUE(rf->t_s.shares_with(pulses.front()->t_s));
  }
  const std::vector<double> before = pulses[1]->magnitude;
  pulses[0]->magnitude.set(0, 0.5);
  EXPECT_EQ(pulses[0]->magnitude[0], 0.5);
  EXPECT_EQ(pulses[1]->magnitude.values(), before);
  EXPECT_FALSE(pulses[0]->magnitude.shares_with(pulses[1]->magnitude));
  EXPECT_TRUE(pulses[2]->magnitude.shares_with(pulses[1]->magnitude));
}

TEST(SpinEchoBuilder, EchoAtTeWithTheRefocusingPulseHalfway) {
  for (RfShape shape : {RfShape::kSinc, RfShape::kHard}) {
    SequenceParams p = base_params(Plane::kSagittal);
    p.rf_shape = shape;
    p.te_s = 20e-3;
    p.tr_s = 300e-3;
    const BuiltSequence b = build_spin_echo(p);
    EXPECT_DOUBLE_EQ(b.te_s, 20e-3);
    expect_te(b);
    expect_tr(b);
    expect_cartesian_grid(b);
    const Trace t = trace(b.sequence);
    ASSERT_EQ(t.refocusings_s.size(), t.excitations_s.size());
    for (std::size_t i = 0; i < t.excitations_s.size(); ++i)
      EXPECT_NEAR(t.refocusings_s[i] - t.excitations_s[i], b.te_s / 2, 1e-9);
    expect_round_trip(b);
  }
}

TEST(SsfseBuilder, CpmgTrainWithLinearAndCentricOrder) {
  for (PhaseOrder order : {PhaseOrder::kLinear, PhaseOrder::kCentric}) {
    SequenceParams p = base_params();
    p.encoding.matrix = {64, 32, 1};
    p.rf_duration_s = 1e-3;
    p.refocus_duration_s = 1e-3;
    p.phase_order = order;
    p.te_s = order == PhaseOrder::kLinear ? 0.0 : 30e-3;
    const BuiltSequence b = build_ssfse(p);
    expect_te(b);  // effective TE: the echo of line Ny/2
    expect_cartesian_grid(b);
    const Trace t = trace(b.sequence);
    ASSERT_EQ(t.excitations_s.size(), 1u);
    ASSERT_EQ(t.refocusings_s.size(), 32u);
    EXPECT_NEAR(t.refocusings_s[0] - t.excitations_s[0], b.echo_spacing_s / 2, 1e-9);
    for (std::size_t i = 1; i < t.refocusings_s.size(); ++i)
      EXPECT_NEAR(t.refocusings_s[i] - t.refocusings_s[i - 1], b.echo_spacing_s, 1e-9);
    if (order == PhaseOrder::kCentric) {
      EXPECT_NEAR(b.te_s, 30e-3, 1e-9);
      EXPECT_NEAR(b.echo_spacing_s, 30e-3, 1e-9);  // the first echo is the centre
      EXPECT_EQ(t.samples.front().lin, 16);
    } else {
      EXPECT_NEAR(b.te_s, 17 * b.echo_spacing_s, 1e-9);
      EXPECT_EQ(t.samples.front().lin, 0);
    }
    // Echoes midway between refocusing pulses (CPMG).
    for (const Sample& s : t.samples)
      if (s.index == 32) {
        const double tk = s.time_s;
        auto next = std::upper_bound(t.refocusings_s.begin(), t.refocusings_s.end(), tk);
        ASSERT_NE(next, t.refocusings_s.begin());
        EXPECT_NEAR(tk - *(next - 1), b.echo_spacing_s / 2, 1e-9);
      }
    expect_round_trip(b);
  }
}

TEST(BssfpBuilder, BalancedEveryTrWithEchoAtHalfTr) {
  for (std::size_t nz : {std::size_t{1}, std::size_t{4}}) {
    SCOPED_TRACE(nz);
    SequenceParams p = base_params();
    p.encoding.matrix = {48, 40, nz};
    p.encoding.fov_m = {0.192, 0.160, 0.032};
    p.rf_duration_s = 1e-3;
    p.bandwidth_Hz_per_px = 600.0;
    p.dummy_scans = 5;
    p.flip_rad = 50.0 * kPi / 180.0;
    const BuiltSequence b = build_bssfp(p);
    EXPECT_DOUBLE_EQ(b.te_s, b.tr_s / 2);
    expect_te(b);
    expect_tr(b, 1);
    expect_cartesian_grid(b);
    expect_round_trip(b);
    // Sum of each axis' moment over every TR (from one alpha pulse's block to the next) is 0.
    const std::vector<Block>& blocks = b.sequence.blocks;
    std::size_t first_alpha = 1;  // block 0 holds the alpha/2 preparation
    while (!blocks[first_alpha].rf) ++first_alpha;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double scale = 0.0;
    std::size_t trs = 0;
    for (std::size_t i = first_alpha; i <= blocks.size(); ++i) {
      if (i == blocks.size() || (i > first_alpha && blocks[i].rf)) {
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(sum[a], 0.0, 1e-9 * scale) << "TR " << trs << " axis " << a;
        sum.setZero();
        ++trs;
        if (i == blocks.size()) break;
      }
      for (int a = 0; a < 3; ++a)
        if (blocks[i].gradient(a)) {
          const double area = blocks[i].gradient(a)->area_Hz_s_per_m();
          sum[a] += area;
          scale = std::max(scale, std::abs(area));
        }
    }
    EXPECT_EQ(trs, 40u * nz + 5u);
    // alpha/2 preparation at the opposite phase TR/2 before the first alpha; then 0/pi alternation.
    const Trace t = trace(b.sequence);
    EXPECT_NEAR(t.excitation_amplitude_Hz[0] * 2, t.excitation_amplitude_Hz[1], 1e-9 * t.excitation_amplitude_Hz[1]);
    EXPECT_NEAR(t.excitations_s[1] - t.excitations_s[0], b.tr_s / 2, 1e-9);
    EXPECT_DOUBLE_EQ(t.excitation_phase_rad[0], kPi);
    for (std::size_t n = 1; n < t.excitation_phase_rad.size(); ++n)
      EXPECT_DOUBLE_EQ(t.excitation_phase_rad[n], (n - 1) % 2 ? kPi : 0.0);
    for (const Sample& s : t.samples) {
      const double tr_index = std::floor((s.time_s - t.excitations_s[1]) / b.tr_s + 1e-9);
      EXPECT_DOUBLE_EQ(s.adc_phase_rad, static_cast<long>(tr_index) % 2 ? kPi : 0.0);
    }
  }
}

void expect_refused(const std::function<void()>& build, const std::string& parameter) {
  try {
    build();
    ADD_FAILURE() << "accepted; expected a refusal naming " << parameter;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(std::string(e.what()).rfind(parameter + ":", 0), 0u) << e.what();
  }
}

TEST(SequenceBuilders, RefuseParametersThatBreakLimitsOrTiming) {
  SequenceParams p = base_params();
  SequenceParams q = p;
  q.bandwidth_Hz_per_px = 5000.0;  // 64 px * 5 kHz over 200 mm: 37.6 mT/m (slice select: 9.4 mT/m)
  q.limits.max_amplitude_T_per_m = 20e-3;
  expect_refused([&] { build_gre(q); }, "bandwidth_Hz_per_px");
  q = p;
  q.encoding.slice_thickness_m = 0.2e-3;  // 4/2ms over 0.2 mm: 470 mT/m
  expect_refused([&] { build_gre(q); }, "encoding.slice_thickness_m");
  q = p;
  q.te_s = 1e-3;
  expect_refused([&] { build_gre(q); }, "te_s");
  q = p;
  q.te_s = 6e-3;
  q.tr_s = 7e-3;
  expect_refused([&] { build_gre(q); }, "tr_s");
  q = p;
  q.te_s = 5e-3;
  expect_refused([&] { build_spin_echo(q); }, "te_s");
  q = p;
  q.te_s = 3e-3;
  expect_refused([&] { build_ssfse(q); }, "te_s");
  q = p;
  q.te_s = 1e-3;
  expect_refused([&] { build_bssfp(q); }, "te_s");
  q = p;
  q.tr_s = 2e-3;
  expect_refused([&] { build_bssfp(q); }, "tr_s");
  q = p;
  q.encoding.fov_m[0] = 0.0;
  expect_refused([&] { build_gre(q); }, "encoding.fov_m");
  q = p;
  q.encoding.matrix = {64, 48, 4};
  expect_refused([&] { build_spin_echo(q); }, "encoding.matrix");
  q = p;
  q.limits.max_slew_T_per_m_per_s = -1;
  expect_refused([&] { build_gre(q); }, "limits.max_slew_T_per_m_per_s");
  expect_refused([&] { build_sequence("epi", p); }, "sequence \"epi\"");
}

TEST(SequenceBuilders, SlowerLimitsGiveLongerButLegalSequences) {
  SequenceParams p = base_params();
  const BuiltSequence fast = build_gre(p);
  p.limits = {10e-3, 20.0};
  const BuiltSequence slow = build_gre(p);
  EXPECT_GT(slow.te_s, fast.te_s);
  EXPECT_NO_THROW(check_gradient_limits(slow.sequence, p.limits));
  expect_cartesian_grid(slow);
  // The fast one breaks the slow limits, and the check names the block.
  try {
    check_gradient_limits(fast.sequence, p.limits);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(std::string(e.what()).rfind("block ", 0), 0u) << e.what();
  }
}

TEST(CheckGradientLimits, NamesBlockAxisAndLimit) {
  Sequence s;
  Block ok;
  ok.duration_s = 1e-3;
  Block b = ok;
  Gradient g;
  g.amplitude_Hz_per_m = 50e-3 * kGammaBarProton_Hz_per_T;  // 50 mT/m
  g.rise_s = g.fall_s = 500e-6;
  b.gy = g;
  s.blocks = {ok, b};
  const GradientLimits limits{40e-3, 200.0};
  try {
    check_gradient_limits(s, limits);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("block 2, gradient y: amplitude 50 mT/m exceeds max_amplitude_T_per_m"), std::string::npos)
        << e.what();
  }
  s.blocks[1].gy->amplitude_Hz_per_m = 30e-3 * kGammaBarProton_Hz_per_T;
  s.blocks[1].gy->rise_s = 100e-6;  // 300 T/m/s
  try {
    check_gradient_limits(s, limits);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("block 2, gradient y: slew 300 T/m/s"), std::string::npos) << e.what();
  }
  // An arbitrary gradient ending high at its block's end must continue in the next block.
  Gradient arb;
  arb.kind = Gradient::Kind::kArbitrary;
  arb.amplitude_Hz_per_m = 10e-3 * kGammaBarProton_Hz_per_T;
  arb.waveform = {0.05, 0.15, 0.25, 0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.95};
  arb.t_s = {5e-6, 15e-6, 25e-6, 35e-6, 45e-6, 55e-6, 65e-6, 75e-6, 85e-6, 95e-6};
  arb.first = 0.0;
  arb.last = 1.0;
  arb.shape_duration_s = 100e-6;
  Block ramp;
  ramp.duration_s = 100e-6;
  ramp.gx = arb;
  s.blocks = {ramp, ok};
  try {
    check_gradient_limits(s, limits);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("block 2, gradient x"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mrnav::mri
