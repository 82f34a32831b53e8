#include "sim/shape.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace mrnav::sim {
namespace {

// Scenes live in a scanner's bore (< 1 m across): a coordinate or length
// beyond this is a mistake, and would size the field grid and the spins.
constexpr int kMaxExtent_mm = 2000;

Eigen::Vector3d vec3_mm(const std::vector<double>& v, const std::string& where) {
  if (v.size() != 3) throw Error(ErrorCode::kInvalidInput, where + ": expected 3 numbers [x, y, z] in mm");
  for (double x : v)
    if (!std::isfinite(x) || std::abs(x) > kMaxExtent_mm)
      throw Error(ErrorCode::kInvalidInput,
                  where + ": expected coordinates within +-" + std::to_string(kMaxExtent_mm) + " mm, got " + std::to_string(x));
  return Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
}

double positive_mm(double v, const std::string& where) {
  if (!(v > 0.0) || !std::isfinite(v) || v > kMaxExtent_mm)
    throw Error(ErrorCode::kInvalidInput,
                where + ": expected a length in (0, " + std::to_string(kMaxExtent_mm) + "] mm, got " + std::to_string(v));
  return v * 1e-3;
}

// Half-extent of a cylinder (radius r, half-height h, unit axis a) along coordinate e.
double cylinder_half_extent(double r, double h, const Eigen::Vector3d& a, int e) {
  return h * std::abs(a[e]) + r * std::sqrt(std::max(0.0, 1.0 - a[e] * a[e]));
}

}  // namespace

std::string shape_name(Shape::Kind kind) {
  switch (kind) {
    case Shape::Kind::kBox: return "box";
    case Shape::Kind::kSphere: return "sphere";
    case Shape::Kind::kCylinder: return "cylinder";
    case Shape::Kind::kEllipsoid: return "ellipsoid";
    case Shape::Kind::kCapsule: return "capsule";
  }
  return "box";
}

bool Shape::contains(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - center_m;
  switch (kind) {
    case Kind::kBox: return (d.cwiseAbs() - 0.5 * size_m).maxCoeff() <= 0.0;
    case Kind::kSphere: return d.squaredNorm() <= radius_m * radius_m;
    case Kind::kEllipsoid: return d.cwiseQuotient(size_m).squaredNorm() <= 1.0;
    case Kind::kCylinder: {
      const double along = d.dot(axis);
      return std::abs(along) <= 0.5 * length_m && (d - along * axis).squaredNorm() <= radius_m * radius_m;
    }
    case Kind::kCapsule: {  // cylinder of length L - 2r with hemispherical ends
      const double half_core = std::max(0.0, 0.5 * length_m - radius_m);
      const double along = std::clamp(d.dot(axis), -half_core, half_core);
      return (d - along * axis).squaredNorm() <= radius_m * radius_m;
    }
  }
  return false;
}

double Shape::volume_m3() const {
  switch (kind) {
    case Kind::kBox: return size_m.prod();
    case Kind::kSphere: return 4.0 / 3.0 * kPi * std::pow(radius_m, 3);
    case Kind::kEllipsoid: return 4.0 / 3.0 * kPi * size_m.prod();
    case Kind::kCylinder: return kPi * radius_m * radius_m * length_m;
    case Kind::kCapsule:
      return kPi * radius_m * radius_m * std::max(0.0, length_m - 2.0 * radius_m) +
             4.0 / 3.0 * kPi * std::pow(radius_m, 3);
  }
  return 0.0;
}

Eigen::Vector3d Shape::max_corner_m() const {
  Eigen::Vector3d half;
  for (int e = 0; e < 3; ++e) {
    switch (kind) {
      case Kind::kBox: half[e] = 0.5 * size_m[e]; break;
      case Kind::kSphere: half[e] = radius_m; break;
      case Kind::kEllipsoid: half[e] = size_m[e]; break;
      case Kind::kCylinder: half[e] = cylinder_half_extent(radius_m, 0.5 * length_m, axis, e); break;
      case Kind::kCapsule:
        half[e] = std::max(0.0, 0.5 * length_m - radius_m) * std::abs(axis[e]) + radius_m;
        break;
    }
  }
  return center_m + half;
}

Eigen::Vector3d Shape::min_corner_m() const { return 2.0 * center_m - max_corner_m(); }

Shape read_shape(json::ObjectReader& r, const std::string& where, const std::string& allowed) {
  Shape s;
  const std::string name = r.required<std::string>("shape");
  const std::array<std::pair<const char*, Shape::Kind>, 8> names{{{"box", Shape::Kind::kBox},
                                                                  {"cuboid", Shape::Kind::kBox},
                                                                  {"cube", Shape::Kind::kBox},
                                                                  {"sphere", Shape::Kind::kSphere},
                                                                  {"cylinder", Shape::Kind::kCylinder},
                                                                  {"disc", Shape::Kind::kCylinder},
                                                                  {"ellipsoid", Shape::Kind::kEllipsoid},
                                                                  {"capsule", Shape::Kind::kCapsule}}};
  bool known = false;
  for (const auto& [n, k] : names)
    if (name == n && (", " + allowed + ",").find(", " + name + ",") != std::string::npos) {
      s.kind = k;
      known = true;
    }
  if (!known)
    throw Error(ErrorCode::kInvalidInput, where + ".shape: unknown shape \"" + name + "\" (expected " + allowed + ")");
  std::vector<double> center{0, 0, 0};
  r.optional("center_mm", center);
  s.center_m = vec3_mm(center, where + ".center_mm");
  switch (s.kind) {
    case Shape::Kind::kBox: {
      if (name == "cube") {
        s.size_m = Eigen::Vector3d::Constant(positive_mm(r.required<double>("size_mm"), where + ".size_mm"));
      } else {
        s.size_m = vec3_mm(r.required<std::vector<double>>("size_mm"), where + ".size_mm");
        for (int e = 0; e < 3; ++e) positive_mm(s.size_m[e] * 1e3, where + ".size_mm");
      }
      break;
    }
    case Shape::Kind::kSphere: s.radius_m = positive_mm(r.required<double>("radius_mm"), where + ".radius_mm"); break;
    case Shape::Kind::kEllipsoid:
      s.size_m = vec3_mm(r.required<std::vector<double>>("semi_axes_mm"), where + ".semi_axes_mm");
      for (int e = 0; e < 3; ++e) positive_mm(s.size_m[e] * 1e3, where + ".semi_axes_mm");
      break;
    case Shape::Kind::kCylinder:
    case Shape::Kind::kCapsule: {
      s.radius_m = positive_mm(r.required<double>("radius_mm"), where + ".radius_mm");
      s.length_m = positive_mm(r.required<double>("length_mm"), where + ".length_mm");
      std::vector<double> axis{0, 0, 1};
      r.optional("axis", axis);
      if (axis.size() != 3 || Eigen::Vector3d(axis[0], axis[1], axis[2]).norm() < 1e-12)
        throw Error(ErrorCode::kInvalidInput, where + ".axis: expected a non-zero vector [x, y, z]");
      s.axis = Eigen::Vector3d(axis[0], axis[1], axis[2]).normalized();
      if (s.kind == Shape::Kind::kCapsule && s.length_m < 2.0 * s.radius_m)
        throw Error(ErrorCode::kInvalidInput, where + ".length_mm: a capsule is at least as long as its diameter");
      break;
    }
  }
  return s;
}

json::Json shape_to_json(const Shape& s) {
  json::Json j{{"shape", shape_name(s.kind)},
               {"center_mm", {s.center_m.x() * 1e3, s.center_m.y() * 1e3, s.center_m.z() * 1e3}}};
  switch (s.kind) {
    case Shape::Kind::kBox: j["size_mm"] = {s.size_m.x() * 1e3, s.size_m.y() * 1e3, s.size_m.z() * 1e3}; break;
    case Shape::Kind::kEllipsoid:
      j["semi_axes_mm"] = {s.size_m.x() * 1e3, s.size_m.y() * 1e3, s.size_m.z() * 1e3};
      break;
    case Shape::Kind::kSphere: j["radius_mm"] = s.radius_m * 1e3; break;
    case Shape::Kind::kCylinder:
    case Shape::Kind::kCapsule:
      j["radius_mm"] = s.radius_m * 1e3;
      j["length_mm"] = s.length_m * 1e3;
      j["axis"] = {s.axis.x(), s.axis.y(), s.axis.z()};
      break;
  }
  return j;
}

}  // namespace mrnav::sim
