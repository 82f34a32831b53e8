#include "sim/bloch_engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"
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

// glibc's sincos: one call for both (GCC does not always fuse std::sin and std::cos).
inline void sin_cos(double angle, double& s, double& c) { ::sincos(angle, &s, &c); }

inline void rotate_transverse(SpinState& m, double angle) {
  double s, c;
  sin_cos(angle, s, c);
  const double x = m.mx * c - m.my * s;
  m.my = m.mx * s + m.my * c;
  m.mx = x;
}

// The map M -> A M + c of a constant B1 and off-resonance over dt with relaxation. Strang
// splitting (half relaxation, exact rotation, half relaxation) errs by ~ dt R a^2 / 12 for a
// rotation angle a; split into n = 2^k sub-steps the error falls as 1/n^2. The n sub-steps form
// one affine map composed by k squarings, so the step is exact to ~1e-8 of M0 for k 3x3 products.
struct AffineStep {
  Rotation a;
  double c[3];
};

AffineStep constant_field_step(double m0, double r1, double r2, std::complex<double> b1_Hz, double df_Hz, double dt) {
  const double angle = kTwoPi * std::sqrt(std::norm(b1_Hz) + df_Hz * df_Hz) * dt;
  double split_error = dt * std::max(r1, r2) * angle * angle / 12.0;
  int k = 0;
  while (split_error > 1e-8 && k < 20) {
    split_error *= 0.25;
    ++k;
  }
  const double tau = std::ldexp(dt, -k);
  const Rotation r = bloch_rotation(b1_Hz, df_Hz, tau);
  const double e1 = std::exp(-0.5 * tau * r1), e2 = std::exp(-0.5 * tau * r2);
  // One sub-step: A = D R D, c = D R d + d, D = diag(e2, e2, e1), d = (0, 0, m0 (1 - e1)).
  const double dg[3] = {e2, e2, e1};
  const double dz = m0 * (1.0 - e1);
  AffineStep t;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) t.a[3 * i + j] = dg[i] * r[3 * i + j] * dg[j];
    t.c[i] = dg[i] * r[3 * i + 2] * dz + (i == 2 ? dz : 0.0);
  }
  for (int s = 0; s < k; ++s) {  // T <- T o T
    double ac[3];
    for (int i = 0; i < 3; ++i) ac[i] = t.a[3 * i] * t.c[0] + t.a[3 * i + 1] * t.c[1] + t.a[3 * i + 2] * t.c[2] + t.c[i];
    t.c[0] = ac[0];
    t.c[1] = ac[1];
    t.c[2] = ac[2];
    t.a = compose(t.a, t.a);
  }
  return t;
}

// Per thread and op: the spin-independent parts of the last spin's step, reused while the next
// spin has the same tissue (and, for RF, the same off-resonance): phantoms have few tissues.
struct OpCache {
  double r1 = -1.0, r2 = -1.0, m0 = -1.0, df = 0.0;
  double e1 = 1.0, e2 = 1.0;
  AffineStep rf{};
};

// Spins run through the program in lanes of kLanes in lockstep, so that a sample run updates
// all lanes per sample and adds their sum once: the inner loop vectorises and the signal
// accumulator is touched once per sample, not once per spin. Unused lanes carry M0 = 0.
constexpr std::size_t kLanes = 8;  // the balanced sums below are written for 8

struct Lanes {
  double x[kLanes], y[kLanes], z[kLanes], m0[kLanes], r1[kLanes], r2[kLanes], df[kLanes];
  SpinState m[kLanes];
};

// 2 pi (moment . r + df dt): the phase lane b gains over one precession step of `op`.
inline double precession_phase(const ProgramOp& op, const Lanes& l, std::size_t b) {
  return kTwoPi * (op.moment.x() * l.x[b] + op.moment.y() * l.y[b] + op.moment.z() * l.z[b] + l.df[b] * op.dt_s);
}

// E1 = exp(-t1_span R1) and E2 = exp(-t2_span R2) of a tissue, recomputed only when the tissue changes.
inline void tissue_factors(OpCache& c, double r1, double r2, double t1_span_s, double t2_span_s) {
  if (c.r1 == r1 && c.r2 == r2) return;
  c.r1 = r1;
  c.r2 = r2;
  c.e1 = std::exp(-t1_span_s * r1);
  c.e2 = std::exp(-t2_span_s * r2);
}

void run_lanes(const SequenceProgram& prog, const std::vector<std::unique_ptr<RfTable>>& tables, Lanes& l,
               std::complex<double>* acc, OpCache* cache) {
  for (std::size_t o = 0; o < prog.ops.size(); ++o) {
    const ProgramOp& op = prog.ops[o];
    OpCache& c = cache[o];
    switch (op.kind) {
      case ProgramOp::Kind::kPrecess:
        for (std::size_t b = 0; b < kLanes; ++b) {
          tissue_factors(c, l.r1[b], l.r2[b], op.dt_s, op.dt_s);
          relax(l.m[b], l.m0[b], c.e1, c.e2);
          rotate_transverse(l.m[b], -precession_phase(op, l, b));
        }
        break;
      case ProgramOp::Kind::kSampleRun: {
        // Plain doubles: std::complex's operator* calls __muldc3 (NaN care) without -ffast-math.
        double* out = reinterpret_cast<double*>(acc + op.first_sample);
        double re[kLanes], im[kLanes], wr[kLanes], wi[kLanes], e1[kLanes];
        double sr = 0.0, si = 0.0;
        for (std::size_t b = 0; b < kLanes; ++b) {
          re[b] = l.m[b].mx;
          im[b] = l.m[b].my;
          sr += re[b];
          si += im[b];
        }
        out[0] += sr;
        out[1] += si;
        if (op.count == 1) break;
        for (std::size_t b = 0; b < kLanes; ++b) {
          // T1 over the whole run (Mz is only needed after it), T2 per sample.
          tissue_factors(c, l.r1[b], l.r2[b], op.dt_s * static_cast<double>(op.count - 1), op.dt_s);
          double sn, cs;
          sin_cos(precession_phase(op, l, b), sn, cs);
          wr[b] = c.e2 * cs;
          wi[b] = -c.e2 * sn;
          e1[b] = c.e1;
        }
        for (std::size_t k = 1; k < op.count; ++k) {
          for (std::size_t b = 0; b < kLanes; ++b) {
            const double nr = re[b] * wr[b] - im[b] * wi[b];
            im[b] = re[b] * wi[b] + im[b] * wr[b];
            re[b] = nr;
          }
          // A balanced sum: three dependent additions instead of eight.
          out[2 * k] += ((re[0] + re[1]) + (re[2] + re[3])) + ((re[4] + re[5]) + (re[6] + re[7]));
          out[2 * k + 1] += ((im[0] + im[1]) + (im[2] + im[3])) + ((im[4] + im[5]) + (im[6] + im[7]));
        }
        for (std::size_t b = 0; b < kLanes; ++b) {
          l.m[b].mx = re[b];
          l.m[b].my = im[b];
          l.m[b].mz = l.m0[b] + (l.m[b].mz - l.m0[b]) * e1[b];
        }
        break;
      }
      case ProgramOp::Kind::kHardRf:
      case ProgramOp::Kind::kRfStep:
        for (std::size_t b = 0; b < kLanes; ++b) {
          const double dfs = op.gradient.x() * l.x[b] + op.gradient.y() * l.y[b] + op.gradient.z() * l.z[b] + l.df[b];
          if (c.r1 != l.r1[b] || c.r2 != l.r2[b] || c.m0 != l.m0[b] || c.df != dfs) {
            c.r1 = l.r1[b];
            c.r2 = l.r2[b];
            c.m0 = l.m0[b];
            c.df = dfs;
            c.rf = constant_field_step(c.m0, c.r1, c.r2, op.b1_Hz, dfs, op.dt_s);
          }
          SpinState& m = l.m[b];
          apply(c.rf.a, m.mx, m.my, m.mz);
          m.mx += c.rf.c[0];
          m.my += c.rf.c[1];
          m.mz += c.rf.c[2];
        }
        break;
      case ProgramOp::Kind::kSpoil:
        for (std::size_t b = 0; b < kLanes; ++b) l.m[b].mx = l.m[b].my = 0.0;
        break;
      case ProgramOp::Kind::kShapedRf:
        for (std::size_t b = 0; b < kLanes; ++b) {
          const double e1 = std::exp(-0.5 * op.dt_s * l.r1[b]), e2 = std::exp(-0.5 * op.dt_s * l.r2[b]);
          const double dfs = op.gradient.x() * l.x[b] + op.gradient.y() * l.y[b] + op.gradient.z() * l.z[b] + l.df[b];
          const double half = kPi * dfs * op.dt_s;  // free precession over T/2, factored out of the table
          SpinState& m = l.m[b];
          relax(m, l.m0[b], e1, e2);
          // R_phi = Rz(phi) R Rz(-phi), R = Rz(-half) Rt Rz(-half); Rz's commute.
          rotate_transverse(m, -op.phase_rad - half);
          apply(tables[op.pulse]->tilde(dfs), m.mx, m.my, m.mz);
          rotate_transverse(m, op.phase_rad - half);
          relax(m, l.m0[b], e1, e2);
        }
        break;
    }
  }
}

// Spins [begin, end) of `s` into lanes (at most kLanes); the rest of the lanes are empty.
void load_lanes(const SpinSet& s, std::size_t begin, std::size_t end, Lanes& l) {
  for (std::size_t b = 0; b < kLanes; ++b) {
    const std::size_t j = begin + b;
    const bool used = j < end;
    l.x[b] = used ? s.x_m[j] : 0.0;
    l.y[b] = used ? s.y_m[j] : 0.0;
    l.z[b] = used ? s.z_m[j] : 0.0;
    l.m0[b] = used ? s.m0[j] : 0.0;
    l.r1[b] = used ? s.r1_per_s[j] : s.r1_per_s[begin];  // an empty lane reuses a real lane's tissue: caches hit
    l.r2[b] = used ? s.r2_per_s[j] : s.r2_per_s[begin];
    l.df[b] = used ? s.off_resonance_Hz[j] : 0.0;
    l.m[b] = SpinState{0.0, 0.0, l.m0[b]};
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
  if (options.parts == 0 || options.part >= options.parts)
    throw Error(ErrorCode::kInternal, "engine: share " + std::to_string(options.part) + " of " + std::to_string(options.parts));
  // This process's share of the spins: a contiguous block, the blocks of all shares tiling the set.
  const std::size_t first = spins.size() * options.part / options.parts, last = spins.size() * (options.part + 1) / options.parts;
  constexpr std::size_t kChunk = 64;
  const unsigned threads = worker_threads(options.threads, (last - first) / kChunk);
  std::vector<std::vector<std::complex<double>>> partial(threads, std::vector<std::complex<double>>(n_samples));
  // Chunk c goes to thread c mod threads, so each thread adds the same spins in the same order on
  // every run: the signal is the same bits for a given thread count (chunks handed out as threads
  // come free would reorder the additions from run to run).
  std::optional<Progress> progress;
  if (!options.progress_label.empty()) progress.emplace(options.progress_label, last - first);
  run_workers(threads, [&](unsigned t) {
    std::complex<double>* acc = partial[t].data();
    std::vector<OpCache> cache(prog.ops.size());
    Lanes lanes;
    for (std::size_t begin = first + t * kChunk; begin < last; begin += threads * kChunk) {
      const std::size_t end = std::min(last, begin + kChunk);
      for (std::size_t j = begin; j < end; j += kLanes) {
        load_lanes(spins, j, std::min(end, j + kLanes), lanes);
        run_lanes(prog, tables, lanes, acc, cache.data());
      }
      if (progress) progress->advance(end - begin);
    }
  });
  progress.reset();  // its line ends before the caller prints

  mri::RawData raw;
  raw.readouts.resize(prog.readout_blocks.size());
  for (std::size_t r = 0; r < raw.readouts.size(); ++r) raw.readouts[r].block_index = prog.readout_blocks[r];
  const double scale = options.mean_over_spins && spins.size() ? 1.0 / static_cast<double>(spins.size()) : 1.0;
  std::vector<std::complex<double>> sum(n_samples, 0.0);
  for (std::size_t i = 0; i < n_samples; ++i)
    for (unsigned t = 0; t < threads; ++t) sum[i] += partial[t][i];
  if (options.combine) options.combine(sum);
  for (std::size_t i = 0; i < n_samples; ++i) {
    const SampleSlot& slot = prog.samples[i];
    raw.readouts[slot.readout].time_s.push_back(slot.time_s);
    raw.readouts[slot.readout].samples.push_back(sum[i] * slot.demodulation * scale);
  }
  if (stats) {
    stats->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    double steps = 0.0;
    for (const ProgramOp& op : prog.ops) steps += op.kind == ProgramOp::Kind::kSampleRun ? double(op.count) : 1.0;
    stats->spin_steps = steps * static_cast<double>(last - first);  // this share's
    stats->ops = prog.ops.size();
    stats->rf_table_entries = 0;
    for (const auto& t : tables) stats->rf_table_entries += t->entries();
  }
  return raw;
}

}  // namespace mrnav::sim
