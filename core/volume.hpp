#pragma once
// Volume<T>: dense 3D voxels with physical geometry in patient coordinates
// (DICOM LPS, metres). Voxel (i, j, k) has its centre at
//   p_patient = origin_m + direction * diag(spacing_m) * (i, j, k)^T,
// x (i) runs fastest in memory. direction's columns are the unit vectors of
// the voxel axes in patient space, so nothing assumes axial, isotropic or
// sorted slices.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <vector>

namespace mrnav {

struct VolumeGeometry {
  std::array<std::size_t, 3> dims{0, 0, 0};                  // nx, ny, nz [voxels]
  Eigen::Vector3d spacing_m = Eigen::Vector3d::Ones() * 1e-3;  // voxel size along i, j, k [m]
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();          // centre of voxel (0,0,0), LPS [m]
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();     // columns: voxel axes in LPS

  std::size_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }

  // The affine X_patient_voxel: continuous voxel index -> patient position [m].
  Eigen::Affine3d X_patient_voxel() const;

  Eigen::Vector3d index_to_patient(const Eigen::Vector3d& ijk) const;
  Eigen::Vector3d patient_to_index(const Eigen::Vector3d& p_patient_m) const;

  // Unit normal of the slices (third voxel axis).
  Eigen::Vector3d slice_normal() const { return direction.col(2); }

  bool contains_index(const Eigen::Vector3d& ijk) const;

  // Same grid within tolerances (positions and spacings in metres, direction cosines).
  bool approx_equal(const VolumeGeometry& other, double tol_m = 1e-6, double tol_cos = 1e-6) const;
};

template <typename T>
class Volume {
 public:
  using value_type = T;

  Volume() = default;
  explicit Volume(const VolumeGeometry& geometry, T fill = T{})
      : geometry_(geometry), voxels_(geometry.voxel_count(), fill) {}

  const VolumeGeometry& geometry() const { return geometry_; }
  VolumeGeometry& geometry() { return geometry_; }
  const std::array<std::size_t, 3>& dims() const { return geometry_.dims; }

  std::size_t linear_index(std::size_t i, std::size_t j, std::size_t k) const {
    return i + geometry_.dims[0] * (j + geometry_.dims[1] * k);
  }
  T& operator()(std::size_t i, std::size_t j, std::size_t k) { return voxels_[linear_index(i, j, k)]; }
  const T& operator()(std::size_t i, std::size_t j, std::size_t k) const {
    return voxels_[linear_index(i, j, k)];
  }

  std::vector<T>& voxels() { return voxels_; }
  const std::vector<T>& voxels() const { return voxels_; }
  T* slice_data(std::size_t k) { return voxels_.data() + geometry_.dims[0] * geometry_.dims[1] * k; }
  const T* slice_data(std::size_t k) const {
    return voxels_.data() + geometry_.dims[0] * geometry_.dims[1] * k;
  }

 private:
  VolumeGeometry geometry_;
  std::vector<T> voxels_;
};

}  // namespace mrnav
