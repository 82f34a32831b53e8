#include "sim/sequence_program.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "mri/kspace_trajectory.hpp"

namespace mrnav::sim {
namespace {

using mri::Block;
using mri::Gradient;

constexpr double kTimeTol_s = 1e-10;

// Value of a piecewise-linear waveform at t (0 outside it); at a discontinuity the right limit.
double waveform_at(const std::vector<Gradient::Point>& p, double t) {
  if (p.empty() || t < p.front().t_s || t > p.back().t_s) return 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (t <= p[i].t_s) {
      const double span = p[i].t_s - p[i - 1].t_s;
      if (span <= 0.0) continue;
      return p[i - 1].value_Hz_per_m + (p[i].value_Hz_per_m - p[i - 1].value_Hz_per_m) * (t - p[i - 1].t_s) / span;
    }
  }
  return 0.0;
}

struct BlockWaveforms {
  std::vector<Gradient::Point> axis[3];
  // Gradient vector at the midpoint of an interval without inner breakpoints: exact mean.
  Eigen::Vector3d mean(double a, double b) const {
    const double m = 0.5 * (a + b);
    return {waveform_at(axis[0], m), waveform_at(axis[1], m), waveform_at(axis[2], m)};
  }
};

// RF raster cells of a pulse: edges[i], edges[i+1] bound sample i (relative to the block).
std::vector<double> rf_edges(const mri::RfPulse& rf) {
  const std::size_t n = rf.t_s.size();
  std::vector<double> e(n + 1);
  for (std::size_t i = 0; i < n; ++i) {
    const double left = i == 0 ? rf.t_s[0] - 0.5 * (n > 1 ? rf.t_s[1] - rf.t_s[0] : rf.raster_s)
                               : 0.5 * (rf.t_s[i - 1] + rf.t_s[i]);
    e[i] = rf.delay_s + std::max(0.0, left);
  }
  e[n] = rf.delay_s + rf.shape_duration_s;
  return e;
}

}  // namespace

ShapedPulse shaped_pulse(const mri::RfPulse& rf, bool with_frequency_offset) {
  const std::vector<double> edges = rf_edges(rf);
  const double t_center = rf.center_s >= 0.0 ? rf.center_s : 0.5 * rf.shape_duration_s;
  const double offset_Hz = with_frequency_offset ? rf.freq_offset_Hz : 0.0;
  ShapedPulse pulse;
  for (std::size_t i = 0; i < rf.magnitude.size(); ++i) {
    const double phase = rf.phase_rad[i] + 2.0 * kPi * offset_Hz * (rf.t_s[i] - t_center);
    pulse.b1_Hz.push_back(std::polar(rf.amplitude_Hz * rf.magnitude[i], phase));
    pulse.dt_s.push_back(edges[i + 1] - edges[i]);
    pulse.peak_Hz = std::max(pulse.peak_Hz, std::abs(pulse.b1_Hz.back()));
  }
  pulse.duration_s = edges.back() - edges.front();
  return pulse;
}

namespace {

struct Emitter {
  std::vector<ProgramOp> ops;
  void precess(double dt, const Eigen::Vector3d& moment) {
    if (dt <= 0.0) return;
    if (!ops.empty() && ops.back().kind == ProgramOp::Kind::kPrecess) {
      ops.back().dt_s += dt;
      ops.back().moment += moment;
      return;
    }
    ProgramOp op;
    op.kind = ProgramOp::Kind::kPrecess;
    op.dt_s = dt;
    op.moment = moment;
    ops.push_back(op);
  }
  void sample(std::size_t index) {
    ProgramOp op;
    op.kind = ProgramOp::Kind::kSampleRun;
    op.first_sample = index;
    op.count = 1;
    ops.push_back(op);
  }
};

bool nearly(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).norm() <= 1e-9 * std::max(1.0, std::max(a.norm(), b.norm()));
}

// Sample, Precess(p), Sample, Precess(p), ... -> one SampleRun.
std::vector<ProgramOp> fuse_sample_runs(const std::vector<ProgramOp>& in) {
  std::vector<ProgramOp> out;
  out.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const ProgramOp& op = in[i];
    if (op.kind != ProgramOp::Kind::kSampleRun) {
      out.push_back(op);
      continue;
    }
    ProgramOp run = op;
    while (i + 2 < in.size() && in[i + 1].kind == ProgramOp::Kind::kPrecess &&
           in[i + 2].kind == ProgramOp::Kind::kSampleRun && in[i + 2].first_sample == run.first_sample + run.count) {
      const ProgramOp& step = in[i + 1];
      if (run.count == 1) {
        run.dt_s = step.dt_s;
        run.moment = step.moment;
      } else if (std::abs(step.dt_s - run.dt_s) > 1e-12 * run.dt_s || !nearly(step.moment, run.moment)) {
        break;
      }
      run.count += 1;
      i += 2;
    }
    out.push_back(run);
  }
  return out;
}

std::size_t find_or_add_pulse(std::vector<ShapedPulse>& pulses, ShapedPulse p) {
  for (std::size_t i = 0; i < pulses.size(); ++i)
    if (pulses[i].b1_Hz == p.b1_Hz && pulses[i].dt_s == p.dt_s) return i;
  pulses.push_back(std::move(p));
  return pulses.size() - 1;
}

}  // namespace

SequenceProgram compile_program(const mri::Sequence& seq, const CompileOptions& options) {
  SequenceProgram prog;
  Emitter em;
  double block_start = 0.0;
  for (std::size_t b = 0; b < seq.blocks.size(); ++b) {
    const Block& blk = seq.blocks[b];
    const double dur = blk.duration_s;
    BlockWaveforms wf;
    std::vector<double> knots{0.0, dur};
    for (int a = 0; a < 3; ++a)
      if (blk.gradient(a)) {
        wf.axis[a] = blk.gradient(a)->breakpoints();
        for (const auto& p : wf.axis[a]) knots.push_back(std::clamp(p.t_s, 0.0, dur));
      }
    std::vector<std::pair<double, std::size_t>> sample_times;  // (time in block, global index)
    if (blk.adc) {
      const mri::Adc& adc = *blk.adc;
      const std::size_t readout = prog.readout_blocks.size();
      prog.readout_blocks.push_back(b);
      for (std::size_t i = 0; i < adc.num_samples; ++i) {
        const double t = adc.sample_time_s(i);
        if (t > dur + kTimeTol_s)
          throw Error(ErrorCode::kInvalidInput, "sequence block " + std::to_string(b + 1) + ": ADC runs past the block end");
        const double phase = adc.phase_offset_rad + 2.0 * kPi * adc.freq_offset_Hz * (t - adc.delay_s);
        sample_times.emplace_back(t, prog.samples.size());
        prog.samples.push_back({readout, block_start + t, std::polar(1.0, -phase)});
        knots.push_back(t);
      }
    }
    // RF handling: one op when the gradient is constant during the pulse, else raster steps.
    double rf_a = -1.0, rf_b = -1.0;
    bool rf_single = false;
    std::vector<double> edges;
    if (blk.rf) {
      const mri::RfPulse& rf = *blk.rf;
      edges = rf_edges(rf);
      rf_a = edges.front();
      rf_b = edges.back();
      if (rf_b > dur + kTimeTol_s)
        throw Error(ErrorCode::kInvalidInput, "sequence block " + std::to_string(b + 1) + ": RF runs past the block end");
      std::vector<double> inner{rf_a, rf_b};
      for (int a = 0; a < 3; ++a)
        for (const auto& p : wf.axis[a])
          if (p.t_s > rf_a + kTimeTol_s && p.t_s < rf_b - kTimeTol_s) inner.push_back(p.t_s);
      std::sort(inner.begin(), inner.end());
      rf_single = true;
      const Eigen::Vector3d g0 = wf.mean(inner[0], inner[1]);
      for (std::size_t i = 1; i + 1 < inner.size(); ++i) rf_single = rf_single && nearly(wf.mean(inner[i], inner[i + 1]), g0);
      for (const auto& [t, idx] : sample_times)
        if (t > rf_a + kTimeTol_s && t < rf_b - kTimeTol_s)
          throw Error(ErrorCode::kInvalidInput, "sequence block " + std::to_string(b + 1) +
                                                    ": an ADC sample falls inside the RF pulse (not supported)");
      if (!rf_single) knots.insert(knots.end(), edges.begin(), edges.end());
      knots.push_back(rf_a);
      knots.push_back(rf_b);
    }
    std::sort(knots.begin(), knots.end());
    knots.erase(std::unique(knots.begin(), knots.end(), [](double x, double y) { return y - x < kTimeTol_s; }), knots.end());

    std::size_t next_sample = 0;
    auto emit_samples_at = [&](double t) {
      while (next_sample < sample_times.size() && sample_times[next_sample].first <= t + kTimeTol_s)
        em.sample(sample_times[next_sample++].second);
    };
    emit_samples_at(0.0);
    for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
      const double a = knots[k], c = knots[k + 1];
      const double dt = c - a;
      if (dt <= 0.0) continue;
      const Eigen::Vector3d g = wf.mean(a, c);
      const bool in_rf = blk.rf && a >= rf_a - kTimeTol_s && c <= rf_b + kTimeTol_s;
      if (in_rf && std::abs(a - rf_a) < kTimeTol_s && options.ideal_spoiling && mri::rf_role(*blk.rf) == 'e') {
        ProgramOp spoil;
        spoil.kind = ProgramOp::Kind::kSpoil;
        em.ops.push_back(spoil);
      }
      if (in_rf && rf_single) {
        if (std::abs(a - rf_a) < kTimeTol_s) {
          const mri::RfPulse& rf = *blk.rf;
          ShapedPulse pulse = shaped_pulse(rf);
          bool hard = rf.freq_offset_Hz == 0.0;
          for (const std::complex<double>& b1 : pulse.b1_Hz) hard = hard && b1 == pulse.b1_Hz.front();
          ProgramOp op;
          op.gradient = g;
          op.dt_s = pulse.duration_s;
          if (hard && !pulse.b1_Hz.empty()) {
            op.kind = ProgramOp::Kind::kHardRf;
            op.b1_Hz = pulse.b1_Hz.front() * std::polar(1.0, rf.phase_offset_rad);
          } else {
            op.kind = ProgramOp::Kind::kShapedRf;
            op.phase_rad = rf.phase_offset_rad;
            op.pulse = find_or_add_pulse(prog.pulses, std::move(pulse));
          }
          em.ops.push_back(op);
        }
      } else if (in_rf) {
        const mri::RfPulse& rf = *blk.rf;
        const double mid = 0.5 * (a + c);
        const auto cell = std::upper_bound(edges.begin(), edges.end(), mid) - edges.begin() - 1;
        const std::size_t i = static_cast<std::size_t>(std::clamp<long>(cell, 0, static_cast<long>(rf.magnitude.size()) - 1));
        const double t_center = rf.center_s >= 0.0 ? rf.center_s : 0.5 * rf.shape_duration_s;
        const double phase = rf.phase_rad[i] + rf.phase_offset_rad +
                             2.0 * kPi * rf.freq_offset_Hz * (rf.t_s[i] - t_center);
        ProgramOp op;
        op.kind = ProgramOp::Kind::kRfStep;
        op.dt_s = dt;
        op.gradient = g;
        op.b1_Hz = std::polar(rf.amplitude_Hz * rf.magnitude[i], phase);
        em.ops.push_back(op);
      } else {
        em.precess(dt, g * dt);
      }
      emit_samples_at(c);
    }
    block_start += dur;
  }
  prog.ops = fuse_sample_runs(em.ops);
  prog.duration_s = block_start;
  return prog;
}

}  // namespace mrnav::sim
