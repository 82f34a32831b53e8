#include "control/kalman_tracker.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>

#include "control/value_checks.hpp"
#include "core/error.hpp"

namespace mrnav::control {
namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Matrix36 = Eigen::Matrix<double, 3, 6>;

Matrix36 observation() {
  Matrix36 h = Matrix36::Zero();
  h.leftCols<3>().setIdentity();
  return h;
}

}  // namespace

void validate_tracker_options(const TrackerOptions& o, const std::string_view where) {
  using detail::require_positive;
  const std::string w(where);
  require_positive(o.accel_sigma_m_per_s2_per_rtHz, w + ".accel_sigma_m_per_s2_per_rtHz");
  for (int a = 0; a < 3; ++a) require_positive(o.measurement_sigma_m[a], w + ".measurement_sigma_m");
  require_positive(o.initial_velocity_sigma_m_per_s, w + ".initial_velocity_sigma_m_per_s");
  require_positive(o.gate_chi2, w + ".gate_chi2");
  if (o.lost_after_misses == 0) throw Error(ErrorCode::kInvalidInput, w + ".lost_after_misses: must be at least 1");
  require_positive(o.reacquire_radius_m, w + ".reacquire_radius_m");
}

std::string_view to_string(TrackStatus status) {
  switch (status) {
    case TrackStatus::kTracking: return "tracking";
    case TrackStatus::kCoasting: return "coasting";
    case TrackStatus::kLost: return "lost";
  }
  return "unknown";
}

MultiTracker::MultiTracker(TrackerOptions options) : options_(options) { validate_tracker_options(options_); }

void MultiTracker::start(Track& track, const Eigen::Vector3d& position_m, double t_s) const {
  track.state.setZero();
  track.state.head<3>() = position_m;
  track.covariance.setZero();
  track.covariance.topLeftCorner<3, 3>() = options_.measurement_sigma_m.cwiseAbs2().asDiagonal();
  track.covariance.bottomRightCorner<3, 3>().diagonal().setConstant(std::pow(options_.initial_velocity_sigma_m_per_s, 2));
  track.time_s = t_s;
  track.status = TrackStatus::kTracking;
  track.misses = 0;
}

void MultiTracker::initialise(std::vector<Eigen::Vector3d> positions_m, double t_s) {
  tracks_.assign(positions_m.size(), Track{});
  for (std::size_t i = 0; i < positions_m.size(); ++i) {
    tracks_[i].id = i;
    start(tracks_[i], positions_m[i], t_s);
  }
}

void MultiTracker::predict_in_place(Track& track, double t_s) const {
  if (track.status == TrackStatus::kLost) return;  // held where it was lost
  const double dt = t_s - track.time_s;
  if (dt < -1e-12)
    throw Error(ErrorCode::kInvalidInput, "tracker: time " + std::to_string(t_s) + " s precedes the track's " +
                                              std::to_string(track.time_s) + " s");
  if (dt <= 0.0) return;
  Matrix6 f = Matrix6::Identity();
  f.topRightCorner<3, 3>().diagonal().setConstant(dt);
  const double q = options_.accel_sigma_m_per_s2_per_rtHz * options_.accel_sigma_m_per_s2_per_rtHz;
  Matrix6 noise = Matrix6::Zero();
  noise.topLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt * dt / 3.0);
  noise.topRightCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2.0);
  noise.bottomLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2.0);
  noise.bottomRightCorner<3, 3>().diagonal().setConstant(q * dt);
  track.state = f * track.state;
  track.covariance = f * track.covariance * f.transpose() + noise;
  track.time_s = t_s;
}

void MultiTracker::correct(Track& track, const Eigen::Vector3d& detection_m) const {
  const Matrix36 h = observation();
  const Eigen::Matrix3d innovation_cov =
      h * track.covariance * h.transpose() + Eigen::Matrix3d(options_.measurement_sigma_m.cwiseAbs2().asDiagonal());
  const Eigen::Matrix<double, 6, 3> gain = track.covariance * h.transpose() * innovation_cov.inverse();
  track.state += gain * (detection_m - h * track.state);
  // Joseph form: stays symmetric positive definite.
  const Matrix6 i_kh = Matrix6::Identity() - gain * h;
  track.covariance = i_kh * track.covariance * i_kh.transpose() +
                     gain * Eigen::Matrix3d(options_.measurement_sigma_m.cwiseAbs2().asDiagonal()) * gain.transpose();
  track.status = TrackStatus::kTracking;
  track.misses = 0;
}

std::vector<int> MultiTracker::update(double t_s, const std::vector<Eigen::Vector3d>& detections_m) {
  for (Track& t : tracks_) predict_in_place(t, t_s);

  // Global nearest neighbour, greedy on gated Mahalanobis distances (few targets).
  const Matrix36 h = observation();
  const Eigen::Matrix3d r = options_.measurement_sigma_m.cwiseAbs2().asDiagonal();
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;  // d^2, track, detection
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    const Track& t = tracks_[i];
    if (t.status == TrackStatus::kLost) continue;
    const Eigen::LDLT<Eigen::Matrix3d> s(h * t.covariance * h.transpose() + r);
    for (std::size_t j = 0; j < detections_m.size(); ++j) {
      const Eigen::Vector3d y = detections_m[j] - t.position_m();
      const double d2 = y.dot(s.solve(y));
      if (d2 <= options_.gate_chi2) pairs.emplace_back(d2, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> assigned(tracks_.size(), -1);
  std::vector<bool> used(detections_m.size(), false);
  for (const auto& [d2, i, j] : pairs) {
    if (assigned[i] >= 0 || used[j]) continue;
    assigned[i] = static_cast<int>(j);
    used[j] = true;
  }

  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    Track& t = tracks_[i];
    if (assigned[i] >= 0) {
      correct(t, detections_m[static_cast<std::size_t>(assigned[i])]);
    } else if (t.status != TrackStatus::kLost) {
      ++t.misses;
      t.status = t.misses >= options_.lost_after_misses ? TrackStatus::kLost : TrackStatus::kCoasting;
    }
  }

  // Re-acquisition: each lost track takes the free detection nearest its last estimate.
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    Track& t = tracks_[i];
    if (t.status != TrackStatus::kLost || assigned[i] >= 0) continue;
    double best = options_.reacquire_radius_m;
    int best_j = -1;
    for (std::size_t j = 0; j < detections_m.size(); ++j) {
      const double d = (detections_m[j] - t.position_m()).norm();
      if (!used[j] && d <= best) {
        best = d;
        best_j = static_cast<int>(j);
      }
    }
    if (best_j < 0) continue;
    used[static_cast<std::size_t>(best_j)] = true;
    assigned[i] = best_j;
    start(t, detections_m[static_cast<std::size_t>(best_j)], t_s);
  }
  return assigned;
}

MultiTracker::AxisUpdate MultiTracker::update_along(std::size_t index, double t_s, const Eigen::Vector3d& axis,
                                                    double position_m, double sigma_m, double gate_chi2) {
  Track& t = tracks_.at(index);
  AxisUpdate u;
  if (t.status == TrackStatus::kLost) return u;
  predict_in_place(t, t_s);
  Eigen::Matrix<double, 1, 6> h = Eigen::Matrix<double, 1, 6>::Zero();
  h.head<3>() = axis.transpose();
  const double r = sigma_m * sigma_m;
  const double s = (h * t.covariance * h.transpose())(0, 0) + r;
  u.innovation_m = position_m - (h * t.state)(0, 0);
  u.mahalanobis2 = u.innovation_m * u.innovation_m / s;
  if (!(u.mahalanobis2 <= gate_chi2)) return u;
  const Eigen::Matrix<double, 6, 1> gain = t.covariance * h.transpose() / s;
  t.state += gain * u.innovation_m;
  const Matrix6 i_kh = Matrix6::Identity() - gain * h;  // Joseph form, as correct()
  t.covariance = i_kh * t.covariance * i_kh.transpose() + gain * r * gain.transpose();
  t.status = TrackStatus::kTracking;
  t.misses = 0;
  u.used = true;
  return u;
}

std::vector<Track> MultiTracker::predict(double t_s) const {
  std::vector<Track> out = tracks_;
  for (Track& t : out) predict_in_place(t, t_s);
  return out;
}

}  // namespace mrnav::control
