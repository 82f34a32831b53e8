#pragma once
// The closed-loop runner (thesis 6.3.4, figure 6.12): every cycle
//   acquire (interleaved: the current limited command played as the lobe after
//   every TR; block-wise: the frame, then the propulsion block) -> localise ->
//   track at the frame's k-space centre time -> advance the waypoint -> PI on
//   (waypoint - estimate predicted to the middle of the next actuation: the next
//   frame when interleaved, the block when block-wise) -> limiter -> watchdog
//   (any fault: zero propulsion for the next actuation) -> record.
// The first frame is acquired without propulsion; the tracks start at the
// capsule detections nearest expected_start_m (the run waits, without
// propulsion, until the target is seen). The run stops when every waypoint is
// reached (completed) or at max_time_s of scanner time.

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "control/navigator_config.hpp"
#include "core/volume.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/scanner.hpp"

namespace mrnav::control {

// What a projection fitter finds (control/projection_tracking.hpp): the target's place along the
// projection's axis.
struct ProjectionMeasurement {
  double position_m = 0.0;     // axis . p, patient
  double uncertainty_m = 0.0;  // 1 sigma, the fit's own
  double residual = 0.0;       // RMS residual / peak of the fitted model
  double explained = 0.0;      // fraction of the projection's variance the model explains
  double significance = 0.0;   // the fitted lobes' amplitude over its standard error
};

struct ProjectionRecord {
  std::size_t index = 0;  // in the run
  std::size_t axis = 0;   // 0 x, 1 y, 2 z
  double start_s = 0.0, k_center_s = 0.0, end_s = 0.0;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // where it was aimed: the target predicted to its echo
  std::optional<ProjectionMeasurement> measurement;    // none: it failed or the fitter found nothing
  double sigma_m = 0.0;        // the measurement noise the tracker was given (fit and floor)
  bool used = false;           // corrected the track (gated, explained enough)
  double innovation_m = 0.0;   // measured - predicted along the axis
  Eigen::Vector3d estimate_m = Eigen::Vector3d::Zero();  // the target's track after it
  Eigen::Vector3d command_T_per_m = Eigen::Vector3d::Zero();  // its lobe
  std::string failure;         // why there is no measurement
  double fit_wall_s = 0.0;
};

struct CycleRecord {
  std::size_t cycle = 0;
  double start_s = 0.0, end_s = 0.0;        // scanner clock, the whole cycle (frame and block)
  double k_center_s = 0.0, arrival_s = 0.0;  // of the frame (0 when it is missing)
  std::vector<Eigen::Vector3d> detections_m;  // capsule detections only
  std::vector<mri::CapsuleDetection> capsules;  // the same detections as the localiser gave them (fit, uncertainty)
  std::vector<Track> tracks;                  // after the update, at k_center_s
  std::size_t waypoint_index = 0;             // current waypoint after this cycle's acceptance
  Eigen::Vector3d command_T_per_m = Eigen::Vector3d::Zero();  // lobe amplitude played in this cycle
  double duty_cycle = 0.0;                    // over the sliding window, at the end of the cycle
  std::vector<Event> events;
  std::vector<ProjectionRecord> projections;  // played after the frame, in order
  struct {
    double acquire_s = 0.0, localize_s = 0.0, track_s = 0.0, control_s = 0.0;
  } wall;  // steady_clock seconds per stage
};

struct RunRecord {
  std::vector<CycleRecord> cycles;
  std::vector<Event> events;
  bool completed = false;
  std::size_t waypoints_reached = 0;
  double lap_time_s = 0.0;  // from the run start to the last acceptance (to the last one so far if not completed)
  // "completed" | "max_time_s" (the time ran out) | "scanner lost" (Scanner::gone(), why in the
  // last event, kind "scanner_lost"; `navigate` says "interrupted" when a signal ended it)
  std::string ended_by = "max_time_s";
};

// What the loop knows of a frame before it is localised: the target's velocity from its track, for
// a localiser that fits the motion during the frame (zero, and tracking false, until the tracks start).
struct FrameExpectation {
  bool tracking = false;
  Eigen::Vector3d target_velocity_m_per_s = Eigen::Vector3d::Zero();
};

class Navigator {
 public:
  // Validates the configuration (validate_navigator_config, where "navigator"): nothing runs on bad input.
  explicit Navigator(NavigatorConfig config);
  const NavigatorConfig& config() const { return config_; }

  using Localize = std::function<std::vector<mri::CapsuleDetection>(const Volume<float>&, const FrameExpectation&)>;
  // The target's place along a projection (its axis and centre in the record); nullopt when not found.
  using LocateProjection = std::function<std::optional<ProjectionMeasurement>(const mri::AcquiredProjection&)>;
  using Observer = std::function<void(const CycleRecord&, const mri::AcquiredFrame&)>;
  // Runs the loop against the scanner. Exceptions from acquire and localize are faults (watchdog
  // events), not errors; the observer sees every cycle that has a frame. With projection tracking
  // configured, a scanner that does not play projections or no `locate_projection` is refused
  // (kInvalidInput naming "tracking.projections_per_frame") before anything is played; a projection
  // that fails is an event ("projection_failed") and the next frame plays no propulsion.
  RunRecord run(mri::Scanner& scanner, const Localize& localize, const Observer& observer = {}) const;
  RunRecord run(mri::Scanner& scanner, const Localize& localize, const LocateProjection& locate_projection,
                const Observer& observer = {}) const;

 private:
  NavigatorConfig config_;
};

}  // namespace mrnav::control
