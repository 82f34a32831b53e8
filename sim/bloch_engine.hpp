#pragma once
// The exact Bloch engine: every spin runs through the compiled sequence
// program (sequence_program.hpp) with closed-form steps; spins are split
// over threads, each with its own signal accumulator (no allocation and no
// locking in the inner loop). The signal is the sum over spins of
// (Mx + i My) exp(-i phi_ADC), JEMRIS's convention up to its 1/N.

#include <complex>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "mri/raw_data.hpp"
#include "mri/sequence.hpp"
#include "sim/sequence_program.hpp"
#include "sim/spin_set.hpp"

namespace mrnav::sim {

struct EngineOptions {
  unsigned threads = 0;        // 0: all hardware threads
  bool mean_over_spins = false;  // divide by the spin count (JEMRIS normalisation)
  std::string progress_label;    // not empty: the spins done so far on stderr (a terminal only; core/progress.hpp)
  // One share of the spins among `parts` processes (MPI ranks, each with its threads): this one runs
  // the contiguous block `part` of `parts`, and `combine`, when set, turns its signal, summed over
  // its spins per sample, into the sum over every share (tools: MPI_Reduce to rank 0) before the
  // demodulation and the scaling, which count every spin.
  unsigned part = 0, parts = 1;
  std::function<void(std::vector<std::complex<double>>&)> combine;
};

struct EngineStats {
  double wall_s = 0.0;
  double spin_steps = 0.0;  // spins x (closed-form steps + samples): the throughput unit of the benchmark
  std::size_t ops = 0;
  std::size_t rf_table_entries = 0;
};

mri::RawData simulate(const mri::Sequence& sequence, const SpinSet& spins, const EngineOptions& options = {},
                      EngineStats* stats = nullptr);
mri::RawData simulate(const SequenceProgram& program, const SpinSet& spins, const EngineOptions& options = {},
                      EngineStats* stats = nullptr);

}  // namespace mrnav::sim
