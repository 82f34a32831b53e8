#include "control/igtl_plane.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"

namespace mrnav::control::igtl {

std::string plane_device(std::size_t n) { return "PLANE_" + std::to_string(n); }

std::optional<std::size_t> plane_index(const std::string& device) {
  for (std::size_t n = 0; n < kScanPlanes; ++n)
    if (device == plane_device(n)) return n;
  return std::nullopt;
}

Pose plane_pose(const mri::Encoding& e) {
  const mri::PlaneAxes ax = mri::plane_axes(e.plane);
  Pose p;
  p.rotation << ax.read, ax.phase, ax.slice;
  p.translation_m = e.center_m;
  return p;
}

PlaneSnap snap_plane(const Pose& pose, const PlaneSnapOptions& o) {
  PlaneSnap out;
  std::ostringstream why;
  why.precision(4);
  if (!pose.rotation.allFinite() || !pose.translation_m.allFinite()) {
    out.refusal = "not finite";
    return out;
  }
  const double skew = (pose.rotation.transpose() * pose.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (skew > o.orthonormal_tolerance) {
    out.refusal = "not orthonormal";
    why << "|R^T R - I| = " << skew << " > " << o.orthonormal_tolerance;
    out.detail = why.str();
    return out;
  }
  // Each column must lie along one scanner axis; the third (the slice normal) names the plane.
  const double min_cos = std::cos(o.max_tilt_rad);
  int axis_of[3] = {-1, -1, -1};
  for (int c = 0; c < 3; ++c) {
    Eigen::Index a = 0;
    const double along = pose.rotation.col(c).normalized().cwiseAbs().maxCoeff(&a);
    if (along < min_cos) {
      out.refusal = "oblique";
      why << "column " << c << " is " << units::rad_to_deg(std::acos(std::min(1.0, along)))
          << " deg from the nearest scanner axis (at most " << units::rad_to_deg(o.max_tilt_rad) << ")";
      out.detail = why.str();
      return out;
    }
    axis_of[c] = static_cast<int>(a);
  }
  if (axis_of[0] == axis_of[1]) {  // cannot happen for an orthonormal matrix; kept for the reader
    out.refusal = "not orthonormal";
    return out;
  }
  const double offset_m = pose.translation_m.norm();
  if (offset_m > o.max_center_offset_m) {
    out.refusal = "outside the field of view";
    why << "centre " << offset_m * 1e3 << " mm from the isocentre (at most " << o.max_center_offset_m * 1e3 << ")";
    out.detail = why.str();
    return out;
  }
  ScanPlane p;
  // plane_axes: axial slice z, coronal slice y, sagittal slice x.
  p.plane = axis_of[2] == 2 ? mri::Plane::kAxial : axis_of[2] == 1 ? mri::Plane::kCoronal : mri::Plane::kSagittal;
  p.center_m = pose.translation_m;
  out.plane = p;
  return out;
}

PlaneFollower::PlaneFollower(const mri::Encoding& prescribed, double recentre_m)
    : prescribed_(prescribed), pose_(plane_pose(prescribed)) {
  const int encoded = prescribed.is_3d() ? 3 : 2;  // a 2D frame does not measure the through-plane position
  for (int a = 0; a < 3; ++a) {
    const std::size_t ua = static_cast<std::size_t>(a);
    voxel_m_[a] = prescribed.fov_m[a] / static_cast<double>(std::max<std::size_t>(1, prescribed.matrix[ua]));
    if (a >= encoded) threshold_m_[a] = std::numeric_limits<double>::infinity();
    else threshold_m_[a] = recentre_m < 0.0 ? 0.25 * prescribed.fov_m[a] : recentre_m;
  }
  if (!(voxel_m_.minCoeff() > 0.0)) throw Error(ErrorCode::kInvalidInput, "plane follower: a zero field of view");
}

void PlaneFollower::reset() {
  recentred_ = (pose_.translation_m - prescribed_.center_m).norm() > 1e-9;
  if (recentred_) ++recentres_;
  pose_ = plane_pose(prescribed_);
}

const Pose& PlaneFollower::update(const Eigen::Vector3d& estimate_m) {
  recentred_ = false;
  if (!estimate_m.allFinite()) return pose_;
  const Eigen::Matrix3d axes = pose_.rotation;  // columns read, phase, slice
  const Eigen::Vector3d off = axes.transpose() * (estimate_m - pose_.translation_m);
  bool move = false;
  for (int a = 0; a < 3; ++a) move = move || std::abs(off[a]) > threshold_m_[a] || threshold_m_[a] == 0.0;
  if (!move) return pose_;
  // The new centre: the estimate along the followed axes, on the prescribed voxel grid.
  const Eigen::Vector3d from_prescribed = axes.transpose() * (estimate_m - prescribed_.center_m);
  Eigen::Vector3d logical = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a)
    if (std::isfinite(threshold_m_[a])) logical[a] = std::round(from_prescribed[a] / voxel_m_[a]) * voxel_m_[a];
  const Eigen::Vector3d center = prescribed_.center_m + axes * logical;
  if ((center - pose_.translation_m).norm() > 1e-9) {
    pose_.translation_m = center;
    recentred_ = true;
    ++recentres_;
  }
  return pose_;
}

}  // namespace mrnav::control::igtl
