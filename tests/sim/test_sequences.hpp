#pragma once
// Hand-made sequences for the engine's physics tests, built directly in the
// sequence model (independent of the builders under test elsewhere).

#include <cmath>
#include <complex>
#include <vector>

#include "core/constants.hpp"
#include "mri/sequence.hpp"

namespace mrnav::testing {

// A hard pulse of `flip_rad` over `duration_s` at `phase_rad`.
inline mri::RfPulse hard_pulse(double flip_rad, double phase_rad = 0.0, double duration_s = 1e-5) {
  mri::RfPulse rf;
  const std::size_t n = static_cast<std::size_t>(std::llround(duration_s / 1e-6));
  rf.amplitude_Hz = flip_rad / (2.0 * kPi * duration_s);
  rf.magnitude.assign(n, 1.0);
  rf.phase_rad.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) rf.t_s.push_back((i + 0.5) * 1e-6);
  rf.raster_s = 1e-6;
  rf.shape_duration_s = duration_s;
  rf.phase_offset_rad = phase_rad;
  return rf;
}

inline mri::Gradient trapezoid(double area_per_m, double flat_s, double rise_s = 1e-4) {
  mri::Gradient g;
  g.kind = mri::Gradient::Kind::kTrapezoid;
  g.rise_s = g.fall_s = rise_s;
  g.flat_s = flat_s;
  g.amplitude_Hz_per_m = area_per_m / (flat_s + rise_s);
  return g;
}

inline mri::Block delay_block(double duration_s) {
  mri::Block b;
  b.duration_s = duration_s;
  return b;
}

inline mri::Block rf_block(const mri::RfPulse& rf) {
  mri::Block b;
  b.rf = rf;
  b.duration_s = rf.duration_s();
  return b;
}

inline mri::Block adc_block(std::size_t samples, double dwell_s, double phase_rad = 0.0) {
  mri::Block b;
  mri::Adc adc;
  adc.num_samples = samples;
  adc.dwell_s = dwell_s;
  adc.phase_offset_rad = phase_rad;
  b.adc = adc;
  b.duration_s = adc.duration_s();
  return b;
}

}  // namespace mrnav::testing
