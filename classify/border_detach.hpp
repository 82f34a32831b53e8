#pragma once
// Objects the mask joins to the volume border through thin necks, split off
// before they are measured. In an MR volume of a phantom or patient in air the
// air around the body is one dark object touching the volume border; a
// capsule's signal void near the body wall can reach it through the dark rim
// the body's own susceptibility leaves along the wall, and 26-connected
// labelling then returns one object of 10^5 mm^3 of which the capsule is a
// small part (thesis 6.3.3 avoids this by keeping the artifacts inside their
// agar containers; a navigation user cannot).
//
// For each component that touches the volume border: its voxels are eroded
// in plane (index axes 0 and 1, a (2r+1)^2 square per slice: a multi-slice
// stack's slices are often thicker than the artifacts, and the body wall of
// such a stack runs along the slice axis) by `radius_voxels`; the eroded
// voxels are labelled with the same connectivity. Pieces that no longer touch
// the border are grown back by `radius_voxels` steps inside the original
// component (a geodesic opening: the piece regains its own boundary, not the
// neck) and become objects of their own; every other voxel stays with the
// border object. Components that do not touch the border are left as they are.

#include <cstddef>

#include "classify/connected_components.hpp"

namespace mrnav::classify {

// label_components(mask, connectivity, min_voxels) with the border objects' necks cut as above;
// radius_voxels 0 is label_components itself. Components are numbered in raster order of their
// first voxel, as label_components numbers them.
ComponentSet label_components_detached(const Mask& mask, Connectivity connectivity, std::size_t min_voxels,
                                       int radius_voxels);

}  // namespace mrnav::classify
