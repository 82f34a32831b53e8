#include "core/volume.hpp"

#include <cmath>

namespace mrnav {

Eigen::Affine3d VolumeGeometry::X_patient_voxel() const {
  Eigen::Affine3d X = Eigen::Affine3d::Identity();
  X.linear() = direction * spacing_m.asDiagonal();
  X.translation() = origin_m;
  return X;
}

Eigen::Vector3d VolumeGeometry::index_to_patient(const Eigen::Vector3d& ijk) const {
  return origin_m + direction * spacing_m.cwiseProduct(ijk);
}

Eigen::Vector3d VolumeGeometry::patient_to_index(const Eigen::Vector3d& p_patient_m) const {
  // direction need not be orthonormal (sheared acquisitions), so solve instead of transposing.
  const Eigen::Vector3d scaled = direction.partialPivLu().solve(p_patient_m - origin_m);
  return scaled.cwiseQuotient(spacing_m);
}

bool VolumeGeometry::contains_index(const Eigen::Vector3d& ijk) const {
  for (int a = 0; a < 3; ++a) {
    if (ijk[a] < -0.5 || ijk[a] > static_cast<double>(dims[a]) - 0.5) return false;
  }
  return true;
}

bool VolumeGeometry::approx_equal(const VolumeGeometry& other, double tol_m, double tol_cos) const {
  return dims == other.dims && (spacing_m - other.spacing_m).cwiseAbs().maxCoeff() <= tol_m &&
         (origin_m - other.origin_m).cwiseAbs().maxCoeff() <= tol_m &&
         (direction - other.direction).cwiseAbs().maxCoeff() <= tol_cos;
}

}  // namespace mrnav
