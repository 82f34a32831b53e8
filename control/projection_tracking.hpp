#pragma once
// Projection tracking between frames (MS-SET, Felfoul, Martel et al.): after
// each frame the loop plays `projections_per_frame` off-resonance-selective 1D
// projections (mri/projection.hpp), cycling through `axes`, each centred on
// the target's predicted position and followed by its propulsion lobe at the
// loop's duty cycle. Each projection gives the target's position along its
// axis (the fitter the caller wires: sim::ProjectionTemplate in mrnav), which
// corrects the target's Kalman track along that axis alone, and the PI runs
// again: the controller runs at the projection rate. The scenario's
// "tracking" object (docs/navigation.md), SI inside, mm/ms/deg in JSON:
//   {"projections_per_frame": 12, "axes": ["x", "z"], "excitation": "off_resonance", "samples": 128, "fov_mm": 320,
//    "bandwidth_hz_per_px": 250, "offset_hz": 2500, "pulse_ms": 4, "time_bandwidth": 4,
//    "flip_deg": 30, "te_ms": 4.5, "tr_ms": 10, "sigma_floor_mm": 0.5, "gate_chi2": 10.83,
//    "min_significance": 6, "search_mm": 15, "projections_at_gates": 0}
// projections_per_frame 0 (the default): frames only. projections_at_gates N: up to N more after a
// frame while a fly-by gate lies on the course the next frame would carry the capsule (the corner
// is then turned at the projection rate, not at the frame's end).

#include <cstddef>
#include <string>
#include <vector>

#include "core/json.hpp"
#include "mri/projection.hpp"

namespace mrnav::control {

struct ProjectionTracking {
  std::size_t projections_per_frame = 0;
  std::vector<std::size_t> axes;  // 0 x, 1 y, 2 z, played in this order; empty: the controlled axes
  mri::ProjectionProtocol protocol;
  // Added in quadrature to a fit's own (noise-only) uncertainty: what the model does not know (the
  // phantom's field between field-map points, the motion during the readout).
  double sigma_floor_m = 0.5e-3;
  double gate_chi2 = 10.83;     // Mahalanobis^2 of the 1D innovation: chi-square, 1 dof, p = 0.999
  // A fix whose lobes' amplitude is less than this many standard errors measures nothing. On noise
  // alone the best of the shifts within +-15 mm reaches a median of 2.8; at 5, 1 % of the parcours'
  // projections at SNR 40 passed (where the lobes are buried: mostly false, 4-27 mm off); at 6 none.
  double min_significance = 6.0;
  double search_m = 15e-3;      // the fit looks this far either side of the predicted position
  std::size_t projections_at_gates = 0;  // more projections while a fly-by gate is within the next frame's course

  bool enabled() const { return projections_per_frame > 0; }
};

// Throws mrnav::Error(kInvalidInput) naming "<where>.<key>".
void validate_projection_tracking(const ProjectionTracking& tracking, const std::string& where);
void validate_projection_protocol_keys(const mri::ProjectionProtocol& protocol, const std::string& where);
// The protocol alone, as its keys above (`excitation`, `samples` ... `tr_ms`): what OpenIGTLink's PROJECT carries.
mri::ProjectionProtocol read_projection_protocol(const json::Json& object, const std::string& where);
json::Json projection_protocol_to_json(const mri::ProjectionProtocol& protocol);
ProjectionTracking read_projection_tracking(const json::Json& object, const std::string& where);
json::Json projection_tracking_to_json(const ProjectionTracking& tracking);

}  // namespace mrnav::control
