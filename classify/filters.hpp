#pragma once
// Noise-removal preprocessing (thesis 4.2.1) on volumes; a 2D image is a
// volume with one slice (dims[2] == 1) and is filtered in-plane only.

#include <cstddef>

#include "core/volume.hpp"

namespace mrnav::classify {

// Separable Gaussian low-pass with standard deviation `sigma_m` in physical
// units along every axis (so anisotropic voxels get per-axis kernels),
// truncated at 3 sigma, edges replicated. sigma_m <= 0 returns a copy.
Volume<float> gaussian_filter(const Volume<float>& image, double sigma_m);

// Median over the (2r+1)^3 box (in-plane (2r+1)^2 box for one slice), edges
// replicated. radius_voxels == 0 returns a copy.
Volume<float> median_filter(const Volume<float>& image, std::size_t radius_voxels);

}  // namespace mrnav::classify
