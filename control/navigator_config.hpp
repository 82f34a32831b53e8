#pragma once
// What the closed-loop runner needs, as one plain struct with
// defaults, and its JSON form. SI inside; the JSON keys carry mm, ms and mT/m
// (STYLE.md), converted here and nowhere else:
//   {"imaging": {"sequence": "gre", "plane": "coronal", "matrix": [64, 64], "fov_mm": [300, 300, 10],
//                "center_mm": [0, 0, 0], "slice_thickness_mm": 10, "te_ms": 0, "tr_ms": 0, "flip_deg": 15,
//                "bandwidth_hz_per_px": 260, "dummy_scans": 0, "rf": "sinc",
//                "max_gradient_mT_per_m": 40, "max_slew_T_per_m_per_s": 150},
//    "scheduling": "interleaved" | "blockwise", "duty_cycle": 0.5,
//    "limits": {"max_gradient_mT_per_m": 20, "max_slew_T_per_m_per_s": 100, "max_duty_cycle": 0.5, "duty_window_s": 10},
//    "gains": {"kp_mT_per_m_per_mm": 0.5, "ki_mT_per_m_per_mm_s": 0.02},
//    "controlled_axes": ["x", "z"], "feedforward_mT_per_m": [0, 0, 0],
//    "waypoints_mm": [[x, y, z], ...], "acceptance_radius_mm": 10, "loop_back_to_start": false,
//    "waypoint_passing": "stop" | "fly_by",
//    "tracker": {"accel_sigma_mm_per_s2_per_rtHz": 2, "measurement_sigma_mm": 2 | [x, y, z],
//                "initial_velocity_sigma_mm_per_s": 10, "gate_chi2": 16.27, "lost_after_misses": 5,
//                "reacquire_radius_mm": 30},
//    "watchdog": {"late_tolerance_ms": 50},
//    "expected_start_mm": [[x, y, z], ...], "target": 0, "max_time_s": 120}
// Only "waypoints_mm" and "expected_start_mm" are required (te_ms/tr_ms 0: the minimum).

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "control/gradient_limiter.hpp"
#include "control/kalman_tracker.hpp"
#include "control/pi_controller.hpp"
#include "control/projection_tracking.hpp"
#include "control/watchdog.hpp"
#include "core/json.hpp"
#include "mri/scanner.hpp"

namespace mrnav::control {

struct NavigatorConfig {
  mri::ImagingRequest imaging = default_imaging();
  std::string scheduling = "interleaved";  // "interleaved" | "blockwise"
  double duty_cycle = 0.5;                 // fraction of the cycle spent propelling, (0, 1)
  PropulsionLimits limits;
  PiGains gains;
  std::array<bool, 3> controlled_axes{true, false, true};  // x and z: the coronal plane
  Eigen::Vector3d feedforward_T_per_m = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> waypoints_m;
  double acceptance_radius_m = 0.01;
  bool loop_back_to_start = false;  // the target's expected start is appended as the last waypoint
  std::string waypoint_passing = "stop";  // "stop" | "fly_by" (control/waypoint_follower.hpp)
  TrackerOptions tracker;
  ProjectionTracking tracking;  // projections between frames; its JSON is the scenario's "tracking" object
  WatchdogOptions watchdog;
  std::vector<Eigen::Vector3d> expected_start_m;  // one per capsule
  std::size_t target = 0;                         // which capsule is steered
  double max_time_s = 120.0;                      // of scanner time

  // Coronal GRE, 64 x 64 over 300 mm (the 30 cm box of thesis 6.3.4), 10 mm slice, TE/TR minimum, 15 deg.
  static mri::ImagingRequest default_imaging();
};

// Throws mrnav::Error(kInvalidInput) naming the JSON key ("<where>.gains.kp_mT_per_m_per_mm: ...")
// for gains or limits out of range, no waypoint, a duty cycle outside (0, 1), a target without an
// expected start and the like.
void validate_navigator_config(const NavigatorConfig& config, const std::string& where);

// Strict (unknown keys are errors, named with `where`), validated.
NavigatorConfig read_navigator_config(const json::Json& object, const std::string& where);
json::Json navigator_config_to_json(const NavigatorConfig& config);
// The "imaging" object alone (its keys as above; the per-TR propulsion lobe is not part of it): what a
// network scanner is told to play (control/igtl_protocol.hpp).
mri::ImagingRequest read_imaging_request(const json::Json& object, const std::string& where);
json::Json imaging_request_to_json(const mri::ImagingRequest& request);

}  // namespace mrnav::control
