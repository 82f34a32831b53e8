#pragma once
// A synthetic MR magnitude volume with a known layout, for round trips,
// demos and benchmarks when no scanner data is at hand: a water box (signal
// 1000) in air (0), a spherical signal void (a capsule's artifact, radius
// `void_radius_m`) and a bright agarose cylinder, all defined in patient
// coordinates so any grid geometry (oblique, anisotropic) samples the same
// objects. Not physics: the MRI simulator lives in sim/.

#include "core/volume.hpp"

namespace mrnav::mri {

struct PhantomVolumeOptions {
  Eigen::Vector3d box_half_size_m{0.05, 0.05, 0.03};
  Eigen::Vector3d void_center_m{0.01, -0.005, 0.0};
  double void_radius_m = 0.006;
  double water_signal = 1000.0;
  double agarose_signal = 1600.0;
};

Volume<float> make_phantom_volume(const VolumeGeometry& geometry, const PhantomVolumeOptions& options = {});

// A grid of nx x ny x nz voxels of `spacing_m`, centred at the patient
// origin, rotated by `tilt_rad` about the patient x axis (0: axial).
VolumeGeometry centred_geometry(std::array<std::size_t, 3> dims, const Eigen::Vector3d& spacing_m, double tilt_rad = 0.0);

}  // namespace mrnav::mri
