#pragma once
// Cartesian sequence builders with named parameters and scanner limits:
// spoiled GRE/FLASH (2D and 3D, RF spoiling), 2D spin echo, single-shot fast
// spin echo (SSFSE/HASTE-like, CPMG), bSSFP/TRUFI (2D and 3D). Each returns
// the Sequence (Pulseq model, so it can be written with write_pulseq and run
// on scanners or other simulators) and its Encoding.
//
// Conventions every builder keeps (the reconstruction relies on them):
// - Logical read/phase/slice gradients go on the physical axes of
//   plane_axes(encoding.plane); the readout runs along +read with a positive gradient.
// - Sample i of a readout of N has kx = (i - N/2) / fov_read, line j has
//   ky = (j - Ny/2) / fov_phase and partition p kz = (p - Nz/2) / fov_slab, with
//   k = gamma_bar * integral of G since the excitation (sign flipped at each
//   refocusing pulse). Every ADC block carries LABELSET LIN = j (and PAR = p in 3D).
// - TE is from the excitation's RF centre (RfPulse::center_s) to the k = 0 sample;
//   TR between successive excitations. Times are on the 10 us block raster; the
//   TE and TR actually built are returned (requests are rounded to 10 us, SE to 20 us).
// - Excitation use 'e', refocusing use 'r'; sinc pulses (time-bandwidth 4, Hamming
//   window) on a slice-select trapezoid with its refocusing lobe, or hard pulses.
// Bad parameters and limit violations throw mrnav::Error(kInvalidInput) naming
// the parameter ("te_s: 1.2 ms is below the minimum 2.35 ms for ...").

#include <cstddef>
#include <string>

#include "mri/encoding.hpp"
#include "mri/sequence.hpp"

namespace mrnav::mri {

struct GradientLimits {
  double max_amplitude_T_per_m = 40e-3;
  double max_slew_T_per_m_per_s = 150.0;
};

// Throws mrnav::Error(kInvalidInput) naming the block and axis where a gradient exceeds the
// amplitude or slew limit (slew between breakpoints, and jumps across block boundaries).
void check_gradient_limits(const Sequence& sequence, const GradientLimits& limits);

enum class RfShape { kSinc, kHard };
enum class PhaseOrder { kLinear, kCentric };  // SSFSE echo order: k-space centre mid-train or first

struct SequenceParams {
  // Plane, matrix {read, phase, partitions (>1: 3D, GRE and bSSFP)}, fov_m {read, phase, slab},
  // slice_thickness_m (2D slice), center_m (only its slice component is used: an RF offset).
  Encoding encoding;
  double te_s = 0.0;  // 0: the minimum. SSFSE: effective TE (echo of the k-space centre line). bSSFP: TR/2 only
  double tr_s = 0.0;  // 0: the minimum. SSFSE: duration of the single shot
  double flip_rad = 0.0;          // 0: 15 deg GRE, 40 deg bSSFP, 90 deg SE/SSFSE
  double refocus_flip_rad = 0.0;  // SE, SSFSE; 0: 180 deg
  double bandwidth_Hz_per_px = 260.0;  // receiver bandwidth per pixel along the readout
  RfShape rf_shape = RfShape::kSinc;
  double rf_duration_s = 2e-3;       // excitation pulse
  double refocus_duration_s = 2e-3;  // SE, SSFSE refocusing pulse
  double time_bandwidth = 4.0;       // sinc pulses
  bool rf_spoiling = true;           // GRE: 117 deg quadratic phase increment, ADC phase following
  std::size_t dummy_scans = 0;       // GRE, bSSFP: TRs played without ADC before the first line
  PhaseOrder phase_order = PhaseOrder::kLinear;  // SSFSE
  GradientLimits limits;
};

struct BuiltSequence {
  Sequence sequence;
  Encoding encoding;
  double te_s = 0.0, tr_s = 0.0;        // as built
  double bandwidth_Hz_per_px = 0.0;     // as built (the ADC dwell is on a 0.2 us grid)
  double echo_spacing_s = 0.0;          // SSFSE
  double flip_rad = 0.0;                // the excitation as played (a default when params gave 0)
  std::size_t echo_train_length = 1;    // echoes per excitation: SSFSE's phase lines, else 1
  std::string sequence_variant;         // DICOM SequenceVariant: "SP" spoiled GRE, "SS" bSSFP, "SK" SSFSE, "NONE" SE
};

BuiltSequence build_gre(const SequenceParams& params);          // 2D or 3D spoiled GRE/FLASH
BuiltSequence build_spin_echo(const SequenceParams& params);    // 2D, one echo per TR
BuiltSequence build_ssfse(const SequenceParams& params);        // 2D single-shot FSE, one line per echo
BuiltSequence build_bssfp(const SequenceParams& params);        // 2D or 3D balanced SSFP, alpha/2 prep

// By the name of a row of sequence_kinds() (mri/sequence_kind.hpp: "gre" | "se" | "ssfse" | "bssfp");
// throws kInvalidInput naming the choices.
BuiltSequence build_sequence(const std::string& name, const SequenceParams& params);

}  // namespace mrnav::mri
