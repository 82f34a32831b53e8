#pragma once
// Waypoints of a navigation run: the current target, an acceptance radius
// (distance over the controlled axes only: in 2D the uncontrolled axis cannot
// be corrected), how many were reached, and the planned path as a polyline for
// path-error metrics.
//
// Passing: `stop` aims at each waypoint itself, so the proportional term slows
// the capsule on the way into every acceptance ball. `fly_by` (robotics'
// fly-by waypoints) treats every waypoint but the last as a gate: the
// controller aims inside the ball at the corner cut towards the next waypoint
// (aim_m) at full push, and the waypoint counts as passed as soon as the
// estimated course since the last fix came within the radius (pass_gate),
// so the capsule turns without braking. The last waypoint is always a stop.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

namespace mrnav::control {

enum class WaypointPassing { kStop, kFlyBy };
WaypointPassing parse_waypoint_passing(std::string_view name);  // "stop" | "fly_by"; throws kInvalidInput
std::string_view to_string(WaypointPassing passing);

class WaypointFollower {
 public:
  // Throws mrnav::Error(kInvalidInput): no waypoint, non-finite ones, radius <= 0, no controlled axis.
  WaypointFollower(std::vector<Eigen::Vector3d> waypoints_m, double acceptance_radius_m,
                   std::array<bool, 3> controlled_axes = {true, true, true},
                   WaypointPassing passing = WaypointPassing::kStop);

  // Accepts the current waypoint when position_m is within the radius (then the next one is
  // current). Returns true when a waypoint was reached by this call.
  bool advance(const Eigen::Vector3d& position_m);
  // fly_by: accepts the current waypoint, unless it is the last, when the capsule's course from
  // from_m to to_m (its last fix and its estimate now) came within the radius: a fast capsule may
  // cross the ball between two frames.
  bool pass_gate(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m);
  // fly_by: whether the course from from_m to to_m comes within the current gate's radius.
  bool course_reaches_gate(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const;
  // True while the current waypoint is a fly-by gate (fly_by, and not the last).
  bool flying_by() const;
  // Where the controller steers from position_m: the current waypoint, or for a fly-by gate the
  // point at 0.85 of the radius from its centre along the bisector between the directions to
  // position_m and to the next waypoint (on the controlled axes; the centre when they are opposed).
  Eigen::Vector3d aim_m(const Eigen::Vector3d& position_m) const;

  const Eigen::Vector3d& current() const;  // the last one once done()
  std::size_t index() const { return index_; }
  std::size_t reached() const { return index_; }
  bool done() const { return index_ == waypoints_m_.size(); }
  const std::vector<Eigen::Vector3d>& waypoints() const { return waypoints_m_; }
  // Distance over the controlled axes.
  double distance_m(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  // Distance over the controlled axes from point_m to the segment [from_m, to_m].
  double distance_to_segment_m(const Eigen::Vector3d& point_m, const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const;

 private:
  std::vector<Eigen::Vector3d> waypoints_m_;
  double acceptance_radius_m_;
  Eigen::Vector3d mask_;
  WaypointPassing passing_;
  std::size_t index_ = 0;
};

// The planned path: start, then every waypoint in order.
std::vector<Eigen::Vector3d> planned_path(const Eigen::Vector3d& start_m, const std::vector<Eigen::Vector3d>& waypoints_m);

// Euclidean distance from a point to a polyline (a single vertex: the distance to it).
double distance_to_polyline(const Eigen::Vector3d& point_m, const std::vector<Eigen::Vector3d>& vertices_m);

}  // namespace mrnav::control
