#pragma once
// Synthetic MR magnitude volumes with capsule-like susceptibility artifacts,
// for tests and for a first classifier until the simulator (sim/) provides
// physically simulated training volumes. Not physics: a bright phantom
// (signal 1000) in air, each capsule a spherical signal void with a bright
// rim in two lobes along B0 (z, where the dipole field adds), elongated
// tissue-like structures (dark like bone or cavities, bright like fat) as
// negatives, Rician magnitude noise, 2x2x2 supersampling for partial volume.
// Everything is placed in patient coordinates, so any grid samples it.

#include <Eigen/Core>
#include <cstddef>
#include <random>
#include <vector>

#include "core/volume.hpp"

namespace mrnav::classify {

struct SyntheticCapsule {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double void_radius_m = 3e-3;
  double rim_thickness_m = 1.5e-3;
};

struct SyntheticStructure {  // a cylinder with round ends
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit
  double half_length_m = 10e-3;
  double radius_m = 2e-3;
  double signal_rel = 0.2;  // relative to the phantom signal
};

struct SyntheticScene {
  VolumeGeometry geometry;
  Eigen::Vector3d phantom_half_size_m{0.04, 0.04, 0.02};  // box centred at the patient origin
  double phantom_signal = 1000.0;
  double rim_signal_rel = 1.8;
  double noise_sigma = 30.0;  // per quadrature channel
  std::vector<SyntheticCapsule> capsules;
  std::vector<SyntheticStructure> structures;
};

Volume<float> render_scene(const SyntheticScene& scene, unsigned noise_seed);

// A random scene on `geometry`: `capsules` capsules (void radius 1.5-5 mm)
// and `structures` negatives, inside the phantom and apart from each other
// (an object that finds no room after 2000 tries is left out).
SyntheticScene random_scene(const VolumeGeometry& geometry, std::size_t capsules, std::size_t structures, std::mt19937& rng);

// 96 x 96 x 48 voxels of 1 mm centred at the origin, axial.
VolumeGeometry default_scene_geometry();

}  // namespace mrnav::classify
