#pragma once
// Connected components of a binary mask (thesis 4.2.2, 6.3.3): 4/8 in 2D
// (a one-slice volume), 6/18/26 in 3D, with the voxel list of every
// component. Components are numbered 1..n in raster order of their first
// voxel (x fastest); label 0 is background.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/volume.hpp"

namespace mrnav::classify {

using Mask = Volume<std::uint8_t>;  // nonzero = foreground

enum class Connectivity {
  k4 = 4,    // 2D: edge neighbours
  k8 = 8,    // 2D: edge and corner neighbours
  k6 = 6,    // 3D: face neighbours
  k18 = 18,  // 3D: face and edge neighbours
  k26 = 26,  // 3D: face, edge and corner neighbours
};

// 4, 8, 6, 18 or 26; throws mrnav::Error(kInvalidInput) for anything else.
Connectivity connectivity_from_int(int neighbours);

struct Component {
  std::vector<std::size_t> voxels;  // linear indices, ascending
};

struct ComponentSet {
  Volume<std::int32_t> labels;  // 0 background, c + 1 for components[c]
  std::vector<Component> components;
};

// Throws mrnav::Error(kInvalidInput) for 4/8 connectivity on a mask with more
// than one slice. Components with fewer than `min_voxels` voxels are dropped
// (labelled 0).
ComponentSet label_components(const Mask& mask, Connectivity connectivity, std::size_t min_voxels = 1);

}  // namespace mrnav::classify
