#pragma once
// Connected components of a binary mask (thesis 4.2.2, 6.3.3): 4/8 in 2D
// (a one-slice volume), 6/18/26 in 3D. Labelling works on runs (maximal
// stretches of foreground along x) joined by union-find, so its cost
// follows the number of runs, not voxels; each component keeps its runs
// (run-length encoding) and gives its voxel list on request. Components are
// numbered 1..n in raster order of their first voxel (x fastest); label 0 is
// background.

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

// Voxels start, start + 1, ..., start + length - 1 of one x row.
struct VoxelRun {
  std::size_t start = 0;  // linear index of the first voxel
  std::size_t length = 0;
};

struct Component {
  std::vector<VoxelRun> runs;  // in raster order
  std::size_t voxel_count = 0;
  std::vector<std::size_t> voxels() const;  // linear indices, ascending
};

struct ComponentSet {
  VolumeGeometry geometry;  // of the mask
  std::vector<Component> components;
  // A label volume (0 background, c + 1 for components[c]), made on request:
  // the runs are the representation, so a frame needs no voxel-sized labels.
  Volume<std::int32_t> label_volume() const;
  // The component holding voxel (i, j, k), or -1.
  int component_at(std::size_t i, std::size_t j, std::size_t k) const;
};

// Throws mrnav::Error(kInvalidInput) for 4/8 connectivity on a mask with more
// than one slice. Components with fewer than `min_voxels` voxels are dropped
// (labelled 0).
ComponentSet label_components(const Mask& mask, Connectivity connectivity, std::size_t min_voxels = 1);

// Region filling (thesis 4.2.2): background regions that do not reach the
// edge of the image are enclosed by an object and become foreground. The
// background is connected with the complement of `foreground` (26 <-> 6,
// 18 -> 6, 6 -> 26, 8 <-> 4), so this equals filling each component's holes.
Mask fill_holes(const Mask& mask, Connectivity foreground);

}  // namespace mrnav::classify
