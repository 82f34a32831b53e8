#pragma once
// A local feature as every detector returns it (thesis 5.1.3): an oriented
// ellipse with a scale, so that detectors combine by union (eq. 5.15).

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace mrnav::reg {

struct Feature {
  // Pixel coordinates: x = column, y = row, the centre of the top-left pixel at (0, 0).
  Eigen::Vector2d position_px = Eigen::Vector2d::Zero();
  // The ellipse {p : (p - c)^T shape^-1 (p - c) <= 1} at one scale unit; isotropic
  // features have shape = scale^2 I. det(shape) = scale_px^4 always.
  Eigen::Matrix2d shape = Eigen::Matrix2d::Identity();
  double scale_px = 1.0;  // sigma of the detection (the characteristic scale)
  // Dominant orientation in image coordinates (atan2(dy, dx), y down), rad;
  // NaN until a detector or assign_orientations() sets it.
  double orientation_rad = std::numeric_limits<double>::quiet_NaN();
  double response = 0.0;  // detector strength, larger is stronger
  int detector = 0;       // index of the detector in the union that found it

  bool has_orientation() const { return std::isfinite(orientation_rad); }
  // An isotropic feature of scale sigma.
  static Feature circle(double x, double y, double sigma, double response = 0.0);
};

using Features = std::vector<Feature>;

}  // namespace mrnav::reg
