#pragma once
// Background subtraction against a reference (thesis 4.2, preprocessing): the
// image minus a reference of the empty scene (a calibration image, or the
// average of several frames to lower its noise), plus a constant level so the
// result keeps the image's units. What does not change between the reference
// and the image (a phantom's walls, coil shading, static susceptibility
// bands) becomes flat at `level`; what changed (a capsule's artifact) keeps
// its dark and bright parts relative to that level.

#include <vector>

#include "core/volume.hpp"

namespace mrnav::classify {

// Throws mrnav::Error(kInvalidInput) when the dims differ.
void subtract_background(Volume<float>& image, const Volume<float>& reference, float level);

// The voxel-wise mean of equally sized frames (frame averaging). Throws kInvalidInput for none or
// differing dims.
Volume<float> average_frames(const std::vector<Volume<float>>& frames);

}  // namespace mrnav::classify
