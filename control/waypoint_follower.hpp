#pragma once
// Waypoints of a navigation run: the current target, an acceptance radius
// (distance over the controlled axes only: in 2D the uncontrolled axis cannot
// be corrected), how many were reached, and the planned path as a polyline for
// path-error metrics.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <vector>

namespace mrnav::control {

class WaypointFollower {
 public:
  // Throws mrnav::Error(kInvalidInput): no waypoint, non-finite ones, radius <= 0, no controlled axis.
  WaypointFollower(std::vector<Eigen::Vector3d> waypoints_m, double acceptance_radius_m,
                   std::array<bool, 3> controlled_axes = {true, true, true});

  // Accepts the current waypoint when position_m is within the radius (then the next one is
  // current). Returns true when a waypoint was reached by this call.
  bool advance(const Eigen::Vector3d& position_m);

  const Eigen::Vector3d& current() const;  // the last one once done()
  std::size_t index() const { return index_; }
  std::size_t reached() const { return index_; }
  bool done() const { return index_ == waypoints_m_.size(); }
  const std::vector<Eigen::Vector3d>& waypoints() const { return waypoints_m_; }
  // Distance over the controlled axes.
  double distance_m(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

 private:
  std::vector<Eigen::Vector3d> waypoints_m_;
  double acceptance_radius_m_;
  Eigen::Vector3d mask_;
  std::size_t index_ = 0;
};

// The planned path: start, then every waypoint in order.
std::vector<Eigen::Vector3d> planned_path(const Eigen::Vector3d& start_m, const std::vector<Eigen::Vector3d>& waypoints_m);

// Euclidean distance from a point to a polyline (a single vertex: the distance to it).
double distance_to_polyline(const Eigen::Vector3d& point_m, const std::vector<Eigen::Vector3d>& vertices_m);

}  // namespace mrnav::control
