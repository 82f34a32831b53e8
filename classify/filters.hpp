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

// The same with the standard deviation in voxels along every axis (in-plane
// for one slice): for images whose pixel size varies with the magnification
// while the noise to smooth is per pixel (SEM shot noise). One slice goes
// through OpenCV's sepFilter2D (same kernel and edges, float accumulation:
// differs from gaussian_filter by float rounding).
Volume<float> gaussian_filter_voxels(const Volume<float>& image, double sigma_voxels);

// Median over the (2r+1)^3 box (in-plane (2r+1)^2 box for one slice), edges
// replicated. radius_voxels == 0 returns a copy.
Volume<float> median_filter(const Volume<float>& image, std::size_t radius_voxels);

}  // namespace mrnav::classify
