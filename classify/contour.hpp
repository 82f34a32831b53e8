#pragma once
// Contour bending energy of a 2D object (thesis 4.2.3, shape features):
// the mean squared curvature along the outer boundary,
//   E = (1 / L) * integral of kappa(s)^2 ds   [1/m^2],
// so a circle of radius r gives 1/r^2 at any size, and corners and
// indentations raise it.
//
// Discretisation: the outer boundary chain is the 8-connected sequence of
// the object's boundary pixel centres (cv::findContours, no approximation),
// in physical coordinates from the pixel size. The closed polygon is
// resampled at equal arc length (step h = a quarter of the smaller pixel
// side), smoothed by a circular Gaussian along the arc, and
// kappa = (x' y'' - y' x'') / |r'|^3 is taken by central differences; E sums
// kappa^2 |r'| h over the smoothed curve's length.
//
// The smoothing: the chain's 45-degree steps are curvature noise of a fixed
// size per pixel of length, which a fixed sigma lets grow against 1/r^2 for
// large objects, while the shrinking of a smoothed circle (radius times
// exp(-sigma^2 / 2 r^2)) grows with sigma. sigma = c sqrt(r_eq) pixels,
// with r_eq = sqrt(pixels / pi) the equivalent radius, makes both errors
// fall as 1/r; c = 0.8 is the default. Measured on digital discs: E r^2 =
// 1.19 (r = 10 px), 1.09 (20), 1.05 (40), 1.03 (80), i.e. E r^2 - 1 is about
// 1.8 / r: the centre chain runs about half a pixel inside r (1/r) and the
// smoothing adds about c^2 / r.

#include <Eigen/Core>
#include <vector>

#include "classify/connected_components.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

// The outer boundary pixel centres of a component of a one-slice grid, in
// index coordinates (x, y), one closed loop without the repeated start.
// Throws mrnav::Error(kInvalidInput) for a grid with more than one slice.
std::vector<Eigen::Vector2d> outer_boundary(const Component& component, const VolumeGeometry& geometry);

// E above [1/m^2]; 0 for objects whose chain has fewer than 3 pixels (no curve).
// Throws mrnav::Error(kInvalidInput) for smoothing <= 0 or a grid with more than one slice.
double bending_energy_per_length(const Component& component, const VolumeGeometry& geometry, double smoothing = 0.8);

}  // namespace mrnav::classify
