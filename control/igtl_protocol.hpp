#pragma once
// mrnav's scanner protocol over OpenIGTLink (docs/network.md): which device names
// and messages the navigation loop (client) and a scanner or scanner bridge
// (server) exchange, and the JSON carried by STRING/COMMAND messages.
//   client -> server  STRING or COMMAND, device/command name = the command, text = JSON:
//     START {"imaging": {...}}            the sequence (navigator "imaging" keys: mm, ms, deg)
//     ACQUIRE {"propulsion_per_tr": W|null, "plane": n?} one frame now (on scan plane n, else PLANE_0
//                                          if set), the lobe W played after every TR
//     PROJECT {"protocol": P, "axis": [x, y, z], "center_mm": [x, y, z], "propulsion": W|null}
//                                          one 1D projection now (mri/projection.hpp; P the scenario's
//                                          "tracking" protocol keys, axis and centre LPS), then the lobe W
//     PROPULSION W                         play W now (propulsion without imaging)
//     DUTY_CYCLE {"duty_cycle": d}         the duty cycle the loop runs at (for the scanner's log)
//     STOP {}                              end of the session
//   W = {"time_ms": [...], "gradient_mT_per_m": [[x, y, z], ...]} (piecewise linear, LPS axes)
//     or {"gradient_mT_per_m": [x, y, z], "duration_ms": D, "ramp_ms": R} (a trapezoid, R default 0)
//   client -> server  TRANSFORM PLANE_0..2 (a scan plane: control/igtl_plane.hpp; START clears them),
//                     POINT "Capsule" (the estimates), TRAJ "Track"
//   server -> client  for ACQUIRE: STRING "FrameTiming" {"index", "start_s", "end_s", "k_center_s",
//     "arrival_s", "repetition_s"} (scanner clock), IMAGE "Frame", POINT "GroundTruth" (emulator only);
//     for PROJECT: STRING "Projection" {"index", "start_s", "k_center_s", "end_s", "arrival_s", "axis",
//     "center_mm" (LPS), "re": [...], "im": [...] (the complex profile, sample n at center + (n - N/2) h axis)},
//     POINT "GroundTruth" (emulator only: at the projection's echo); START's ACK says "projections": true
//     when the scanner plays them;
//     for every command: STRING "ACK" {"command", "id", "ok", "time_s", "error"?, ...} (an ACK over 65535
//     bytes travels as COMMAND "ACK" on device "ACK"); "id" echoes the command's "id" (stale replies are skipped).
// Gradients on the wire are in mT/m along LPS axes like the loop (the scanner's physical axes);
// positions in POINT/TRAJ/TRANSFORM/IMAGE are RAS mm as OpenIGTLink defines.

#include <string>

#include "core/json.hpp"
#include "mri/scanner.hpp"

namespace mrnav::control::igtl {

namespace device {
inline constexpr const char* kFrame = "Frame";
inline constexpr const char* kFrameTiming = "FrameTiming";
inline constexpr const char* kProjection = "Projection";
inline constexpr const char* kGroundTruth = "GroundTruth";
inline constexpr const char* kAck = "ACK";
inline constexpr const char* kCapsule = "Capsule";
inline constexpr const char* kTrack = "Track";
}  // namespace device

inline constexpr std::size_t kMaxBreakpoints = 100000;

json::Json waveform_to_json(const mri::GradientWaveform& w);
// Strict; checks sizes, increasing times from 0, finite values, at most kMaxBreakpoints.
mri::GradientWaveform waveform_from_json(const json::Json& j, const std::string& where);

// A projection's samples on the wire: at most this many (mri::validate_projection_protocol's bound).
inline constexpr std::size_t kMaxProjectionSamples = 4096;

// The required [x, y, z] at `key`, times `scale`, finite (kInvalidInput naming "<where>.<key>").
Eigen::Vector3d read_vec3(json::ObjectReader& r, const char* key, double scale, const std::string& where);

json::Json projection_to_json(const mri::AcquiredProjection& p);
// Strict; checks the sample count, finite values and a unit axis.
mri::AcquiredProjection projection_from_json(const json::Json& j, const std::string& where);

json::Json frame_timing_to_json(const mri::AcquiredFrame& f);
void frame_timing_from_json(const json::Json& j, mri::AcquiredFrame& f, const std::string& where);

}  // namespace mrnav::control::igtl
