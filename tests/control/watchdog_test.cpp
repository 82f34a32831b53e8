#include "control/watchdog.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace mrnav::control {
namespace {

mri::AcquiredFrame frame(double end_s, double arrival_s) {
  mri::AcquiredFrame f;
  f.index = 3;
  f.end_s = end_s;
  f.arrival_s = arrival_s;
  return f;
}

TEST(Watchdog, AHealthyCycleKeepsPropulsion) {
  const Watchdog w({0.05}, PropulsionLimits{});
  CycleObservation o;
  o.frame_timing = frame(1.0, 1.01);
  const WatchdogVerdict v = w.check(o);
  EXPECT_FALSE(v.zero_propulsion);
  EXPECT_TRUE(v.events.empty());
}

TEST(Watchdog, EachFaultZeroesPropulsionAndIsRecorded) {
  const Watchdog w({0.05}, PropulsionLimits{});
  const mri::GradientWaveform too_strong = mri::GradientWaveform::trapezoid(Eigen::Vector3d(0.03, 0, 0), 1e-3, 1e-3);
  const mri::GradientWaveform too_fast = mri::GradientWaveform::trapezoid(Eigen::Vector3d(0.01, 0, 0), 1e-5, 1e-3);
  const mri::GradientWaveform too_long = mri::GradientWaveform::trapezoid(Eigen::Vector3d(0.02, 0, 0), 1e-3, 9.0);
  struct Case {
    const char* kind;
    CycleObservation o;
  };
  std::vector<Case> cases(6);
  cases[0].kind = "late_frame";
  cases[0].o.frame_timing = frame(1.0, 1.2);
  cases[1].kind = "missing_frame";
  cases[1].o.missing_detail = "acquire threw: scanner gone";
  cases[2].kind = "localizer_failure";
  cases[2].o.frame_timing = frame(1.0, 1.0);
  cases[2].o.localizer_error = "bad volume";
  cases[3].kind = "lost_target";
  cases[3].o.frame_timing = frame(1.0, 1.0);
  cases[3].o.target_lost = true;
  for (int i = 4; i < 6; ++i) {
    cases[i].kind = "command_outside_limits";
    cases[i].o.frame_timing = frame(1.0, 1.0);
  }
  cases[4].o.command = &too_strong;
  cases[5].o.command = &too_fast;
  for (const Case& c : cases) {
    const WatchdogVerdict v = w.check(c.o);
    EXPECT_TRUE(v.zero_propulsion) << c.kind;
    ASSERT_EQ(v.events.size(), 1u) << c.kind;
    EXPECT_EQ(v.events[0].kind, c.kind);
    EXPECT_FALSE(v.events[0].detail.empty());
  }
  // 9 s at full amplitude in a 10 s window: duty 0.9 > 0.5.
  CycleObservation o;
  o.frame_timing = frame(1.0, 1.0);
  o.command = &too_long;
  const WatchdogVerdict v = w.check(o);
  ASSERT_EQ(v.events.size(), 1u);
  EXPECT_NE(v.events[0].detail.find("duty"), std::string::npos);
}

TEST(Watchdog, LimiterOutputIsWithinLimits) {
  const PropulsionLimits limits;
  GradientLimiter limiter(limits);
  const LimitedGradient g = limiter.shape(Eigen::Vector3d(0.05, 0.05, 0), 20e-3, 50, 40e-3, 0.0);
  EXPECT_FALSE(limit_violation(g.waveform(), limits).has_value());
  EXPECT_THROW(Watchdog({-1.0}, limits), Error);
}

}  // namespace
}  // namespace mrnav::control
