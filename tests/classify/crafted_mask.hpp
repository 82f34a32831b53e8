#pragma once
// Crafted masks for the labelling tests: an empty volume of the given size, and boxes set in it.

#include <cstddef>

#include "classify/connected_components.hpp"

namespace mrnav::classify::testing {

inline Mask empty_mask(std::size_t nx, std::size_t ny, std::size_t nz) {
  VolumeGeometry g;
  g.dims = {nx, ny, nz};
  return Mask(g, 0);
}

// Sets the voxels of [i0, i1] x [j0, j1] x [k0, k1] (inclusive).
inline void box(Mask& m, std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1, std::size_t k0, std::size_t k1) {
  for (std::size_t k = k0; k <= k1; ++k)
    for (std::size_t j = j0; j <= j1; ++j)
      for (std::size_t i = i0; i <= i1; ++i) m(i, j, k) = 1;
}

}  // namespace mrnav::classify::testing
