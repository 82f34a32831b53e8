#include "classify/axial_width.hpp"

#include <algorithm>
#include <cmath>

namespace mrnav::classify {

std::vector<std::uint32_t> axial_width_profile(const Component& component, const VolumeGeometry& geometry,
                                               const Eigen::Vector3d& centroid_patient_m, const Eigen::Vector3d& axis_patient,
                                               double t_min_m, double t_max_m) {
  const double bin_m = std::sqrt(geometry.spacing_m[0] * geometry.spacing_m[1]);
  if (!(t_max_m >= t_min_m) || !(bin_m > 0.0)) return {};
  const std::size_t bins = static_cast<std::size_t>((t_max_m - t_min_m) / bin_m) + 1;
  std::vector<std::uint32_t> counts(bins, 0);
  const std::size_t nx = geometry.dims[0];
  // t is linear along a run: t(x0) plus a fixed step per pixel.
  const Eigen::Matrix3d A = geometry.direction * geometry.spacing_m.asDiagonal();
  const double step = axis_patient.dot(A.col(0)) / bin_m;
  const Eigen::Vector3d origin = geometry.index_to_patient(Eigen::Vector3d::Zero()) - centroid_patient_m;
  for (const VoxelRun& r : component.runs) {
    const std::size_t row = r.start / nx, x0 = r.start % nx;
    const Eigen::Vector3d p(static_cast<double>(x0), static_cast<double>(row), 0.0);
    double u = (axis_patient.dot(origin + A * p) - t_min_m) / bin_m;
    for (std::size_t i = 0; i < r.length; ++i, u += step) {
      const auto b = static_cast<std::ptrdiff_t>(std::floor(u));
      ++counts[static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(b, 0, static_cast<std::ptrdiff_t>(bins) - 1))];
    }
  }
  return counts;
}

double width_excess(const std::vector<std::uint32_t>& profile, std::size_t voxel_count) {
  if (profile.empty() || voxel_count == 0) return 0.0;
  std::vector<std::uint32_t> sorted = profile;
  const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  const double limit = 2.0 * static_cast<double>(*mid);
  double excess = 0.0;
  for (const std::uint32_t n : profile) excess += std::max(0.0, static_cast<double>(n) - limit);
  return excess / static_cast<double>(voxel_count);
}

}  // namespace mrnav::classify
