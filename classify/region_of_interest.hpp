#pragma once
// Region of interest (thesis 4.2, preprocessing): only voxels inside a mask
// take part in segmentation. Outside voxels take typical values of the inside, so
// the histogram-based segmentation sees them as the dominant (background)
// class and no object reaches across the mask's edge: a capsule artifact near
// a phantom wall does not merge with the air beyond it.

#include <cstdint>

#include "core/volume.hpp"

namespace mrnav::classify {

// Throws mrnav::Error(kInvalidInput) when the mask's dims differ from the image's or it is empty.
void fill_outside_roi(Volume<float>& image, const Volume<std::uint8_t>& roi);

}  // namespace mrnav::classify
