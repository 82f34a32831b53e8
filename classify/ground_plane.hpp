#pragma once
// AFM-style ground-plane removal (thesis 4.2.1): a scanning probe image sits
// on a tilted (order 1) or bowed (order 2, scanner bow) background; a
// polynomial fitted by least squares to the substrate and subtracted leaves
// the objects on a flat zero level, so one global threshold fits the whole
// image.
//
// The polynomial is in the normalised index coordinates u_a = 2 i_a / (n_a - 1) - 1
// of every axis with more than one voxel (x, y for an image; x, y, z for a
// volume), with all monomials u^a v^b w^c of total degree <= order (order 1:
// 3 terms in 2D, order 2: 6 in 2D, 10 in 3D). Normalised coordinates keep the
// normal equations well conditioned for any image size.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/volume.hpp"

namespace mrnav::classify {

struct GroundPlane {
  int order = 1;
  std::vector<std::array<int, 3>> exponents;  // per term: powers of u, v, w
  std::vector<double> coefficients;           // per term, image units
  std::size_t fitted_voxels = 0;
  double rms_residual = 0.0;  // over the fitted voxels, image units
  // The polynomial at voxel (i, j, k) of a grid with the fitted dims.
  double at(std::size_t i, std::size_t j, std::size_t k) const;
  std::array<std::size_t, 3> dims{0, 0, 0};
};

// Least squares over the voxels where `fit_mask` is nonzero (all voxels when
// it is null). Throws mrnav::Error(kInvalidInput) for an order other than 1
// or 2, a mask of other dims, non-finite values among the fitted voxels, or
// fewer fitted voxels than terms (or a degenerate point set).
GroundPlane fit_ground_plane(const Volume<float>& image, int order, const Volume<std::uint8_t>* fit_mask = nullptr);

// image - plane, voxel by voxel (the substrate becomes 0).
Volume<float> subtract_ground_plane(const Volume<float>& image, const GroundPlane& plane);

}  // namespace mrnav::classify
