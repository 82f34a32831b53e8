#include "control/navigator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <stdexcept>

#include "core/error.hpp"
#include "mri/sequence_builders.hpp"

namespace mrnav::control {
namespace {

double integral_T_per_m_s(const mri::GradientWaveform& w, int axis) {
  double sum = 0.0;
  for (std::size_t i = 1; i < w.time_s.size(); ++i)
    sum += (w.time_s[i] - w.time_s[i - 1]) * (w.gradient_T_per_m[i - 1][axis] + w.gradient_T_per_m[i][axis]) / 2.0;
  return sum;
}

Eigen::Vector3d integral(const mri::GradientWaveform& w) {
  return {integral_T_per_m_s(w, 0), integral_T_per_m_s(w, 1), integral_T_per_m_s(w, 2)};
}

// A point mass whose velocity is mobility x gradient (overdamped), imaged in empty frames.
class PointMassScanner : public mri::Scanner {
 public:
  PointMassScanner(const Eigen::Vector3d& start_m, double mobility_m_per_s_per_T_per_m)
      : position_m_(start_m), mobility_(mobility_m_per_s_per_T_per_m) {}

  mri::AcquiredFrame acquire(const mri::ImagingRequest& r) override {
    const std::size_t index = index_++;
    if (missing_frames.count(index)) throw std::runtime_error("no frame from the scanner");
    const mri::BuiltSequence b = mri::build_sequence(r.sequence, r.params);
    const double n = std::round(b.sequence.duration_s() / b.tr_s);
    const double lobe_s = r.propulsion_per_tr ? r.propulsion_per_tr->duration_s() : 0.0;
    const Eigen::Vector3d lobe_integral = r.propulsion_per_tr ? integral(*r.propulsion_per_tr) : Eigen::Vector3d::Zero();
    mri::AcquiredFrame f;
    f.index = index;
    f.start_s = time_s_;
    f.repetition_s = b.tr_s + lobe_s;
    const double duration = n * f.repetition_s;
    const Eigen::Vector3d displacement = mobility_ * n * lobe_integral;
    truth_at_k_center_m = position_m_ + displacement / 2.0;  // uniform pushes: the midpoint
    position_m_ += displacement;
    time_s_ += duration;
    f.end_s = time_s_;
    f.k_center_s = f.start_s + duration / 2.0;
    f.arrival_s = f.end_s + (late_frames.count(index) ? 0.2 : 1e-3);
    VolumeGeometry g;
    g.dims = {4, 4, 1};
    f.image = Volume<float>(g, 0.0f);
    return f;
  }
  void apply(const mri::GradientWaveform& w) override {
    truth_at_k_center_m = position_m_ + mobility_ * integral(w) / 2.0;
    position_m_ += mobility_ * integral(w);
    time_s_ += w.duration_s();
  }
  double time_s() const override { return time_s_; }
  const Eigen::Vector3d& position_m() const { return position_m_; }

  // A projection: the TR (the point at rest, seen at the echo), then the lobe.
  bool plays_projections() const override { return projections; }
  mri::AcquiredProjection acquire_projection(const mri::ProjectionRequest& r) override {
    const std::size_t index = projection_index_++;
    if (failing_projections.count(index)) throw std::runtime_error("projection lost");
    mri::AcquiredProjection p;
    p.index = index;
    p.axis = r.axis;
    p.center_m = r.center_m;
    p.start_s = time_s_;
    p.k_center_s = time_s_ + r.protocol.te_s;
    p.arrival_s = p.k_center_s;
    truth_at_echo_m = position_m_;
    time_s_ += r.protocol.tr_s;
    if (r.propulsion) {
      position_m_ += mobility_ * integral(*r.propulsion);
      time_s_ += r.propulsion->duration_s();
      lobes_s.push_back(r.propulsion->duration_s());
    }
    p.end_s = time_s_;
    return p;
  }

  Eigen::Vector3d truth_at_k_center_m = Eigen::Vector3d::Zero(), truth_at_echo_m = Eigen::Vector3d::Zero();
  std::set<std::size_t> late_frames, missing_frames, failing_projections;
  bool projections = false;
  std::vector<double> lobes_s;  // of the projections

 private:
  Eigen::Vector3d position_m_;
  double mobility_;
  double time_s_ = 0.0;
  std::size_t index_ = 0, projection_index_ = 0;
};

// The true position plus noise, a background object to ignore; throws or sees nothing on chosen frames.
struct FakeLocalizer {
  explicit FakeLocalizer(PointMassScanner* s) : scanner(s) {}
  PointMassScanner* scanner;
  std::set<std::size_t> throw_on, blind_on;
  std::mt19937 rng{11};
  std::size_t call = 0;
  std::vector<mri::CapsuleDetection> operator()(const Volume<float>&) {
    const std::size_t k = call++;
    if (throw_on.count(k)) throw Error(ErrorCode::kInvalidInput, "constant volume");
    std::vector<mri::CapsuleDetection> out;
    auto detection = [](const Eigen::Vector3d& at_m, double volume_m3, const char* object_class, double score) {
      mri::CapsuleDetection d;
      d.centroid_patient_m = at_m;
      d.volume_m3 = volume_m3;
      d.object_class = object_class;
      d.score = score;
      return d;
    };
    out.push_back(detection(Eigen::Vector3d(0.14, 0.0, 0.14), 1e-6, "background", -1.0));
    if (blind_on.count(k)) return out;
    std::normal_distribution<double> noise(0.0, 0.5e-3);
    out.push_back(detection(scanner->truth_at_k_center_m + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), 1e-7, "capsule", 1.0));
    return out;
  }
};

NavigatorConfig square_lap(const std::string& scheduling) {
  NavigatorConfig c;
  c.imaging.params.encoding.matrix = {16, 16, 1};
  c.scheduling = scheduling;
  c.duty_cycle = 0.5;
  c.gains = {2.0, 0.1};  // 10 mm of error saturates at 20 mT/m
  c.waypoints_m = {{0.03, 0.0, 0.0}, {0.03, 0.0, 0.03}, {0.0, 0.0, 0.03}};
  c.loop_back_to_start = true;
  c.acceptance_radius_m = 3e-3;
  c.tracker.measurement_sigma_m = Eigen::Vector3d::Constant(0.5e-3);
  c.tracker.lost_after_misses = 3;
  c.expected_start_m = {Eigen::Vector3d::Zero()};
  c.max_time_s = 60.0;
  return c;
}

struct Outcome {
  RunRecord run;
  Eigen::Vector3d final_position_m;
};

Outcome lap(const NavigatorConfig& c, PointMassScanner& scanner, FakeLocalizer& localizer) {
  const Navigator navigator(c);
  std::size_t observed = 0;
  RunRecord run = navigator.run(
      scanner, [&](const Volume<float>& v, const FrameExpectation&) { return localizer(v); },
      [&](const CycleRecord&, const mri::AcquiredFrame&) { ++observed; });
  EXPECT_EQ(observed, run.cycles.size() - scanner.missing_frames.size());
  return {run, scanner.position_m()};
}

void expect_within_limits(const RunRecord& run, const PropulsionLimits& limits) {
  for (const CycleRecord& r : run.cycles) {
    EXPECT_LE(r.command_T_per_m.norm(), limits.max_amplitude_T_per_m * (1.0 + 1e-12));
    EXPECT_LE(r.duty_cycle, limits.max_duty_cycle * (1.0 + 1e-9));
  }
}

TEST(Navigator, ReachesItsWaypointsInterleaved) {
  const NavigatorConfig c = square_lap("interleaved");
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);  // 20 mm/s at 20 mT/m
  FakeLocalizer localizer{&scanner};
  const Outcome o = lap(c, scanner, localizer);
  EXPECT_TRUE(o.run.completed);
  EXPECT_EQ(o.run.waypoints_reached, 4u);
  EXPECT_TRUE(o.run.events.empty());
  std::printf("interleaved lap: %.2f s in %zu cycles\n", o.run.lap_time_s, o.run.cycles.size());
  // 120 mm at half the time pushing at up to 20 mm/s: at least 12 s; the approach to each
  // waypoint slows down, so allow three times that.
  EXPECT_GT(o.run.lap_time_s, 12.0);
  EXPECT_LT(o.run.lap_time_s, 36.0);
  EXPECT_EQ(o.run.cycles.front().command_T_per_m, Eigen::Vector3d::Zero());  // the first frame has no propulsion
  // Back at the start within the acceptance radius plus what one cycle travels.
  EXPECT_LT(o.final_position_m.norm(), 3e-3 + 20e-3 * o.run.cycles.back().end_s / o.run.cycles.size());
  expect_within_limits(o.run, c.limits);
  for (const CycleRecord& r : o.run.cycles) {
    EXPECT_EQ(r.detections_m.size(), 1u);  // the background object is not a capsule
    EXPECT_EQ(r.command_T_per_m.y(), 0.0);  // y is not controlled
    EXPECT_GT(r.end_s, r.start_s);
  }
}

TEST(Navigator, FlyByWaypointsLapFasterThanStopping) {
  NavigatorConfig c = square_lap("interleaved");
  PointMassScanner stop_scanner(Eigen::Vector3d::Zero(), 1.0);
  FakeLocalizer stop_localizer{&stop_scanner};
  const Outcome stopping = lap(c, stop_scanner, stop_localizer);
  c.waypoint_passing = "fly_by";
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
  FakeLocalizer localizer{&scanner};
  const Outcome o = lap(c, scanner, localizer);
  std::printf("laps: stopping %.2f s, flying by %.2f s\n", stopping.run.lap_time_s, o.run.lap_time_s);
  EXPECT_TRUE(o.run.completed);
  EXPECT_EQ(o.run.waypoints_reached, 4u);
  // 120 mm at 20 mm/s half the time is 12 s, less at most 2 r = 6 mm for each of the four balls
  // the route may cut: 9.6 s. The gates are not braked for, so it laps faster than stopping.
  EXPECT_GT(o.run.lap_time_s, 9.6);
  EXPECT_LT(o.run.lap_time_s, stopping.run.lap_time_s);
  // The last waypoint is still a stop: the capsule ends within its radius plus one cycle's travel.
  EXPECT_LT(o.final_position_m.norm(), 3e-3 + 20e-3 * o.run.cycles.back().end_s / o.run.cycles.size());
  expect_within_limits(o.run, c.limits);
}

TEST(Navigator, ADutyCycleAboveTheBudgetPropelsAtTheSustainedAmplitude) {
  NavigatorConfig c = square_lap("interleaved");
  c.duty_cycle = 0.6;  // lobes of 1.5 TRs: 20 mT/m would spend the budget of 0.5 and then stop whole frames
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
  FakeLocalizer localizer{&scanner};
  const Outcome o = lap(c, scanner, localizer);
  EXPECT_TRUE(o.run.completed) << o.run.waypoints_reached << " reached; " << o.run.events.size() << " events, first: "
                               << (o.run.events.empty() ? "" : o.run.events.front().kind + " " + o.run.events.front().detail)
                               << "; cycles " << o.run.cycles.size();
  const double sustained = c.limits.max_amplitude_T_per_m * std::sqrt(c.limits.max_duty_cycle / c.duty_cycle);
  for (const CycleRecord& r : o.run.cycles) EXPECT_LE(r.command_T_per_m.norm(), sustained * (1.0 + 1e-12));
  expect_within_limits(o.run, c.limits);
}

TEST(Navigator, ReachesItsWaypointsBlockwise) {
  const NavigatorConfig c = square_lap("blockwise");
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
  FakeLocalizer localizer{&scanner};
  const Outcome o = lap(c, scanner, localizer);
  EXPECT_TRUE(o.run.completed);
  EXPECT_EQ(o.run.waypoints_reached, 4u);
  expect_within_limits(o.run, c.limits);
}

// Projections between frames: the truth along the axis with 0.3 mm of noise.
TEST(Navigator, ProjectionsBetweenFramesCorrectTheTrackAndSteerAtTheirRate) {
  NavigatorConfig c = square_lap("interleaved");
  c.tracking.projections_per_frame = 10;
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
  scanner.projections = true;
  FakeLocalizer localizer{&scanner};
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3e-3);
  std::vector<double> estimate_error_m;
  const Navigator navigator(c);
  const RunRecord run = navigator.run(
      scanner, [&](const Volume<float>& v, const FrameExpectation&) { return localizer(v); },
      [&](const mri::AcquiredProjection& p) -> std::optional<ProjectionMeasurement> {
        ProjectionMeasurement m;
        m.position_m = scanner.truth_at_echo_m.dot(p.axis) + noise(rng);
        m.uncertainty_m = 0.3e-3;
        m.significance = 20.0;
        return m;
      });
  ASSERT_TRUE(run.completed);
  expect_within_limits(run, c.limits);
  std::size_t projections = 0, used = 0;
  for (std::size_t i = 0; i < run.cycles.size(); ++i) {
    const CycleRecord& r = run.cycles[i];
    if (i + 1 < run.cycles.size()) {
      EXPECT_EQ(r.projections.size(), 10u);  // the last may end early: the route is done
    }
    for (const ProjectionRecord& p : r.projections) {
      EXPECT_EQ(p.axis, projections % 2 == 0 ? 0u : 2u);  // the controlled axes x and z in turn
      EXPECT_GE(p.start_s, r.start_s);
      EXPECT_LE(p.end_s, r.end_s + 1e-12);
      EXPECT_LE(p.command_T_per_m.norm(), c.limits.max_amplitude_T_per_m * (1.0 + 1e-12));
      EXPECT_EQ(p.command_T_per_m.y(), 0.0);
      EXPECT_NEAR(p.sigma_m, std::hypot(0.3e-3, c.tracking.sigma_floor_m), 1e-12);
      ++projections;
      used += p.used;
    }
  }
  // Every fix within the gate (0.3 mm noise against 0.58 mm of sigma); its lobe as long as its TR at duty 0.5.
  EXPECT_EQ(used, projections);
  for (double lobe_s : scanner.lobes_s) EXPECT_NEAR(lobe_s, c.tracking.protocol.tr_s, 1e-12);
  const double rate_Hz = static_cast<double>(run.cycles.size() + used) / scanner.time_s();
  std::printf("projections: %zu, lap %.2f s, %.1f position updates per second\n", projections, run.lap_time_s, rate_Hz);
  EXPECT_GT(rate_Hz, 10.0);
  // The controller ran after every projection: the command changes within a cycle.
  bool changed = false;
  for (const CycleRecord& r : run.cycles)
    for (std::size_t k = 1; k < r.projections.size(); ++k) changed |= r.projections[k].command_T_per_m != r.projections[0].command_T_per_m;
  EXPECT_TRUE(changed);
}

// A run whose projection fixes are the truth along their axis, with the given 1-sigma.
RunRecord run_with_true_projections(const NavigatorConfig& c, PointMassScanner& scanner, double uncertainty_m) {
  FakeLocalizer localizer{&scanner};
  const Navigator navigator(c);
  return navigator.run(
      scanner, [&](const Volume<float>& v, const FrameExpectation&) { return localizer(v); },
      [&](const mri::AcquiredProjection& p) -> std::optional<ProjectionMeasurement> {
        ProjectionMeasurement m;
        m.position_m = scanner.truth_at_echo_m.dot(p.axis);
        m.uncertainty_m = uncertainty_m;
        m.significance = 20.0;
        return m;
      });
}

// Fly-by with projections_at_gates: after a frame whose successor would carry the capsule through a
// gate, projections go on (up to the cap) until the gate is passed, so the corner is turned at their rate.
TEST(Navigator, ProjectionsAtGatesTurnTheCornersAtTheProjectionRate) {
  auto lap_with = [](std::size_t at_gates) {
    NavigatorConfig c = square_lap("interleaved");
    c.waypoint_passing = "fly_by";
    c.tracking.projections_per_frame = 2;
    c.tracking.projections_at_gates = at_gates;
    // The point mass turns at once: a track that expects the capsule's inertia (the default 2 mm/s^2
    // per rtHz) gates the 1D fixes after a corner out and loses the capsule.
    c.tracker.accel_sigma_m_per_s2_per_rtHz = 50e-3;
    PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
    scanner.projections = true;
    RunRecord run = run_with_true_projections(c, scanner, 0.3e-3);
    expect_within_limits(run, c.limits);
    return run;
  };
  const RunRecord plain = lap_with(0), extended = lap_with(500);
  ASSERT_TRUE(plain.completed) << plain.waypoints_reached << " reached, " << plain.events.size() << " events";
  ASSERT_TRUE(extended.completed) << extended.waypoints_reached << " reached, " << extended.events.size() << " events";
  std::size_t longest = 0, extended_cycles = 0;
  for (const CycleRecord& r : plain.cycles) EXPECT_LE(r.projections.size(), 2u);
  for (std::size_t i = 1; i < extended.cycles.size(); ++i) {
    const CycleRecord& r = extended.cycles[i];
    EXPECT_LE(r.projections.size(), 502u);
    longest = std::max(longest, r.projections.size());
    if (r.projections.size() <= 2) continue;
    ++extended_cycles;
    // Projections went on until the gate was passed.
    EXPECT_GT(r.waypoint_index, extended.cycles[i - 1].waypoint_index) << "cycle " << i;
  }
  std::printf("laps: %.2f s with 2 projections per frame, %.2f s with up to 500 more at gates (%zu cycles extended, "
              "the longest %zu projections)\n", plain.lap_time_s, extended.lap_time_s, extended_cycles, longest);
  EXPECT_GE(extended_cycles, 1u);
  EXPECT_LT(extended_cycles, extended.cycles.size());  // not every cycle: only those before a gate
  EXPECT_LE(extended.lap_time_s, plain.lap_time_s);
}

TEST(Navigator, ProjectionTrackingNeedsAScannerAndAFitterThatPlayThem) {
  NavigatorConfig c = square_lap("interleaved");
  c.tracking.projections_per_frame = 4;
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
  FakeLocalizer localizer{&scanner};
  const Navigator navigator(c);
  const auto localize = [&](const Volume<float>& v, const FrameExpectation&) { return localizer(v); };
  const auto locate = [](const mri::AcquiredProjection&) { return std::optional<ProjectionMeasurement>(); };
  for (bool plays : {false, true}) {
    scanner.projections = plays;
    try {
      plays ? navigator.run(scanner, localize) : navigator.run(scanner, localize, locate);
      ADD_FAILURE() << "ran without " << (plays ? "a fitter" : "a scanner that plays projections");
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find("tracking.projections_per_frame"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(scanner.time_s(), 0.0);  // nothing was played
}

TEST(Navigator, AFailedProjectionIsAnEventAndZeroesTheNextFrame) {
  NavigatorConfig c = square_lap("interleaved");
  c.tracking.projections_per_frame = 4;
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
  scanner.projections = true;
  scanner.failing_projections = {5};  // the second cycle's second projection
  const RunRecord run = run_with_true_projections(c, scanner, 0.2e-3);
  ASSERT_GE(run.cycles.size(), 3u);
  const CycleRecord& failed = run.cycles[1];
  ASSERT_EQ(failed.projections.size(), 4u);
  EXPECT_FALSE(failed.projections[1].measurement);
  EXPECT_NE(failed.projections[1].failure.find("projection lost"), std::string::npos);
  bool event = false;
  for (const Event& e : failed.events) event |= e.kind == "projection_failed";
  EXPECT_TRUE(event);
  for (std::size_t k = 2; k < 4; ++k) EXPECT_EQ(failed.projections[k].command_T_per_m, Eigen::Vector3d::Zero());
  EXPECT_EQ(run.cycles[2].command_T_per_m, Eigen::Vector3d::Zero());  // the next frame plays no propulsion
}

bool has_event(const CycleRecord& r, const std::string& kind) {
  for (const Event& e : r.events)
    if (e.kind == kind) return true;
  return false;
}

TEST(Navigator, InjectedFaultsZeroPropulsionInTheNextCycle) {
  const NavigatorConfig c = square_lap("interleaved");
  PointMassScanner scanner(Eigen::Vector3d::Zero(), 1.0);
  FakeLocalizer localizer{&scanner};
  localizer.throw_on = {5};
  scanner.late_frames = {10};
  scanner.missing_frames = {15};
  localizer.blind_on = {20, 21, 22};  // the localiser calls lag the frames by one after the missing frame 15
  const Outcome o = lap(c, scanner, localizer);
  const std::vector<CycleRecord>& cy = o.run.cycles;
  ASSERT_GT(cy.size(), 30u);
  auto expect_fault = [&](std::size_t cycle, const std::string& kind) {
    EXPECT_TRUE(has_event(cy[cycle], kind)) << kind << " in cycle " << cycle;
    EXPECT_GT(cy[cycle - 1].command_T_per_m.norm(), 1e-3) << "cycle " << cycle - 1 << " was pushing";
    EXPECT_EQ(cy[cycle + 1].command_T_per_m, Eigen::Vector3d::Zero()) << "after " << kind;
  };
  expect_fault(5, "localizer_failure");
  expect_fault(10, "late_frame");
  expect_fault(15, "missing_frame");
  // Blind on localiser calls 20..22 = cycles 21..23 (cycle 15 had no frame): lost after the 3rd miss.
  EXPECT_EQ(cy[21].tracks[0].status, TrackStatus::kCoasting);
  EXPECT_NE(cy[22].command_T_per_m, Eigen::Vector3d::Zero());  // coasting keeps steering
  expect_fault(23, "lost_target");
  EXPECT_EQ(cy[23].tracks[0].status, TrackStatus::kLost);
  EXPECT_EQ(cy[24].tracks[0].status, TrackStatus::kTracking);  // re-acquired
  EXPECT_EQ(o.run.events.size(), 4u);
  EXPECT_TRUE(o.run.completed);  // and the lap still ends
}

std::string error_of(const NavigatorConfig& c) {
  try {
    Navigator{c};
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return e.what();
  }
  return "no error";
}

TEST(Navigator, RejectsBadConfigurationsNamingTheKey) {
  NavigatorConfig c = square_lap("interleaved");
  c.waypoints_m.clear();
  EXPECT_NE(error_of(c).find("waypoints_mm"), std::string::npos);
  c = square_lap("interleaved");
  c.duty_cycle = 1.0;
  EXPECT_NE(error_of(c).find("duty_cycle"), std::string::npos);
  c = square_lap("interleaved");
  c.gains.kp_T_per_m_per_m = -1.0;
  EXPECT_NE(error_of(c).find("gains.kp_mT_per_m_per_mm"), std::string::npos);
  c = square_lap("interleaved");
  c.limits.max_duty_cycle = 2.0;
  EXPECT_NE(error_of(c).find("limits.max_duty_cycle"), std::string::npos);
  c = square_lap("interleaved");
  c.limits.max_slew_T_per_m_per_s = 0.5;  // 40 ms ramps in a few-ms lobe
  EXPECT_NE(error_of(c).find("ramps"), std::string::npos);
  c = square_lap("interleaved");
  c.target = 1;
  EXPECT_NE(error_of(c).find("target"), std::string::npos);
  c = square_lap("sometimes");
  EXPECT_NE(error_of(c).find("scheduling"), std::string::npos);
}

TEST(NavigatorConfig, JsonRoundTripAndStrictKeys) {
  const NavigatorConfig c = square_lap("blockwise");
  const json::Json j = navigator_config_to_json(c);
  EXPECT_EQ(j["waypoints_mm"][1][2].get<double>(), 30.0);
  EXPECT_EQ(j["limits"]["max_gradient_mT_per_m"].get<double>(), 20.0);
  const NavigatorConfig back = read_navigator_config(j, "scenario.json: navigator");
  EXPECT_EQ(navigator_config_to_json(back), j);
  EXPECT_NEAR(back.waypoints_m[1].z(), 0.03, 1e-15);
  EXPECT_NEAR(back.tracker.measurement_sigma_m.x(), 0.5e-3, 1e-15);

  json::Json unknown = j;
  unknown["gains"]["kd_mT_per_m_per_mm"] = 1.0;
  try {
    read_navigator_config(unknown, "scenario.json: navigator");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("kd_mT_per_m_per_mm"), std::string::npos);
  }
  json::Json minimal = {{"waypoints_mm", {{10, 0, 0}}}, {"expected_start_mm", {{0, 0, 0}}}};
  EXPECT_NO_THROW(read_navigator_config(minimal, "n"));
  minimal["tracker"] = {{"measurement_sigma_mm", 1.5}};
  EXPECT_NEAR(read_navigator_config(minimal, "n").tracker.measurement_sigma_m.z(), 1.5e-3, 1e-15);
  json::Json bad = minimal;
  bad["gains"] = {{"ki_mT_per_m_per_mm_s", -0.1}};
  try {
    read_navigator_config(bad, "n");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("n.gains.ki_mT_per_m_per_mm_s"), std::string::npos);
  }
  EXPECT_THROW(read_navigator_config(json::Json{{"expected_start_mm", {{0, 0, 0}}}}, "n"), Error);
}

TEST(ProjectionTracking, ProjectionsAtGatesAreReadBoundedAndNeedProjections) {
  const json::Json j = {{"projections_per_frame", 4}, {"projections_at_gates", 64}};
  EXPECT_EQ(read_projection_tracking(j, "tracking").projections_at_gates, 64u);
  EXPECT_EQ(projection_tracking_to_json(read_projection_tracking(j, "tracking"))["projections_at_gates"].get<std::size_t>(), 64u);
  EXPECT_EQ(read_projection_tracking(json::Json::object(), "tracking").projections_at_gates, 0u);
  auto refusal = [](const json::Json& bad) {
    try {
      read_projection_tracking(bad, "scenario.json: tracking");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(refusal({{"projections_at_gates", 8}}).find("scenario.json: tracking.projections_at_gates"), std::string::npos);
  EXPECT_NE(refusal({{"projections_per_frame", 4}, {"projections_at_gates", 1001}}).find("tracking.projections_at_gates"),
            std::string::npos);
}

}  // namespace
}  // namespace mrnav::control
