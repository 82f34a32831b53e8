#include "mri/encoding.hpp"

#include "core/error.hpp"

namespace mrnav::mri {

PlaneAxes plane_axes(Plane plane) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(), z = Eigen::Vector3d::UnitZ();
  switch (plane) {
    case Plane::kAxial: return {x, y, z};
    case Plane::kCoronal: return {x, z, y};
    case Plane::kSagittal: return {y, z, x};
  }
  return {x, y, z};
}

Plane parse_plane(const std::string& name) {
  if (name == "axial") return Plane::kAxial;
  if (name == "coronal") return Plane::kCoronal;
  if (name == "sagittal") return Plane::kSagittal;
  throw Error(ErrorCode::kInvalidInput, "plane \"" + name + "\": expected axial, coronal or sagittal");
}

std::string plane_name(Plane plane) {
  switch (plane) {
    case Plane::kAxial: return "axial";
    case Plane::kCoronal: return "coronal";
    case Plane::kSagittal: return "sagittal";
  }
  return "axial";
}

}  // namespace mrnav::mri
