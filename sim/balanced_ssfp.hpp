#pragma once
// The balanced SSFP (bSSFP/TrueFISP) steady state of one spin. Every gradient
// is balanced within a TR, so nothing dephases the spin: its magnetisation
// right after each pulse is the fixed point M+ = R (E P M+ + (1 - E1) z) of
// pulse R, free precession P and relaxation E over one TR. With 0/pi RF phase
// cycling and the ADC following the RF phase, the frame that turns with the
// RF phase adds pi to the precession per TR, which puts the pass band on
// resonance (PHYSICS.md "bSSFP off resonance", theta = 2 pi f TR + pi). The
// off-resonance dependence is what bands a bSSFP image around a magnetic
// object. Relaxation during the pulse is neglected; the pulse rotation
// includes the precession over it, so the free interval is TR less its length.

#include <complex>

#include "sim/rotation.hpp"

namespace mrnav::sim {

struct BalancedSsfp {
  Rotation pulse = identity_rotation();  // the excitation at RF phase 0, for this spin's off-resonance
  double pulse_duration_s = 0.0;
  double tr_s = 0.0, te_s = 0.0;  // TE from the pulse centre (the builders' TR/2)
  bool alternating = true;        // 0/pi phase cycling, ADC phase following the RF
};

// Mx + i My at TE in the steady state for M0 = 1, a spin f_Hz off resonance (Mxy ~ exp(-i 2 pi f t)).
std::complex<double> balanced_ssfp_echo(const BalancedSsfp& s, double t1_s, double t2_s, double f_Hz);

}  // namespace mrnav::sim
