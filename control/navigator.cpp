#include "control/navigator.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <optional>
#include <string>

#include "control/scheduler.hpp"
#include "control/waypoint_follower.hpp"
#include "core/error.hpp"
#include "core/wall_clock.hpp"

namespace mrnav::control {
namespace {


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

// The most the PI asks for: Gmax, or below it the amplitude whose lobes at the loop's duty cycle
// keep the heating budget (G^2 d <= Gmax^2 d_max), so that a duty cycle above the budget propels
// steadily rather than at Gmax until the limiter cuts whole frames to zero.
double sustained_amplitude_T_per_m(const NavigatorConfig& c) {
  const double gmax = c.limits.max_amplitude_T_per_m;
  return c.duty_cycle <= c.limits.max_duty_cycle ? gmax : gmax * std::sqrt(c.limits.max_duty_cycle / c.duty_cycle);
}

std::vector<Eigen::Vector3d> route(const NavigatorConfig& c) {
  std::vector<Eigen::Vector3d> waypoints = c.waypoints_m;
  if (c.loop_back_to_start) waypoints.push_back(c.expected_start_m[c.target]);
  return waypoints;
}

// One run: the loop's parts and what it carries from cycle to cycle, one method per stage.
class Loop {
 public:
  Loop(const NavigatorConfig& c, mri::Scanner& scanner, const Navigator::Localize& localize,
       const Navigator::LocateProjection& locate_projection, const Navigator::Observer& observer)
      : c_(c),
        scanner_(scanner),
        localize_(localize),
        locate_projection_(locate_projection),
        observer_(observer),
        scheduler_(c.imaging, parse_scheduling(c.scheduling), c.duty_cycle, c.limits),
        timing_(scheduler_.timing()),
        interleaved_(scheduler_.scheduling() == Scheduling::kInterleaved),
        limiter_(c.limits),
        tracker_(c.tracker),
        follower_(route(c), c.acceptance_radius_m, c.controlled_axes, parse_waypoint_passing(c.waypoint_passing)),
        pi_(c.gains, c.controlled_axes, sustained_amplitude_T_per_m(c), c.feedforward_T_per_m),
        watchdog_(c.watchdog, c.limits),
        run_start_s_(scanner.time_s()),
        last_control_s_(run_start_s_) {
    if (c.tracking.enabled()) projection_timing_ = scheduler_.projection_timing(c.tracking.protocol);
    for (std::size_t a = 0; a < 3; ++a)
      if (c.controlled_axes[a]) controlled_.push_back(a);
  }

  RunRecord run() {
    // Guards a scanner whose clock does not advance (every acquire failing without time passing).
    const std::size_t max_cycles = static_cast<std::size_t>(c_.max_time_s / timing_.cycle_s) * 4 + 16;
    for (std::size_t cycle = 0; cycle < max_cycles && scanner_.time_s() - run_start_s_ < c_.max_time_s; ++cycle) {
      if (const std::string why = scanner_.gone(); !why.empty()) {  // the last cycle already played zero propulsion
        run_.events.push_back({scanner_.time_s(), "scanner_lost", why});
        run_.ended_by = "scanner lost";
        break;
      }
      if (one_cycle(cycle)) {
        run_.completed = true;
        run_.ended_by = "completed";
        break;
      }
    }
    run_.waypoints_reached = follower_.reached();
    return std::move(run_);
  }

 private:
  // True when the route is done.
  bool one_cycle(std::size_t cycle) {
    CycleRecord rec;
    rec.cycle = cycle;
    rec.start_s = scanner_.time_s();
    guard_events_.clear();
    auto t0 = WallClock::now();
    std::string missing;
    const std::optional<mri::AcquiredFrame> frame = acquire(rec, missing);
    rec.wall.acquire_s = seconds_since(t0);
    t0 = WallClock::now();
    const std::optional<std::string> localizer_error = localise(frame, rec);
    rec.wall.localize_s = seconds_since(t0);
    t0 = WallClock::now();
    const double t_track = frame ? frame->k_center_s : scanner_.time_s();
    const bool target_lost = track(frame.has_value() && !localizer_error, t_track, rec);
    rec.wall.track_s = seconds_since(t0);
    t0 = WallClock::now();
    WatchdogVerdict verdict = control(frame, missing, localizer_error, target_lost, t_track, rec);
    rec.wall.control_s = seconds_since(t0);
    if (projection_timing_ && tracking_ && !follower_.done() && tracker_.tracks()[c_.target].status != TrackStatus::kLost)
      project(rec);

    if (!guard_events_.empty()) zero_next_ = true;
    rec.events = std::move(guard_events_);
    rec.events.insert(rec.events.end(), verdict.events.begin(), verdict.events.end());
    rec.end_s = scanner_.time_s();
    rec.duty_cycle = limiter_.duty_used(rec.end_s);
    run_.events.insert(run_.events.end(), rec.events.begin(), rec.events.end());
    if (observer_ && frame) observer_(rec, *frame);
    run_.cycles.push_back(std::move(rec));
    return follower_.done();
  }

  // Impossible by construction; checked anyway so a broken limiter cannot push the capsule.
  bool checked(const LimitedGradient& g) {
    const mri::GradientWaveform w = g.waveform();
    if (const auto why = limit_violation(w, c_.limits)) {
      guard_events_.push_back({scanner_.time_s(), "command_outside_limits", *why});
      return false;
    }
    return true;
  }

  // The frame, with the command as its lobe when interleaved; nullopt and why when none came.
  std::optional<mri::AcquiredFrame> acquire(CycleRecord& rec, std::string& missing) {
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    mri::ImagingRequest request = c_.imaging;
    if (interleaved_) {
      const LimitedGradient g = scheduler_.shape(limiter_, zero_next_ ? zero : command_, rec.start_s);
      request = scheduler_.request(g);
      rec.command_T_per_m = g.amplitude_T_per_m();
      if (!checked(g)) {
        request.propulsion_per_tr = mri::GradientWaveform::trapezoid(zero, g.ramp_s(), g.flat_s());
        rec.command_T_per_m = zero;
      }
    }
    std::optional<mri::AcquiredFrame> frame;
    try {
      frame = scanner_.acquire(request);
    } catch (const std::exception& e) {
      missing = std::string("acquire failed: ") + e.what();
    }
    if (!frame && scanner_.time_s() <= rec.start_s) scanner_.apply(mri::GradientWaveform::zero(timing_.frame_s));
    return frame;
  }

  // The capsule detections of the frame; the localiser's failure as a value.
  std::optional<std::string> localise(const std::optional<mri::AcquiredFrame>& frame, CycleRecord& rec) {
    if (!frame) return std::nullopt;
    rec.k_center_s = frame->k_center_s;
    rec.arrival_s = frame->arrival_s;
    try {
      FrameExpectation expected;
      expected.tracking = tracking_;
      if (tracking_) expected.target_velocity_m_per_s = tracker_.tracks()[c_.target].velocity_m_per_s();
      for (const mri::CapsuleDetection& d : localize_(frame->image, expected))
        if (d.object_class == "capsule") {
          rec.detections_m.push_back(d.centroid_patient_m);
          rec.capsules.push_back(d);
        }
    } catch (const std::exception& e) {
      return std::string("localiser threw: ") + e.what();
    }
    return std::nullopt;
  }

  // Starts the tracks at the first frame that shows the target, then updates them; true when the target is lost.
  bool track(bool detections_valid, double t_track, CycleRecord& rec) {
    if (!tracking_) {
      if (detections_valid) {
        if (auto start = starting_positions(c_.expected_start_m, rec.detections_m, c_.target, c_.tracker.reacquire_radius_m)) {
          tracker_.initialise(*start, t_track);
          tracking_ = true;
        }
      }
    } else {
      tracker_.update(t_track, rec.detections_m);
    }
    rec.tracks = tracker_.tracks();
    return !tracking_ || tracker_.tracks()[c_.target].status == TrackStatus::kLost;
  }

  // The PI on the target's estimate predicted to the middle of the next actuation. A fly-by gate
  // that the course from the last fix to now crossed is passed first; towards a gate the error is
  // lengthened to where the proportional term alone saturates, so the capsule does not brake.
  void steer(double actuation_mid_s) {
    const double now_s = scanner_.time_s();
    const Eigen::Vector3d estimate = tracker_.predict(actuation_mid_s)[c_.target].position_m();
    // The course from where the previous steering estimated the capsule, through the last fix, to
    // now under the command still playing: a gate counts as passed only where the capsule is
    // estimated to have been, also one crossed before a frame's k-space centre. (Counting the course
    // predicted into the next actuation turned the capsule away before it got there: the parcours'
    // gates were then missed by 4 mm, measured by run.json's waypoint_closest_mm.)
    const Eigen::Vector3d now_m = tracker_.predict(now_s)[c_.target].position_m();
    if (follower_.flying_by()) {
      const Eigen::Vector3d last_fix_m = tracker_.tracks()[c_.target].position_m();
      const Eigen::Vector3d from_m = course_from_m_.value_or(last_fix_m);
      while (follower_.pass_gate(from_m, last_fix_m) || follower_.pass_gate(last_fix_m, now_m)) {
      }
    }
    course_from_m_ = now_m;
    Eigen::Vector3d error = (follower_.aim_m(estimate) - estimate).cwiseProduct(pi_.axis_mask());
    const double full_push_m = sustained_amplitude_T_per_m(c_) / c_.gains.kp_T_per_m_per_m;  // inf when kp is 0
    if (follower_.flying_by() && std::isfinite(full_push_m) && error.norm() > 0.0 && error.norm() < full_push_m)
      error *= full_push_m / error.norm();
    command_ = pi_.update(error, now_s - last_control_s_);
    last_control_s_ = now_s;
  }

  // The projections after the frame: each aimed at the target's prediction, its lobe the current command
  // (none after a fault), its fix a 1D correction of the target's track, then the waypoint and the PI.
  void project(CycleRecord& rec) {
    const ProjectionTracking& pt = c_.tracking;
    const ProjectionTiming& timing = *projection_timing_;
    const std::vector<std::size_t>& axes = pt.axes.empty() ? controlled_ : pt.axes;
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    const std::size_t most = pt.projections_per_frame + pt.projections_at_gates;
    bool another = pt.projections_per_frame > 0;
    for (std::size_t k = 0; another && !follower_.done(); ++k) {
      ProjectionRecord p;
      p.index = projections_++;
      p.axis = axes[p.index % axes.size()];
      p.start_s = scanner_.time_s();
      mri::ProjectionRequest request;
      request.protocol = pt.protocol;
      request.axis = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(p.axis));
      p.center_m = request.center_m = tracker_.predict(p.start_s + pt.protocol.te_s)[c_.target].position_m();
      const LimitedGradient g = scheduler_.shape_projection(limiter_, zero_next_ ? zero : command_, timing, p.start_s);
      request.propulsion = checked(g) ? g.lobe() : mri::GradientWaveform::trapezoid(zero, g.ramp_s(), g.flat_s());
      p.command_T_per_m = request.propulsion->peak_T_per_m();
      std::optional<mri::AcquiredProjection> acquired;
      try {
        acquired = scanner_.acquire_projection(request);
      } catch (const std::exception& e) {
        p.failure = std::string("acquire failed: ") + e.what();
      }
      if (!acquired && scanner_.time_s() <= p.start_s) scanner_.apply(mri::GradientWaveform::zero(timing.played_s));
      if (acquired) locate(*acquired, p);
      if (!p.failure.empty()) {
        guard_events_.push_back({scanner_.time_s(), "projection_failed", p.failure});
        zero_next_ = true;
      }
      p.end_s = scanner_.time_s();
      const Track& target = tracker_.tracks()[c_.target];
      p.estimate_m = target.position_m();
      if (p.used && target.status == TrackStatus::kTracking)
        while (!follower_.done() && follower_.advance(target.position_m())) run_.lap_time_s = p.k_center_s - run_start_s_;
      another = k + 1 < pt.projections_per_frame || (k + 1 < most && gate_ahead(p.end_s));
      const double next_mid_s = another      ? p.end_s + timing.tr_s + timing.lobe_s / 2.0
                                : interleaved_ ? p.end_s + timing_.frame_s / 2.0
                                               : p.end_s + timing_.frame_s + timing_.propulsion_block_s / 2.0;
      if (!zero_next_ && !follower_.done()) steer(next_mid_s);
      rec.projections.push_back(std::move(p));
    }
    rec.waypoint_index = follower_.index();
  }

  // A fly-by gate on the course the target's track predicts from now over the next frame: turned at
  // the projection rate, the corner does not wait for that frame's end (tracking.projections_at_gates).
  bool gate_ahead(double now_s) const {
    if (!follower_.flying_by() || tracker_.tracks()[c_.target].status != TrackStatus::kTracking) return false;
    const std::vector<Track> now = tracker_.predict(now_s), later = tracker_.predict(now_s + timing_.cycle_s);
    return follower_.course_reaches_gate(now[c_.target].position_m(), later[c_.target].position_m());
  }

  // The fit of one projection and the target's 1D correction.
  void locate(const mri::AcquiredProjection& acquired, ProjectionRecord& p) {
    const ProjectionTracking& pt = c_.tracking;
    p.k_center_s = acquired.k_center_s;
    const auto t0 = WallClock::now();
    try {
      p.measurement = locate_projection_(acquired);
    } catch (const std::exception& e) {
      p.failure = std::string("projection fit threw: ") + e.what();
      return;
    }
    p.fit_wall_s = seconds_since(t0);
    if (!p.measurement || !(p.measurement->significance >= pt.min_significance)) return;
    const ProjectionMeasurement& m = *p.measurement;
    p.sigma_m = std::hypot(m.uncertainty_m, pt.sigma_floor_m);
    const MultiTracker::AxisUpdate u = tracker_.update_along(c_.target, acquired.k_center_s, acquired.axis, m.position_m,
                                                             p.sigma_m, pt.gate_chi2);
    p.used = u.used;
    p.innovation_m = u.innovation_m;
  }

  // Waypoint acceptance, PI on the predicted estimate, the watchdog, and (block-wise) the propulsion block.
  WatchdogVerdict control(const std::optional<mri::AcquiredFrame>& frame, const std::string& missing,
                          const std::optional<std::string>& localizer_error, bool target_lost, double t_track, CycleRecord& rec) {
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    if (!target_lost && tracker_.tracks()[c_.target].status == TrackStatus::kTracking) {
      while (!follower_.done() && follower_.advance(tracker_.tracks()[c_.target].position_m())) run_.lap_time_s = t_track - run_start_s_;
    }
    rec.waypoint_index = follower_.index();
    const double now_s = scanner_.time_s();
    // The next actuation: the first projection's lobe, the next frame's lobes, or the block after this frame.
    const double actuation_mid_s = !interleaved_        ? now_s + timing_.propulsion_block_s / 2.0
                                   : projection_timing_ ? now_s + projection_timing_->tr_s + projection_timing_->lobe_s / 2.0
                                                        : now_s + timing_.frame_s / 2.0;
    if (tracking_ && !follower_.done()) steer(actuation_mid_s);
    last_control_s_ = now_s;
    CycleObservation observation;
    observation.time_s = now_s;
    observation.target_lost = target_lost;
    observation.frame_timing = frame;
    observation.missing_detail = missing;
    observation.localizer_error = localizer_error;
    WatchdogVerdict verdict = watchdog_.check(observation);
    zero_next_ = verdict.zero_propulsion;
    if (zero_next_) {  // the integrator does not carry a stale error through a fault
      pi_.reset();
      command_ = zero;
    }
    if (!interleaved_ && !follower_.done()) {
      const LimitedGradient g = scheduler_.shape(limiter_, zero_next_ ? zero : command_, scanner_.time_s());
      const bool ok = checked(g);
      rec.command_T_per_m = ok ? g.amplitude_T_per_m() : zero;
      scanner_.apply(ok ? *scheduler_.block(g) : mri::GradientWaveform::zero(g.lobe_s()));
    }
    return verdict;
  }

  const NavigatorConfig& c_;
  mri::Scanner& scanner_;
  const Navigator::Localize& localize_;
  const Navigator::LocateProjection& locate_projection_;
  const Navigator::Observer& observer_;
  const Scheduler scheduler_;
  const CycleTiming& timing_;
  const bool interleaved_;
  GradientLimiter limiter_;
  MultiTracker tracker_;
  WaypointFollower follower_;
  PiController pi_;
  const Watchdog watchdog_;
  RunRecord run_;
  const double run_start_s_;
  bool tracking_ = false;   // tracks initialised
  bool zero_next_ = true;   // the first frame is acquired without propulsion
  Eigen::Vector3d command_ = Eigen::Vector3d::Zero();
  double last_control_s_;
  std::vector<Event> guard_events_;  // this cycle's
  std::optional<ProjectionTiming> projection_timing_;  // with projection tracking
  std::vector<std::size_t> controlled_;                // the controlled axes, x y z order
  std::size_t projections_ = 0;
  std::optional<Eigen::Vector3d> course_from_m_;  // the target's estimate at the last steering
};

}  // namespace

Navigator::Navigator(NavigatorConfig config) : config_(std::move(config)) { validate_navigator_config(config_, "navigator"); }

RunRecord Navigator::run(mri::Scanner& scanner, const Localize& localize, const Observer& observer) const {
  return run(scanner, localize, LocateProjection{}, observer);
}

RunRecord Navigator::run(mri::Scanner& scanner, const Localize& localize, const LocateProjection& locate_projection,
                         const Observer& observer) const {
  if (config_.tracking.enabled() && !scanner.plays_projections())
    throw Error(ErrorCode::kInvalidInput, "tracking.projections_per_frame: " + std::to_string(config_.tracking.projections_per_frame) +
                                              " projections per frame, but this scanner does not play projections (0: frames only)");
  if (config_.tracking.enabled() && !locate_projection)
    throw Error(ErrorCode::kInvalidInput, "tracking.projections_per_frame: no projection fitter is wired for this run");
  return Loop(config_, scanner, localize, locate_projection, observer).run();
}

}  // namespace mrnav::control
