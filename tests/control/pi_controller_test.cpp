#include "control/pi_controller.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "control/waypoint_follower.hpp"
#include "core/error.hpp"

namespace mrnav::control {
namespace {

// First-order plant tau dy/dt + y = K u on the x axis, integrated exactly over each held step.
struct Plant {
  double tau_s, gain, y = 0.0;
  void step(double u, double dt_s) {
    const double a = std::exp(-dt_s / tau_s);
    y = a * y + (1.0 - a) * gain * u;
  }
};

// Continuous PI on the plant, step r = 1: Y/R = K (kp s + ki) / (tau s^2 + (1 + K kp) s + K ki),
// y(t) = 1 + sum_i K (kp p_i + ki) / (tau p_i (p_i - p_j)) exp(p_i t) for two real poles.
double analytic_step(double t, double tau, double k, double kp, double ki) {
  const double b = 1.0 + k * kp, disc = std::sqrt(b * b - 4.0 * tau * k * ki);
  const double p1 = (-b + disc) / (2.0 * tau), p2 = (-b - disc) / (2.0 * tau);
  auto residue = [&](double p, double q) { return k * (kp * p + ki) / (tau * p * (p - q)); };
  return 1.0 + residue(p1, p2) * std::exp(p1 * t) + residue(p2, p1) * std::exp(p2 * t);
}

double max_step_error(double dt_s) {
  const double tau = 1.0, k = 1.0, kp = 2.0, ki = 1.25;  // poles -0.5 and -2.5
  PiController pi({kp, ki}, {true, false, false}, 1e3);   // far from saturating
  Plant plant{tau, k};
  double worst = 0.0;
  for (int n = 0; n * dt_s < 8.0; ++n) {
    worst = std::max(worst, std::abs(plant.y - analytic_step(n * dt_s, tau, k, kp, ki)));
    const Eigen::Vector3d u = pi.update(Eigen::Vector3d(1.0 - plant.y, 0.0, 0.0), dt_s);
    EXPECT_EQ(u.y(), 0.0);
    EXPECT_EQ(u.z(), 0.0);
    plant.step(u.x(), dt_s);
  }
  return worst;
}

TEST(PiController, MatchesTheAnalyticClosedLoopStepResponse) {
  // Sampling with a zero-order hold delays the control by about dt/2 and the integrator is a
  // rectangle rule, so the discrete loop differs from the continuous one by O(dt): at most
  // max|dy/dt| dt = 2 dt here (y'(0) = K kp / tau = 2 is the largest slope).
  const double dt = 1e-3;
  const double coarse = max_step_error(dt), fine = max_step_error(dt / 2.0);
  EXPECT_LT(coarse, 2.0 * dt);
  EXPECT_LT(fine, 2.0 * dt / 2.0);
  EXPECT_LT(fine, 0.6 * coarse);  // first order in dt: the error halves with the step
}

// Step r = 1 with the output limited to gmax (the plant needs 1 at steady state).
double overshoot(bool clamped, double gmax) {
  const double tau = 1.0, k = 1.0, kp = 2.0, ki = 5.0, dt = 1e-3;
  PiController pi({kp, ki}, {true, false, false}, gmax);
  Plant plant{tau, k};
  double integral = 0.0, peak = 0.0;
  for (int n = 0; n * dt < 20.0; ++n) {
    const double e = 1.0 - plant.y;
    double u;
    if (clamped) {
      u = pi.update(Eigen::Vector3d(e, 0, 0), dt).x();
    } else {  // the same law without anti-windup, for contrast
      integral += e * dt;
      u = std::clamp(kp * e + ki * integral, -gmax, gmax);
    }
    plant.step(u, dt);
    peak = std::max(peak, plant.y);
  }
  EXPECT_NEAR(plant.y, 1.0, 1e-3);
  return peak - 1.0;
}

TEST(PiController, AntiWindupBoundsTheOvershootAfterLongSaturation) {
  // The linear loop (s^2 + 3 s + 5 with the PI zero at -2.5) overshoots by 11.4 %. Limited to
  // 1.5, the output saturates during the rise; the clamped integrator must not overshoot
  // more than the linear loop, while the wound-up one does (by twice as much).
  const double linear = overshoot(true, 1e3);
  const double with_clamping = overshoot(true, 1.5), without = overshoot(false, 1.5);
  EXPECT_NEAR(linear, 0.114, 0.002);
  EXPECT_LE(with_clamping, linear);
  EXPECT_GT(without, 1.5 * linear);
}

TEST(PiController, SaturatesTheVectorNormAndAddsFeedForward) {
  PiController pi({1.0, 0.0}, {true, false, true}, 0.02, Eigen::Vector3d(0.0, 0.005, 0.0));
  const Eigen::Vector3d u = pi.update(Eigen::Vector3d(0.1, 0.1, 0.0), 0.1);  // 100 mT/m on x asked
  EXPECT_NEAR(u.norm(), 0.02, 1e-12);
  EXPECT_TRUE(pi.saturated());
  EXPECT_GT(u.y(), 0.0);  // the y error is not controlled: only the feed-forward acts on y
  EXPECT_NEAR(u.y() / u.x(), 0.005 / 0.1, 1e-12);
  const Eigen::Vector3d small = pi.update(Eigen::Vector3d(0.001, 0.0, 0.002), 0.1);
  EXPECT_NEAR(small.x(), 0.001, 1e-12);
  EXPECT_NEAR(small.z(), 0.002, 1e-12);
  EXPECT_NEAR(small.y(), 0.005, 1e-12);
}

TEST(PiController, RejectsBadGains) {
  EXPECT_THROW(PiController({-1.0, 0.0}, {true, true, true}, 0.02), Error);
  EXPECT_THROW(PiController({0.0, 0.0}, {true, true, true}, 0.02), Error);
  EXPECT_THROW(PiController({1.0, NAN}, {true, true, true}, 0.02), Error);
  EXPECT_THROW(PiController({1.0, 0.0}, {false, false, false}, 0.02), Error);
}

TEST(WaypointFollower, AcceptsWithinTheRadiusOnTheControlledAxes) {
  WaypointFollower f({Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0.1, 0, 0.1)}, 0.01, {true, false, true});
  EXPECT_FALSE(f.advance(Eigen::Vector3d(0.08, 0, 0)));
  EXPECT_TRUE(f.advance(Eigen::Vector3d(0.095, 0.05, 0)));  // y is not controlled: ignored
  EXPECT_EQ(f.index(), 1u);
  EXPECT_EQ(f.current(), Eigen::Vector3d(0.1, 0, 0.1));
  EXPECT_TRUE(f.advance(Eigen::Vector3d(0.1, 0, 0.095)));
  EXPECT_TRUE(f.done());
  EXPECT_EQ(f.reached(), 2u);
  EXPECT_FALSE(f.advance(Eigen::Vector3d(0.1, 0, 0.1)));
  EXPECT_THROW(WaypointFollower({}, 0.01), Error);
  EXPECT_THROW(WaypointFollower({Eigen::Vector3d::Zero()}, 0.0), Error);
}

TEST(WaypointFollower, FliesByEveryWaypointButTheLast) {
  const Eigen::Vector3d a(0.1, 0, 0), b(0.1, 0, 0.1);
  WaypointFollower f({a, b}, 0.01, {true, false, true}, WaypointPassing::kFlyBy);
  EXPECT_TRUE(f.flying_by());
  // Aimed inside the gate, 0.85 r from its centre, on the bisector of the way in (-x) and out (+z).
  const Eigen::Vector3d aim = f.aim_m(Eigen::Vector3d(0.0, 0.02, 0));
  EXPECT_NEAR((aim - a).norm(), 0.85 * 0.01, 1e-12);
  EXPECT_NEAR(aim.x() - a.x(), -aim.z(), 1e-12);
  EXPECT_LT(aim.x(), a.x());
  EXPECT_EQ(aim.y(), 0.0);  // the uncontrolled axis stays the waypoint's
  // A course that ends short of the ball does not pass; one that crosses it between its ends does.
  EXPECT_FALSE(f.pass_gate(Eigen::Vector3d(0.0, 0, 0), Eigen::Vector3d(0.085, 0, 0)));
  EXPECT_TRUE(f.pass_gate(Eigen::Vector3d(0.08, 0, 0), Eigen::Vector3d(0.13, 0, 0.005)));
  EXPECT_EQ(f.index(), 1u);
  // The last waypoint is a stop: aimed at itself, never passed as a gate, reached only from within.
  EXPECT_FALSE(f.flying_by());
  EXPECT_EQ(f.aim_m(Eigen::Vector3d(0.1, 0, 0.05)), b);
  EXPECT_FALSE(f.pass_gate(Eigen::Vector3d(0.1, 0, 0.05), Eigen::Vector3d(0.1, 0, 0.15)));
  EXPECT_TRUE(f.advance(Eigen::Vector3d(0.1, 0, 0.095)));
  EXPECT_TRUE(f.done());
  // Straight through a gate: aimed at its centre.
  WaypointFollower straight({a, Eigen::Vector3d(0.2, 0, 0)}, 0.01, {true, true, true}, WaypointPassing::kFlyBy);
  EXPECT_EQ(straight.aim_m(Eigen::Vector3d::Zero()), a);
  // Stop mode has no gates and aims at the waypoint.
  WaypointFollower stop({a, b}, 0.01, {true, false, true});
  EXPECT_FALSE(stop.pass_gate(Eigen::Vector3d(0.08, 0, 0), Eigen::Vector3d(0.13, 0, 0)));
  EXPECT_EQ(stop.aim_m(Eigen::Vector3d::Zero()), a);
  EXPECT_EQ(parse_waypoint_passing("fly_by"), WaypointPassing::kFlyBy);
  EXPECT_EQ(to_string(WaypointPassing::kStop), "stop");
  EXPECT_THROW(parse_waypoint_passing("flyby"), Error);
}

TEST(WaypointFollower, DistanceToThePlannedPolyline) {
  const std::vector<Eigen::Vector3d> path = planned_path(Eigen::Vector3d::Zero(), {Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0.1, 0.1, 0)});
  EXPECT_NEAR(distance_to_polyline(Eigen::Vector3d(0.05, 0.01, 0), path), 0.01, 1e-12);
  EXPECT_NEAR(distance_to_polyline(Eigen::Vector3d(0.12, 0.05, 0), path), 0.02, 1e-12);
  EXPECT_NEAR(distance_to_polyline(Eigen::Vector3d(-0.03, -0.04, 0), path), 0.05, 1e-12);  // before the start
}

}  // namespace
}  // namespace mrnav::control
