#pragma once
// The forward model of model-based localisation: the magnitude image a magnetic object gives in
// a patch of a series' own voxel grid, for the object at any sub-voxel position, under the
// acquisition as played (B0, sequence, TE, TR, flip, pixel bandwidth, readout direction, voxel
// size, 2D slice or 3D slab), in a uniform medium around it.
//
// The patch is imaged once by the fast artifact model (sim/fast_model.hpp, every spin in the
// object's field, no region cut-off) with the object on a voxel centre; its contribution (the
// image less the uniform medium's) is kept as k-space, and a sub-voxel displacement within the
// image plane (and along partitions in 3D) is the linear phase the shift theorem gives, so a
// prediction costs one inverse FFT of the patch. A 2D slice is not shift-invariant across the
// slice (the slice profile cuts the artifact): the contribution is tabulated at offsets of the
// object from the slice centre (steps of a quarter of the slice thickness) and interpolated
// between them; slice k of a multi-slice patch images the object at its own offset.
//
// Axes: the patch's axes are the volume's index axes. The fast model reads along its plane's read
// axis, with a positive gradient; the model maps that to the series' readout direction. Where the
// two differ by a mirror or (axial slices) a quarter turn about B0, the object is taken symmetric
// under it: true for spheres and for cylinders and capsules along B0.

#include <Eigen/Core>
#include <array>
#include <complex>
#include <optional>
#include <cstddef>
#include <string>
#include <vector>

#include "core/volume.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/material.hpp"
#include "sim/scene.hpp"

namespace mrnav::sim {

// What the model needs of an acquisition, in the frame of the volume it made.
struct ArtifactAcquisition {
  std::string sequence = "gre";  // the fast model's names: "gre" | "se" | "ssfse" | "bssfp"
  double b0_T = 3.0;
  double te_s = 0.0, tr_s = 0.0;  // 0: the builder's minimum
  double flip_rad = 0.0;          // 0: the builder's default
  double bandwidth_Hz_per_px = 260.0;
  bool is_3d = false;
  double slice_thickness_m = 0.0;  // 2D: the excited slice; 0: the volume's slice spacing
  int read_axis = 0;               // the volume's index axis the readout runs along (0 or 1)
  double read_sign = 1.0;          // +1: the readout gradient points towards increasing index
  // One 2D slice: where the object lies from the slice centre along the slice normal (the volume's
  // third axis); a single slice cannot tell, so it is given (0: in the slice).
  double slice_offset_m = 0.0;
  bool slice_offset_known = false;  // true: the offset is the object's (a floating capsule), not a guess
};

// The acquisition a builder's parameters describe (readout along the volume's first axis, towards
// increasing index: the fast model's and the builders' images).
ArtifactAcquisition artifact_acquisition(const std::string& sequence, const mri::SequenceParams& params, double b0_T);

// Where the medium ends: a plane (a water surface) beyond which lies air, as seen from the object:
// points p with (p - object) . normal > offset_m carry no signal. The in-plane moves the model makes
// keep it only when the plane contains the moves' directions (a surface parallel to the slice).
struct MediumSurface {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, towards the air
  double offset_m = 0.0;
};

class ArtifactModel {
 public:
  // Throws mrnav::Error(kInvalidInput) naming why the acquisition cannot be modelled (an oblique
  // plane, a readout along no image axis, a sequence the fast model does not image).
  ArtifactModel(const MagneticObject& object, const Material& medium, const ArtifactAcquisition& acquisition,
                const VolumeGeometry& volume, const std::optional<MediumSurface>& surface = std::nullopt);

  // The patch, along the volume's index axes: the object's home voxel is at dims / 2 (integer
  // division). A 2D series' patch is a stack of slices (one for a single slice).
  const std::array<std::size_t, 3>& patch_dims() const { return dims_; }
  // Position components the volume can tell: 3 (3D, several 2D slices) or 2 (one 2D slice).
  int observable_axes() const { return observable_; }
  // The predicted magnitude over the patch (x fastest), the uniform medium far from the object at
  // 1, for the object `delta_vox` voxels (volume axes) from its home voxel. In a 2D stack slice k
  // images the object at (delta_z - (k - nz/2)) * slice spacing + slice_offset from its centre.
  // `motion_vox`: the object's displacement (volume axes; 2D: in plane) from the first k-space line
  // to the last of a sequential order (3D: partitions outer, lines inner); each line sees it where
  // it was, delta_vox at the k-space centre.
  void predict(const Eigen::Vector3d& delta_vox, std::vector<double>& magnitude,
               const Eigen::Vector3d& motion_vox = Eigen::Vector3d::Zero()) const;
  int phase_axis() const { return 1 - acq_.read_axis; }
  double moment_A_m2() const { return moment_A_m2_; }
  const ArtifactAcquisition& acquisition() const { return acq_; }

 private:
  std::array<std::size_t, 3> dims_{1, 1, 1};
  int observable_ = 3;
  ArtifactAcquisition acq_;
  Eigen::Vector3d spacing_m_;
  std::size_t acquired_partitions_ = 1;  // 3D: the series' partitions (the k-space order's outer loop)
  double moment_A_m2_ = 0.0;
  std::complex<double> medium_level_;  // the uniform medium's complex value (normalised to magnitude 1)
  // The object's contribution (the image less the medium's) as the DFT of the patch, for shifting:
  // 3D one kernel of dims_; 2D one in-plane kernel per tabulated slice offset.
  std::vector<std::vector<std::complex<double>>> kernels_;
  double table_step_m_ = 0.0, table_first_m_ = 0.0;
};

}  // namespace mrnav::sim
