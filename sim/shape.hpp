#pragma once
// Solid shapes of phantom bodies and magnetic objects, in the scanner frame
// (metres). A cylinder's or capsule's axis is a unit vector; box and cuboid
// edges are along x, y, z.

#include <Eigen/Core>
#include <string>

#include "core/json.hpp"

namespace mrnav::sim {

struct Shape {
  enum class Kind { kBox, kSphere, kCylinder, kEllipsoid, kCapsule };
  Kind kind = Kind::kBox;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  // box: edge lengths; ellipsoid: semi-axes
  double radius_m = 0.0;                             // sphere, cylinder, capsule
  double length_m = 0.0;                             // cylinder: height; capsule: total tip-to-tip length
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   // cylinder, capsule

  bool contains(const Eigen::Vector3d& p_m) const;
  double volume_m3() const;
  // Axis-aligned bounding box.
  Eigen::Vector3d min_corner_m() const;
  Eigen::Vector3d max_corner_m() const;
};

std::string shape_name(Shape::Kind kind);

// Reads {"shape": ..., "center_mm", "size_mm" | "radius_mm" | "length_mm" | "axis"}; keys are
// consumed from `reader` (the caller owns finish()). `allowed` lists the shape names accepted.
Shape read_shape(json::ObjectReader& reader, const std::string& where, const std::string& allowed);
json::Json shape_to_json(const Shape& s);

}  // namespace mrnav::sim
