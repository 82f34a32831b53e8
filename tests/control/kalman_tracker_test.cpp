#include "control/kalman_tracker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"

namespace mrnav::control {
namespace {

constexpr double kSigma_m = 2e-3;   // localiser noise per axis
constexpr double kFrame_s = 0.25;   // frame interval

TrackerOptions options() {
  TrackerOptions o;
  o.measurement_sigma_m = Eigen::Vector3d::Constant(kSigma_m);
  o.accel_sigma_m_per_s2_per_rtHz = 1e-4;  // a constant-velocity target: little process noise
  o.lost_after_misses = 3;
  return o;
}

TEST(KalmanTracker, ConvergesOnAConstantVelocityTargetBelowTheMeasurementNoise) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, kSigma_m);
  const Eigen::Vector3d p0(0.01, -0.02, 0.005), v(5e-3, -3e-3, 1e-3);
  MultiTracker tracker(options());
  tracker.initialise({p0}, 0.0);
  double sq_sum = 0.0;
  int n = 0;
  for (int k = 1; k <= 120; ++k) {
    const double t = k * kFrame_s;
    const Eigen::Vector3d truth = p0 + v * t;
    const Eigen::Vector3d z = truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    ASSERT_EQ(tracker.update(t, {z}), std::vector<int>{0});
    if (k > 60) {  // after convergence
      sq_sum += (tracker.tracks()[0].position_m() - truth).squaredNorm() / 3.0;
      ++n;
    }
  }
  // Averaging over many frames the filter's per-axis RMS error must fall well below a single
  // measurement's sigma; one sigma is the bound (a filter that just echoes detections fails it only
  // marginally, so also ask for half of it: the steady-state gain here is ~0.2).
  const double rms = std::sqrt(sq_sum / n);
  EXPECT_LT(rms, 0.5 * kSigma_m);
  EXPECT_LT((tracker.tracks()[0].velocity_m_per_s() - v).norm(), 1e-3);
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kTracking);
}

TEST(KalmanTracker, GatingRejectsAnOutlierAndCoasts) {
  MultiTracker tracker(options());
  tracker.initialise({Eigen::Vector3d::Zero()}, 0.0);
  for (int k = 1; k <= 10; ++k) tracker.update(k * kFrame_s, {Eigen::Vector3d::Zero()});
  const std::vector<int> a = tracker.update(11 * kFrame_s, {Eigen::Vector3d(0.05, 0.0, 0.0)});  // 25 sigma away
  EXPECT_EQ(a, std::vector<int>{-1});
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kCoasting);
  EXPECT_LT(tracker.tracks()[0].position_m().norm(), 1e-3);
}

// A projection measures one axis: the track moves along it and only along it (with a diagonal
// covariance), by the scalar Kalman gain P / (P + r); an innovation beyond the gate leaves it alone.
TEST(KalmanTracker, AxisUpdateCorrectsAlongItsAxisAloneAndIsGated) {
  MultiTracker tracker(options());
  tracker.initialise({Eigen::Vector3d::Zero()}, 0.0);
  const double p = tracker.tracks()[0].covariance(0, 0);  // kSigma_m^2: at t = 0 nothing is predicted
  const double r = 1e-3 * 1e-3;
  const MultiTracker::AxisUpdate u = tracker.update_along(0, 0.0, Eigen::Vector3d::UnitX(), 2e-3, 1e-3, 10.83);
  ASSERT_TRUE(u.used);
  EXPECT_NEAR(u.innovation_m, 2e-3, 1e-15);
  EXPECT_NEAR(u.mahalanobis2, 4e-6 / (p + r), 1e-9);
  const Track& t = tracker.tracks()[0];
  EXPECT_NEAR(t.position_m().x(), 2e-3 * p / (p + r), 1e-12);
  EXPECT_EQ(t.position_m().y(), 0.0);
  EXPECT_EQ(t.position_m().z(), 0.0);
  EXPECT_NEAR(t.covariance(0, 0), p * r / (p + r), 1e-15);  // the Joseph form keeps the scalar posterior
  EXPECT_NEAR(t.covariance(2, 2), p, 1e-15);                 // z is not measured
  // 20 sigma of the innovation along z: refused, the track unchanged.
  const Track before = tracker.tracks()[0];
  const MultiTracker::AxisUpdate far = tracker.update_along(0, 0.0, Eigen::Vector3d::UnitZ(), 0.05, 1e-3, 10.83);
  EXPECT_FALSE(far.used);
  EXPECT_GT(far.mahalanobis2, 10.83);
  EXPECT_EQ(tracker.tracks()[0].state, before.state);
  // A lost track is not moved by projections (only a frame's detection re-acquires it).
  for (int k = 1; k <= 3; ++k) tracker.update(k * kFrame_s, {});
  ASSERT_EQ(tracker.tracks()[0].status, TrackStatus::kLost);
  EXPECT_FALSE(tracker.update_along(0, 4 * kFrame_s, Eigen::Vector3d::UnitX(), 0.0, 1e-3, 10.83).used);
}

TEST(KalmanTracker, AssociatesTwoSeparatedTargetsWhateverTheDetectionOrder) {
  MultiTracker tracker(options());
  const Eigen::Vector3d a0(-0.05, 0.0, 0.0), b0(0.05, 0.0, 0.0), va(4e-3, 0, 0), vb(-4e-3, 0, 0);
  tracker.initialise({a0, b0}, 0.0);
  for (int k = 1; k <= 20; ++k) {
    const double t = k * kFrame_s;
    const Eigen::Vector3d a = a0 + va * t, b = b0 + vb * t;
    const bool swapped = k % 2 == 0;
    const std::vector<int> got = tracker.update(t, swapped ? std::vector<Eigen::Vector3d>{b, a} : std::vector<Eigen::Vector3d>{a, b});
    EXPECT_EQ(got, swapped ? (std::vector<int>{1, 0}) : (std::vector<int>{0, 1})) << "frame " << k;
  }
  EXPECT_NEAR(tracker.tracks()[0].position_m().x(), a0.x() + va.x() * 20 * kFrame_s, 1e-3);
  EXPECT_NEAR(tracker.tracks()[1].position_m().x(), b0.x() + vb.x() * 20 * kFrame_s, 1e-3);
}

TEST(KalmanTracker, CoastsThenTurnsLostAfterNMissesAndIsReacquired) {
  MultiTracker tracker(options());
  const Eigen::Vector3d v(2e-3, 0, 0);
  tracker.initialise({Eigen::Vector3d::Zero()}, 0.0);
  for (int k = 1; k <= 10; ++k) tracker.update(k * kFrame_s, {v * k * kFrame_s});
  const double x_before = tracker.tracks()[0].position_m().x();
  tracker.update(11 * kFrame_s, {});
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kCoasting);
  EXPECT_GT(tracker.tracks()[0].position_m().x(), x_before);  // coasting predicts along v
  tracker.update(12 * kFrame_s, {});
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kCoasting);
  tracker.update(13 * kFrame_s, {});
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kLost);
  EXPECT_EQ(tracker.tracks()[0].misses, 3u);
  // A far detection does not re-acquire it, a near one does.
  EXPECT_EQ(tracker.update(14 * kFrame_s, {Eigen::Vector3d(0.2, 0, 0)}), std::vector<int>{-1});
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kLost);
  EXPECT_EQ(tracker.update(15 * kFrame_s, {Eigen::Vector3d(0.2, 0, 0), v * 15 * kFrame_s}), std::vector<int>{1});
  EXPECT_EQ(tracker.tracks()[0].status, TrackStatus::kTracking);
}

TEST(KalmanTracker, PredictLeavesTheTrackerUnchanged) {
  MultiTracker tracker(options());
  tracker.initialise({Eigen::Vector3d::Zero()}, 0.0);
  for (int k = 1; k <= 5; ++k) tracker.update(k * kFrame_s, {Eigen::Vector3d(1e-3 * k, 0, 0)});
  const Track before = tracker.tracks()[0];
  const std::vector<Track> ahead = tracker.predict(10.0);
  EXPECT_EQ(tracker.tracks()[0].time_s, before.time_s);
  EXPECT_EQ(tracker.tracks()[0].state, before.state);
  EXPECT_NEAR(ahead[0].position_m().x(), before.position_m().x() + before.velocity_m_per_s().x() * (10.0 - before.time_s), 1e-12);
  EXPECT_THROW(tracker.update(0.1, {}), Error);  // backwards in time
}

TEST(KalmanTracker, RejectsBadOptions) {
  TrackerOptions o;
  o.gate_chi2 = 0.0;
  EXPECT_THROW(MultiTracker{o}, Error);
  o = {};
  o.lost_after_misses = 0;
  EXPECT_THROW(MultiTracker{o}, Error);
}

}  // namespace
}  // namespace mrnav::control
