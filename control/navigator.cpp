#include "control/navigator.hpp"

#include <chrono>
#include <exception>
#include <optional>
#include <string>

#include "control/scheduler.hpp"
#include "control/waypoint_follower.hpp"
#include "core/wall_clock.hpp"

namespace mrnav::control {
namespace {

using Clock = std::chrono::steady_clock;


// The capsule detection nearest each expected start (each used once); none when the target is not seen.
std::optional<std::vector<Eigen::Vector3d>> starting_positions(const std::vector<Eigen::Vector3d>& expected_m,
                                                               const std::vector<Eigen::Vector3d>& detections_m,
                                                               std::size_t target, double radius_m) {
  std::vector<Eigen::Vector3d> start = expected_m;
  std::vector<bool> used(detections_m.size(), false);
  for (std::size_t i = 0; i < expected_m.size(); ++i) {
    int best = -1;
    double best_d = radius_m;
    for (std::size_t j = 0; j < detections_m.size(); ++j) {
      const double d = (detections_m[j] - expected_m[i]).norm();
      if (!used[j] && d <= best_d) {
        best_d = d;
        best = static_cast<int>(j);
      }
    }
    if (best >= 0) {
      used[static_cast<std::size_t>(best)] = true;
      start[i] = detections_m[static_cast<std::size_t>(best)];
    } else if (i == target) {
      return std::nullopt;
    }
  }
  return start;
}

}  // namespace

Navigator::Navigator(NavigatorConfig config) : config_(std::move(config)) { validate_navigator_config(config_, "navigator"); }

RunRecord Navigator::run(mri::Scanner& scanner, const Localize& localize, const Observer& observer) const {
  const NavigatorConfig& c = config_;
  const Scheduler scheduler(c.imaging, parse_scheduling(c.scheduling), c.duty_cycle, c.limits);
  const CycleTiming& timing = scheduler.timing();
  const bool interleaved = scheduler.scheduling() == Scheduling::kInterleaved;
  GradientLimiter limiter(c.limits);
  MultiTracker tracker(c.tracker);
  std::vector<Eigen::Vector3d> waypoints = c.waypoints_m;
  if (c.loop_back_to_start) waypoints.push_back(c.expected_start_m[c.target]);
  WaypointFollower follower(waypoints, c.acceptance_radius_m, c.controlled_axes);
  PiController pi(c.gains, c.controlled_axes, c.limits.max_amplitude_T_per_m, c.feedforward_T_per_m);
  const Watchdog watchdog(c.watchdog, c.limits);

  RunRecord run;
  const double run_start_s = scanner.time_s();
  bool tracking = false;      // tracks initialised
  bool zero_next = true;      // the first frame is acquired without propulsion
  Eigen::Vector3d command = Eigen::Vector3d::Zero();
  double last_control_s = run_start_s;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  // Guards a scanner whose clock does not advance (every acquire failing without time passing).
  const std::size_t max_cycles = static_cast<std::size_t>(c.max_time_s / timing.cycle_s) * 4 + 16;

  for (std::size_t cycle = 0; cycle < max_cycles && scanner.time_s() - run_start_s < c.max_time_s; ++cycle) {
    if (const std::string why = scanner.gone(); !why.empty()) {  // the last cycle already played zero propulsion
      run.events.push_back({scanner.time_s(), "scanner_lost", why});
      run.ended_by = "scanner lost";
      break;
    }
    CycleRecord rec;
    rec.cycle = cycle;
    rec.start_s = scanner.time_s();
    std::vector<Event> guard_events;
    auto checked = [&](const LimitedGradient& g) {
      // Impossible by construction; checked anyway so a broken limiter cannot push the capsule.
      const mri::GradientWaveform w = g.waveform();
      if (const auto why = limit_violation(w, c.limits)) {
        guard_events.push_back({scanner.time_s(), "command_outside_limits", *why});
        return false;
      }
      return true;
    };

    // Acquire.
    auto t0 = Clock::now();
    mri::ImagingRequest request = c.imaging;
    if (interleaved) {
      const LimitedGradient g = scheduler.shape(limiter, zero_next ? zero : command, rec.start_s);
      request = scheduler.request(g);
      rec.command_T_per_m = g.amplitude_T_per_m();
      if (!checked(g)) {
        request.propulsion_per_tr = mri::GradientWaveform::trapezoid(zero, g.ramp_s(), g.flat_s());
        rec.command_T_per_m = zero;
      }
    }
    std::optional<mri::AcquiredFrame> frame;
    std::string missing;
    try {
      frame = scanner.acquire(request);
    } catch (const std::exception& e) {
      missing = std::string("acquire failed: ") + e.what();
    }
    if (!frame && scanner.time_s() <= rec.start_s) scanner.apply(mri::GradientWaveform::zero(timing.frame_s));
    rec.wall.acquire_s = seconds_since(t0);

    // Localise.
    t0 = Clock::now();
    std::optional<std::string> localizer_error;
    if (frame) {
      rec.k_center_s = frame->k_center_s;
      rec.arrival_s = frame->arrival_s;
      try {
        for (const mri::CapsuleDetection& d : localize(frame->image))
          if (d.object_class == "capsule") {
            rec.detections_m.push_back(d.centroid_patient_m);
            rec.capsules.push_back(d);
          }
      } catch (const std::exception& e) {
        localizer_error = std::string("localiser threw: ") + e.what();
      }
    }
    rec.wall.localize_s = seconds_since(t0);

    // Track.
    t0 = Clock::now();
    const double t_track = frame ? frame->k_center_s : scanner.time_s();
    if (!tracking) {
      if (frame && !localizer_error) {
        if (auto start = starting_positions(c.expected_start_m, rec.detections_m, c.target, c.tracker.reacquire_radius_m)) {
          tracker.initialise(*start, t_track);
          tracking = true;
        }
      }
    } else {
      tracker.update(t_track, rec.detections_m);
    }
    rec.tracks = tracker.tracks();
    const bool target_lost = !tracking || tracker.tracks()[c.target].status == TrackStatus::kLost;
    rec.wall.track_s = seconds_since(t0);

    // Waypoint, control, watchdog.
    t0 = Clock::now();
    if (!target_lost && tracker.tracks()[c.target].status == TrackStatus::kTracking) {
      while (!follower.done() && follower.advance(tracker.tracks()[c.target].position_m())) run.lap_time_s = t_track - run_start_s;
    }
    rec.waypoint_index = follower.index();
    const double now_s = scanner.time_s();
    const double actuation_mid_s = now_s + (interleaved ? timing.frame_s : timing.propulsion_block_s) / 2.0;
    if (tracking && !follower.done()) {
      const Eigen::Vector3d estimate = tracker.predict(actuation_mid_s)[c.target].position_m();
      command = pi.update(follower.current() - estimate, now_s - last_control_s);
    }
    last_control_s = now_s;
    CycleObservation observation;
    observation.time_s = now_s;
    observation.target_lost = target_lost;
    observation.frame_timing = frame;
    observation.missing_detail = missing;
    observation.localizer_error = localizer_error;
    WatchdogVerdict verdict = watchdog.check(observation);
    zero_next = verdict.zero_propulsion;
    if (zero_next) {  // the integrator does not carry a stale error through a fault
      pi.reset();
      command = zero;
    }
    if (!interleaved && !follower.done()) {
      const LimitedGradient g = scheduler.shape(limiter, zero_next ? zero : command, scanner.time_s());
      const bool ok = checked(g);
      rec.command_T_per_m = ok ? g.amplitude_T_per_m() : zero;
      scanner.apply(ok ? *scheduler.block(g) : mri::GradientWaveform::zero(g.lobe_s()));
    }
    rec.wall.control_s = seconds_since(t0);

    if (!guard_events.empty()) zero_next = true;
    rec.events = std::move(guard_events);
    rec.events.insert(rec.events.end(), verdict.events.begin(), verdict.events.end());
    rec.end_s = scanner.time_s();
    rec.duty_cycle = limiter.duty_used(rec.end_s);
    run.events.insert(run.events.end(), rec.events.begin(), rec.events.end());
    if (observer && frame) observer(rec, *frame);
    run.cycles.push_back(std::move(rec));
    if (follower.done()) {
      run.completed = true;
      run.ended_by = "completed";
      break;
    }
  }
  run.waypoints_reached = follower.reached();
  return run;
}

}  // namespace mrnav::control
