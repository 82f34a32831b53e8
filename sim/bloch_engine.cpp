#include "sim/bloch_engine.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <thread>
#include <vector>

#include "core/constants.hpp"
#include "sim/rf_table.hpp"
#include "sim/rotation.hpp"

namespace mrnav::sim {
namespace {

constexpr double kTwoPi = 2.0 * kPi;

struct SpinState {
  double mx = 0.0, my = 0.0, mz = 0.0;
};

inline void relax(SpinState& m, double m0, double e1, double e2) {
  m.mx *= e2;
  m.my *= e2;
  m.mz = m0 + (m.mz - m0) * e1;
}

inline void rotate_transverse(SpinState& m, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const double x = m.mx * c - m.my * s;
  m.my = m.mx * s + m.my * c;
  m.mx = x;
}

// Runs one spin through the program, adding its transverse magnetisation to `acc` at every sample.
void run_spin(const SequenceProgram& prog, const std::vector<std::unique_ptr<RfTable>>& tables, const SpinSet& s,
              std::size_t j, std::complex<double>* acc) {
  const double x = s.x_m[j], y = s.y_m[j], z = s.z_m[j];
  const double m0 = s.m0[j], r1 = s.r1_per_s[j], r2 = s.r2_per_s[j], df = s.off_resonance_Hz[j];
  SpinState m{0.0, 0.0, m0};
  for (const ProgramOp& op : prog.ops) {
    switch (op.kind) {
      case ProgramOp::Kind::kPrecess: {
        const double phase = kTwoPi * (op.moment.x() * x + op.moment.y() * y + op.moment.z() * z + df * op.dt_s);
        relax(m, m0, std::exp(-op.dt_s * r1), std::exp(-op.dt_s * r2));
        rotate_transverse(m, -phase);
        break;
      }
      case ProgramOp::Kind::kSampleRun: {
        std::complex<double> mxy(m.mx, m.my);
        std::complex<double>* out = acc + op.first_sample;
        out[0] += mxy;
        if (op.count > 1) {
          const double phase = kTwoPi * (op.moment.x() * x + op.moment.y() * y + op.moment.z() * z + df * op.dt_s);
          const std::complex<double> w = std::polar(std::exp(-op.dt_s * r2), -phase);
          for (std::size_t k = 1; k < op.count; ++k) {
            mxy *= w;
            out[k] += mxy;
          }
          m.mx = mxy.real();
          m.my = mxy.imag();
          const double t = op.dt_s * static_cast<double>(op.count - 1);
          m.mz = m0 + (m.mz - m0) * std::exp(-t * r1);
        }
        break;
      }
      case ProgramOp::Kind::kHardRf:
      case ProgramOp::Kind::kRfStep: {
        // Strang splitting into n sub-steps: relaxation for half a sub-step on either side of its
        // exact rotation. For a rotation angle a over tau the split errs by ~ tau R2 a^2 / (12 n^2);
        // n keeps that below 1e-7 (the sub-step rotation is computed once).
        const double dfs = op.gradient.x() * x + op.gradient.y() * y + op.gradient.z() * z + df;
        const double angle = kTwoPi * std::sqrt(std::norm(op.b1_Hz) + dfs * dfs) * op.dt_s;
        const double split_error = op.dt_s * std::max(r1, r2) * angle * angle / 12.0;
        const int n = std::clamp(static_cast<int>(std::ceil(std::sqrt(split_error / 1e-7))), 1, 256);
        const double tau = op.dt_s / n;
        const double e1 = std::exp(-0.5 * tau * r1), e2 = std::exp(-0.5 * tau * r2);
        const Rotation rot = bloch_rotation(op.b1_Hz, dfs, tau);
        for (int k = 0; k < n; ++k) {
          relax(m, m0, e1, e2);
          apply(rot, m.mx, m.my, m.mz);
          relax(m, m0, e1, e2);
        }
        break;
      }
      case ProgramOp::Kind::kShapedRf: {
        const double e1 = std::exp(-0.5 * op.dt_s * r1), e2 = std::exp(-0.5 * op.dt_s * r2);
        const double dfs = op.gradient.x() * x + op.gradient.y() * y + op.gradient.z() * z + df;
        const double half = kPi * dfs * op.dt_s;  // free precession over T/2, factored out of the table
        relax(m, m0, e1, e2);
        // R_phi = Rz(phi) R Rz(-phi), R = Rz(-half) Rt Rz(-half); Rz's commute.
        rotate_transverse(m, -op.phase_rad - half);
        apply(tables[op.pulse]->tilde(dfs), m.mx, m.my, m.mz);
        rotate_transverse(m, op.phase_rad - half);
        relax(m, m0, e1, e2);
        break;
      }
    }
  }
}

std::vector<std::unique_ptr<RfTable>> build_tables(const SequenceProgram& prog, const SpinSet& s) {
  std::vector<std::unique_ptr<RfTable>> tables(prog.pulses.size());
  if (prog.pulses.empty()) return tables;
  // Off-resonance range over spins for every pulse: the extremes of G.r + df over the spins' box.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
  double df_lo = std::numeric_limits<double>::max(), df_hi = -df_lo;
  for (std::size_t j = 0; j < s.size(); ++j) {
    const Eigen::Vector3d p(s.x_m[j], s.y_m[j], s.z_m[j]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    df_lo = std::min(df_lo, s.off_resonance_Hz[j]);
    df_hi = std::max(df_hi, s.off_resonance_Hz[j]);
  }
  std::vector<double> range_lo(prog.pulses.size(), std::numeric_limits<double>::max());
  std::vector<double> range_hi(prog.pulses.size(), -std::numeric_limits<double>::max());
  for (const ProgramOp& op : prog.ops) {
    if (op.kind != ProgramOp::Kind::kShapedRf) continue;
    double g_lo = 0.0, g_hi = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double u = op.gradient[a] * lo[a], v = op.gradient[a] * hi[a];
      g_lo += std::min(u, v);
      g_hi += std::max(u, v);
    }
    range_lo[op.pulse] = std::min(range_lo[op.pulse], g_lo + df_lo);
    range_hi[op.pulse] = std::max(range_hi[op.pulse], g_hi + df_hi);
  }
  for (std::size_t p = 0; p < prog.pulses.size(); ++p)
    tables[p] = std::make_unique<RfTable>(prog.pulses[p], range_lo[p], range_hi[p]);
  return tables;
}

}  // namespace

mri::RawData simulate(const mri::Sequence& sequence, const SpinSet& spins, const EngineOptions& options,
                      EngineStats* stats) {
  return simulate(compile_program(sequence), spins, options, stats);
}

mri::RawData simulate(const SequenceProgram& prog, const SpinSet& spins, const EngineOptions& options,
                      EngineStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const auto tables = build_tables(prog, spins);
  const std::size_t n_samples = prog.samples.size();
  unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, spins.size() / 64)));
  std::vector<std::vector<std::complex<double>>> partial(threads, std::vector<std::complex<double>>(n_samples));
  std::atomic<std::size_t> next{0};
  constexpr std::size_t kChunk = 64;
  auto worker = [&](unsigned t) {
    std::complex<double>* acc = partial[t].data();
    for (;;) {
      const std::size_t begin = next.fetch_add(kChunk);
      if (begin >= spins.size()) break;
      const std::size_t end = std::min(spins.size(), begin + kChunk);
      for (std::size_t j = begin; j < end; ++j) run_spin(prog, tables, spins, j, acc);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();

  mri::RawData raw;
  raw.readouts.resize(prog.readout_blocks.size());
  for (std::size_t r = 0; r < raw.readouts.size(); ++r) raw.readouts[r].block_index = prog.readout_blocks[r];
  const double scale = options.mean_over_spins && spins.size() ? 1.0 / static_cast<double>(spins.size()) : 1.0;
  for (std::size_t i = 0; i < n_samples; ++i) {
    std::complex<double> sum = 0.0;
    for (unsigned t = 0; t < threads; ++t) sum += partial[t][i];
    const SampleSlot& slot = prog.samples[i];
    raw.readouts[slot.readout].time_s.push_back(slot.time_s);
    raw.readouts[slot.readout].samples.push_back(sum * slot.demodulation * scale);
  }
  if (stats) {
    stats->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    double steps = 0.0;
    for (const ProgramOp& op : prog.ops) steps += op.kind == ProgramOp::Kind::kSampleRun ? double(op.count) : 1.0;
    stats->spin_steps = steps * static_cast<double>(spins.size());
    stats->ops = prog.ops.size();
    stats->rf_table_entries = 0;
    for (const auto& t : tables) stats->rf_table_entries += t->entries();
  }
  return raw;
}

}  // namespace mrnav::sim
