#pragma once
// The independent path: SUNDIALS CVODE integrates the full Bloch equation
//   dM/dt = M x Omega - (Mx R2, My R2, (Mz - M0) R1),  Omega = 2 pi (B1x, B1y, df(t))
// through the same compiled program, step by step with tight tolerances. It is
// slow (for tests and cross-checks of the closed-form engine, not for images).

#include "mri/raw_data.hpp"
#include "sim/sequence_program.hpp"
#include "sim/spin_set.hpp"

namespace mrnav::sim {

struct OdeOptions {
  double rtol = 1e-10;
  double atol = 1e-12;
};

// Shaped pulses are integrated sample by sample from `program.pulses` (no table).
mri::RawData simulate_ode(const SequenceProgram& program, const SpinSet& spins, const OdeOptions& options = {});

}  // namespace mrnav::sim
