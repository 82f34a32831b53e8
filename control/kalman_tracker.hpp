#pragma once
// Tracking of capsules in the localiser's detections: a constant-velocity
// Kalman filter per target in 3D, Mahalanobis gating, global-nearest-neighbour
// association of several detections to several tracks, coasting through missed
// detections and a lost state after `lost_after_misses` misses in a row.
//
// State (p, v) in patient LPS [m, m/s]. Process noise: white acceleration of
// spectral density q = accel_sigma^2 per axis, so over dt
//   Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]].

#include <Eigen/Core>
#include <cstddef>
#include <string_view>
#include <vector>

namespace mrnav::control {

struct TrackerOptions {
  double accel_sigma_m_per_s2_per_rtHz = 2e-3;                  // sqrt of q [m s^-3/2]
  Eigen::Vector3d measurement_sigma_m = Eigen::Vector3d::Constant(2e-3);  // localiser noise per axis
  double initial_velocity_sigma_m_per_s = 0.01;                // prior on v of a new track
  double gate_chi2 = 16.27;      // Mahalanobis^2 gate: chi-square, 3 dof, p = 0.999
  std::size_t lost_after_misses = 5;
  double reacquire_radius_m = 0.03;  // a lost track takes an unassigned detection this close to its last estimate
};

// Throws mrnav::Error(kInvalidInput) naming the field for non-positive values.
void validate_tracker_options(const TrackerOptions& options, const std::string_view where = "tracker");

enum class TrackStatus { kTracking, kCoasting, kLost };
std::string_view to_string(TrackStatus status);  // "tracking" | "coasting" | "lost"

struct Track {
  std::size_t id = 0;  // index in initialise()'s positions
  Eigen::Matrix<double, 6, 1> state = Eigen::Matrix<double, 6, 1>::Zero();        // p [m], v [m/s]
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  double time_s = 0.0;  // of the state
  TrackStatus status = TrackStatus::kTracking;
  std::size_t misses = 0;  // consecutive updates without a detection

  Eigen::Vector3d position_m() const { return state.head<3>(); }
  Eigen::Vector3d velocity_m_per_s() const { return state.tail<3>(); }
};

class MultiTracker {
 public:
  explicit MultiTracker(TrackerOptions options = {});

  // One track per position (at rest, position covariance from the measurement noise).
  void initialise(std::vector<Eigen::Vector3d> positions_m, double t_s);

  // Predicts every live track to t_s, associates the detections (gated, nearest first) and
  // corrects; unmatched tracks coast, and turn lost after lost_after_misses misses. A lost
  // track is re-acquired by the unassigned detection nearest its last estimate (within
  // reacquire_radius_m). Returns the detection index per track, -1 for none. t_s must not
  // precede the tracks' time (kInvalidInput).
  std::vector<int> update(double t_s, const std::vector<Eigen::Vector3d>& detections_m);

  // One 1D measurement of track `index` (a projection): its position along the unit `axis` is
  // `position_m` with standard deviation sigma_m. The track is predicted to t_s; the measurement
  // corrects it (H = [axis^T 0]) when its innovation's Mahalanobis^2 is within gate_chi2, and then
  // counts as a detection (tracking, no misses). A lost track is left as it is.
  struct AxisUpdate {
    bool used = false;
    double innovation_m = 0.0;   // measured - predicted, along the axis
    double mahalanobis2 = 0.0;   // innovation^2 / its variance
  };
  AxisUpdate update_along(std::size_t index, double t_s, const Eigen::Vector3d& axis, double position_m, double sigma_m,
                          double gate_chi2);

  // The tracks predicted to t_s (lost ones as they were); the tracker is unchanged.
  std::vector<Track> predict(double t_s) const;

  const std::vector<Track>& tracks() const { return tracks_; }
  const TrackerOptions& options() const { return options_; }

 private:
  void predict_in_place(Track& track, double t_s) const;
  void correct(Track& track, const Eigen::Vector3d& detection_m) const;
  void start(Track& track, const Eigen::Vector3d& position_m, double t_s) const;

  TrackerOptions options_;
  std::vector<Track> tracks_;
};

}  // namespace mrnav::control
