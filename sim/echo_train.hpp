#pragma once
// The echoes of a CPMG echo train (SSFSE/HASTE, thesis 6.3.1 "real-time
// SSFSE") for one spin, by the extended phase graph (Hennig 1988; Weigel,
// JMRI 41:266, 2015): the magnetisation of a voxel whose spins the equal
// crusher/readout moment of every half echo interval dephases by whole cycles
// is kept as its Fourier states F+_k, F-_k, Z_k, so every coherence pathway
// (echo, stimulated echoes, the FIDs of imperfect refocusing) is counted and
// the ones that never refocus cancel, as they do over the spins of a slab in
// the exact engine. Pulses are exact rotations (sim/rotation.hpp) about their
// effective field, so a spin far off resonance near an object sees the hard
// pulse's real flip and phase; relaxation during the pulses is neglected.

#include <complex>
#include <cstddef>
#include <vector>

#include "sim/rotation.hpp"

namespace mrnav::sim {

struct EchoTrain {
  Rotation excitation = identity_rotation();  // acts on equilibrium +z at t = 0 (its centre)
  Rotation refocusing = identity_rotation();  // every refocusing pulse, centred at (n + 1/2) ESP
  double excitation_duration_s = 0.0;         // the rotations include the precession over the pulses,
  double refocusing_duration_s = 0.0;         // so the free intervals are shorter by half of each
  double echo_spacing_s = 0.0;
  std::size_t echoes = 0;
};

// Mx + i My of echo n (n = 0 .. echoes-1, at (n + 1) ESP) for M0 = 1, a spin f_Hz off resonance
// (Mxy ~ exp(-i 2 pi f t)), from equilibrium.
std::vector<std::complex<double>> cpmg_echoes(const EchoTrain& train, double t1_s, double t2_s, double f_Hz);

}  // namespace mrnav::sim
