#pragma once
// GLCM texture per object (Haralick, Shanmugam and Dinstein 1973; thesis
// 4.2.3). Intensities are quantised to `levels` grey levels over the
// image's range [min, max] (level q = floor(levels (v - min) / (max - min)),
// the maximum in the top level), so objects of one image share the scale.
// For each offset d the co-occurrence counts of the pairs (p, p + d) with
// both voxels in the object are normalised to p(i, j) (symmetric: (i, j)
// and (j, i) both counted, as graycomatrix's 'Symmetric'); the properties
// are averaged over the offsets that have pairs:
//   contrast    = sum p(i,j) (i - j)^2
//   correlation = sum p(i,j) (i - mu_i)(j - mu_j) / (sigma_i sigma_j), 1 when sigma = 0 (a constant object)
//   energy      = sum p(i,j)^2                 (angular second moment, MATLAB graycoprops)
//   homogeneity = sum p(i,j) / (1 + |i - j|)   (MATLAB graycoprops)
// with i, j the level indices 0..levels-1.

#include <array>
#include <cstddef>
#include <vector>

#include "classify/connected_components.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

struct GlcmOptions {
  std::size_t levels = 8;
  // (dx, dy, dz) in voxels; the default: distance 1 at 0, 90, 45 and 135 degrees in-plane.
  std::vector<std::array<int, 3>> offsets{{1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {-1, 1, 0}};
  bool symmetric = true;
};

struct GlcmTexture {
  double contrast = 0.0;
  double correlation = 0.0;
  double energy = 0.0;
  double homogeneity = 0.0;
  std::size_t pairs = 0;  // counted pairs over all offsets (0: all properties 0)
};

// One per component. Throws mrnav::Error(kInvalidInput) for levels < 2, no
// offsets, a zero offset, grids that differ, or non-finite image values.
std::vector<GlcmTexture> glcm_texture(const ComponentSet& components, const Volume<float>& image, const GlcmOptions& options = {});

}  // namespace mrnav::classify
