#pragma once
// Cross-section widths of a planar object along its first principal axis
// (cnt-sem's third feature, not in the thesis): the object's pixel centres
// projected onto the axis fall into bins one pixel side long; a bin's count
// is the object's width there in pixels. A tube gives a flat profile; a blob
// on it (material attached, a particle it touches) a bump. width_excess is
// the share of the object's pixels beyond twice the median width,
//   sum_b max(0, n_b - 2 median(n)) / n,
// 0 for a tube of any width, length, orientation and pixel size (it is a
// ratio), and large where a particle wider than the tube holds much of the
// object. In the generated scenes: isolated CNTs (also with material or
// conical) <= 0.05, a CNT merged with a particle it touches >= 0.08 when its
// PC_E is above 0.95 (docs/classify.md).

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "classify/connected_components.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

// Pixel counts per bin along `axis_patient` (unit, in the image plane), the
// projections t = axis . (p - centroid) [m] of the pixel centres p binned from
// t_min_m in steps of sqrt(pixel area). t_min_m / t_max_m: the extreme
// projections (object_features.hpp's endpoints). One-slice geometry only.
std::vector<std::uint32_t> axial_width_profile(const Component& component, const VolumeGeometry& geometry,
                                               const Eigen::Vector3d& centroid_patient_m, const Eigen::Vector3d& axis_patient,
                                               double t_min_m, double t_max_m);

// The share of `voxel_count` pixels beyond twice the profile's median; 0 for an empty profile.
double width_excess(const std::vector<std::uint32_t>& profile, std::size_t voxel_count);

}  // namespace mrnav::classify
