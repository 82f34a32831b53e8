#pragma once
// A Sequence compiled for the exact Bloch engine: the timeline cut at every
// event edge, gradient breakpoint and ADC sample, then merged into the fewest
// closed-form steps (PHYSICS.md, "Bloch engine (exact)"):
// - kPrecess: free precession and relaxation over an interval; the phase is
//   exact for any piecewise-linear gradient because only its moment enters;
// - kSampleRun: N equally spaced ADC samples under a constant gradient, one
//   complex multiply per sample;
// - kHardRf: a constant B1 under a constant gradient, one exact rotation;
// - kShapedRf: a shaped pulse under a constant gradient; its rotation depends on
//   the spin only through its off-resonance, so it is tabulated once (rf_table.hpp);
// - kRfStep: one RF raster sample under a changing gradient (the general path);
// - kSpoil: ideal spoiling, Mxy = 0 (optional, before every excitation).

#include <Eigen/Core>
#include <complex>
#include <cstddef>
#include <vector>

#include "mri/sequence.hpp"

namespace mrnav::sim {

struct ProgramOp {
  enum class Kind { kPrecess, kSampleRun, kHardRf, kShapedRf, kRfStep, kSpoil };
  Kind kind = Kind::kPrecess;
  double dt_s = 0.0;                                    // interval; sample run: sample spacing
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();     // precess, sample run (per step): int G dt [1/m]
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();   // RF ops: gradient during the pulse [Hz/m]
  std::complex<double> b1_Hz{0.0, 0.0};                 // hard RF, RF step (phase included)
  double phase_rad = 0.0;                               // shaped RF: the pulse's phase offset
  std::size_t pulse = 0;                                // shaped RF: index into pulses
  std::size_t first_sample = 0, count = 0;              // sample run
};

// A shaped pulse as constant pieces (without its phase offset; frequency offset included).
struct ShapedPulse {
  std::vector<std::complex<double>> b1_Hz;
  std::vector<double> dt_s;
  double duration_s = 0.0;
  double peak_Hz = 0.0;
};

// `rf` as the engine plays it: its raster samples as constant pieces over their cells, the frequency
// offset as a phase ramp about the pulse's centre (when `with_frequency_offset`; without it, the pulse of
// a slice at the isocentre), the phase offset left out (ProgramOp::phase_rad carries it).
ShapedPulse shaped_pulse(const mri::RfPulse& rf, bool with_frequency_offset = true);

struct SampleSlot {
  std::size_t readout = 0;
  double time_s = 0.0;
  std::complex<double> demodulation{1.0, 0.0};  // exp(-i phi_ADC) applied to the summed signal
};

struct SequenceProgram {
  std::vector<ProgramOp> ops;
  std::vector<ShapedPulse> pulses;
  std::vector<SampleSlot> samples;
  std::vector<std::size_t> readout_blocks;  // block index of each ADC event
  double duration_s = 0.0;
};

struct CompileOptions {
  // Zero the transverse magnetisation before every excitation (mri::rf_role): the Ernst limit that RF and gradient spoiling approach on a scanner.
  // Few spins per voxel cannot cancel the spoiled echoes of earlier TRs themselves: their
  // remainder appears as spin noise, which this option removes for spoiled sequences.
  bool ideal_spoiling = false;
};

// Throws kInvalidInput when an ADC sample falls inside an RF pulse (not simulated).
SequenceProgram compile_program(const mri::Sequence& sequence, const CompileOptions& options = {});

}  // namespace mrnav::sim
