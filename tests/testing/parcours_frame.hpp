#pragma once
// The navigation frame of the default parcours (examples/scenarios/parcours.json) as a builder's
// parameters, for the tests and benchmarks of the model localiser: coronal 64 x 64 of 5 mm, a 10 mm
// slice centred at y = -8 mm (12 mm above a floating capsule's core at the surface, y = -20 mm),
// GRE TE 5 ms, flip 20 deg, 260 Hz/px, TR 18 ms as the loop plays it (the propulsion lobe after each
// imaging block).

#include "core/constants.hpp"
#include "mri/sequence_builders.hpp"

namespace mrnav::testing {

inline mri::SequenceParams parcours_frame_params() {
  mri::SequenceParams p;
  p.encoding.plane = mri::Plane::kCoronal;
  p.encoding.matrix = {64, 64, 1};
  p.encoding.fov_m = {0.32, 0.32, 0.01};
  p.encoding.slice_thickness_m = 0.01;
  p.encoding.center_m = {0.0, -0.008, 0.0};
  p.te_s = 0.005;
  p.tr_s = 0.018;
  p.flip_rad = 20.0 * kPi / 180.0;
  p.bandwidth_Hz_per_px = 260.0;
  return p;
}

}  // namespace mrnav::testing
