#pragma once
// What a Cartesian acquisition encodes: the image plane and its axes in the
// scanner frame (identical to patient LPS here: a phantom lies at the
// isocentre, head first supine), field of view and matrix. Builders return
// it beside the Sequence; reconstruction uses it to grid k-space and to give
// the image its patient geometry.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>

namespace mrnav::mri {

enum class Plane { kAxial, kCoronal, kSagittal };

// Readout, phase-encoding and slice (or partition) directions for a plane:
// axial: read x, phase y, slice z; coronal: read x, phase z, slice y;
// sagittal: read y, phase z, slice x.
struct PlaneAxes {
  Eigen::Vector3d read, phase, slice;
};
PlaneAxes plane_axes(Plane plane);
Plane parse_plane(const std::string& name);  // "axial" | "coronal" | "sagittal"; throws kInvalidInput
std::string plane_name(Plane plane);

struct Encoding {
  Plane plane = Plane::kAxial;
  std::array<std::size_t, 3> matrix{128, 128, 1};  // read, phase, partitions (1: 2D)
  Eigen::Vector3d fov_m{0.256, 0.256, 0.005};      // read, phase, slab/slice extent
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // of the imaged region, scanner frame
  double slice_thickness_m = 0.005;                 // 2D: excited slice; 3D: partition thickness
  std::size_t slices = 1;                           // 2D multi-slice count
  double slice_gap_m = 0.0;
  bool is_3d() const { return matrix[2] > 1; }
};

}  // namespace mrnav::mri
