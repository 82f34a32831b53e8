#include "control/waypoint_follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace mrnav::control {
namespace {

// A fly-by gate is aimed at this fraction of the radius from its centre: near the boundary for a short
// route, with a margin of 0.15 r (3 mm in the 20 mm balls of the parcours, about twice the loop's
// mean localisation error). On the parcours (one run each): 0.85 laps in 31.7 s, passing its three
// gates within 16.4, 19.4 and 17.4 mm of their centres; 0.6 in 32.8 s within 11-12 mm.
constexpr double kGateAimFraction = 0.85;

}  // namespace

WaypointPassing parse_waypoint_passing(std::string_view name) {
  if (name == "stop") return WaypointPassing::kStop;
  if (name == "fly_by") return WaypointPassing::kFlyBy;
  throw Error(ErrorCode::kInvalidInput, "waypoint_passing: \"" + std::string(name) + "\": expected stop or fly_by");
}

std::string_view to_string(WaypointPassing passing) { return passing == WaypointPassing::kStop ? "stop" : "fly_by"; }

WaypointFollower::WaypointFollower(std::vector<Eigen::Vector3d> waypoints_m, double acceptance_radius_m,
                                   std::array<bool, 3> controlled_axes, WaypointPassing passing)
    : waypoints_m_(std::move(waypoints_m)), acceptance_radius_m_(acceptance_radius_m), passing_(passing) {
  if (waypoints_m_.empty()) throw Error(ErrorCode::kInvalidInput, "waypoints_m: at least one waypoint is needed");
  for (std::size_t i = 0; i < waypoints_m_.size(); ++i)
    if (!waypoints_m_[i].allFinite())
      throw Error(ErrorCode::kInvalidInput, "waypoints_m[" + std::to_string(i) + "]: must be finite");
  if (!std::isfinite(acceptance_radius_m_) || acceptance_radius_m_ <= 0.0)
    throw Error(ErrorCode::kInvalidInput, "acceptance_radius_m: must be positive");
  for (int a = 0; a < 3; ++a) mask_[a] = controlled_axes[static_cast<std::size_t>(a)] ? 1.0 : 0.0;
  if (mask_.sum() == 0.0) throw Error(ErrorCode::kInvalidInput, "controlled_axes: at least one axis must be controlled");
}

double WaypointFollower::distance_m(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  return (a - b).cwiseProduct(mask_).norm();
}

bool WaypointFollower::advance(const Eigen::Vector3d& position_m) {
  if (done() || distance_m(position_m, waypoints_m_[index_]) > acceptance_radius_m_) return false;
  ++index_;
  return true;
}

bool WaypointFollower::flying_by() const {
  return passing_ == WaypointPassing::kFlyBy && index_ + 1 < waypoints_m_.size();
}

double WaypointFollower::distance_to_segment_m(const Eigen::Vector3d& point_m, const Eigen::Vector3d& from_m,
                                               const Eigen::Vector3d& to_m) const {
  const Eigen::Vector3d p = point_m.cwiseProduct(mask_);
  return distance_to_polyline(p, {from_m.cwiseProduct(mask_), to_m.cwiseProduct(mask_)});
}

bool WaypointFollower::course_reaches_gate(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const {
  return flying_by() && distance_to_segment_m(waypoints_m_[index_], from_m, to_m) <= acceptance_radius_m_;
}

bool WaypointFollower::pass_gate(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) {
  if (!course_reaches_gate(from_m, to_m)) return false;
  ++index_;
  return true;
}

Eigen::Vector3d WaypointFollower::aim_m(const Eigen::Vector3d& position_m) const {
  if (!flying_by()) return current();
  const Eigen::Vector3d& centre = waypoints_m_[index_];
  const Eigen::Vector3d from = (position_m - centre).cwiseProduct(mask_), to = (waypoints_m_[index_ + 1] - centre).cwiseProduct(mask_);
  if (from.norm() == 0.0 || to.norm() == 0.0) return centre;
  const Eigen::Vector3d bisector = from.normalized() + to.normalized();
  // Opposed directions: the straight line runs through the centre already.
  if (bisector.norm() < 1e-6) return centre;
  return centre + kGateAimFraction * acceptance_radius_m_ * bisector.normalized();
}

const Eigen::Vector3d& WaypointFollower::current() const {
  return waypoints_m_[std::min(index_, waypoints_m_.size() - 1)];
}

std::vector<Eigen::Vector3d> planned_path(const Eigen::Vector3d& start_m, const std::vector<Eigen::Vector3d>& waypoints_m) {
  std::vector<Eigen::Vector3d> path{start_m};
  path.insert(path.end(), waypoints_m.begin(), waypoints_m.end());
  return path;
}

double distance_to_polyline(const Eigen::Vector3d& point_m, const std::vector<Eigen::Vector3d>& vertices_m) {
  if (vertices_m.empty()) return std::numeric_limits<double>::infinity();
  double best = (point_m - vertices_m.front()).norm();
  for (std::size_t i = 1; i < vertices_m.size(); ++i) {
    const Eigen::Vector3d a = vertices_m[i - 1], ab = vertices_m[i] - a;
    const double len2 = ab.squaredNorm();
    const double u = len2 > 0.0 ? std::clamp((point_m - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (point_m - (a + u * ab)).norm());
  }
  return best;
}

}  // namespace mrnav::control
