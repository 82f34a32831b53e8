#pragma once
// mrnav's scanner protocol over OpenIGTLink (docs/network.md): which device names
// and messages the navigation loop (client) and a scanner or scanner bridge
// (server) exchange, and the JSON carried by STRING/COMMAND messages.
//   client -> server  STRING or COMMAND, device/command name = the command, text = JSON:
//     START {"imaging": {...}}            the sequence (navigator "imaging" keys: mm, ms, deg)
//     ACQUIRE {"propulsion_per_tr": W|null, "plane": n?} one frame now (on scan plane n, else PLANE_0
//                                          if set), the lobe W played after every TR
//     PROPULSION W                         play W now (propulsion without imaging)
//     DUTY_CYCLE {"duty_cycle": d}         the duty cycle the loop runs at (for the scanner's log)
//     STOP {}                              end of the session
//   W = {"time_ms": [...], "gradient_mT_per_m": [[x, y, z], ...]} (piecewise linear, LPS axes)
//     or {"gradient_mT_per_m": [x, y, z], "duration_ms": D, "ramp_ms": R} (a trapezoid, R default 0)
//   client -> server  TRANSFORM PLANE_0..2 (a scan plane: control/igtl_plane.hpp; START clears them),
//                     POINT "Capsule" (the estimates), TRAJ "Track"
//   server -> client  for ACQUIRE: STRING "FrameTiming" {"index", "start_s", "end_s", "k_center_s",
//     "arrival_s", "repetition_s"} (scanner clock), IMAGE "Frame", POINT "GroundTruth" (emulator only);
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
inline constexpr const char* kGroundTruth = "GroundTruth";
inline constexpr const char* kAck = "ACK";
inline constexpr const char* kCapsule = "Capsule";
inline constexpr const char* kTrack = "Track";
}  // namespace device

inline constexpr std::size_t kMaxBreakpoints = 100000;

json::Json waveform_to_json(const mri::GradientWaveform& w);
// Strict; checks sizes, increasing times from 0, finite values, at most kMaxBreakpoints.
mri::GradientWaveform waveform_from_json(const json::Json& j, const std::string& where);

json::Json frame_timing_to_json(const mri::AcquiredFrame& f);
void frame_timing_from_json(const json::Json& j, mri::AcquiredFrame& f, const std::string& where);

}  // namespace mrnav::control::igtl
