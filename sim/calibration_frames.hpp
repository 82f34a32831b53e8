#pragma once
// Labelled frames for calibrating the capsule localiser on a simulated setup:
// the world imaged with its capsules at rest at random places, each frame
// listing the capsule centres (mri::LabelledVolume), as a user would scan a
// phantom with the capsule at known positions before navigating.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "mri/capsule_localizer.hpp"
#include "mri/scanner.hpp"
#include "sim/frame_imager.hpp"

namespace mrnav::sim {

// `place` draws one centre per object of the imager's scene.
std::vector<mri::LabelledVolume> calibration_frames(
    FrameImager& imager, const mri::ImagingRequest& request,
    const std::function<std::vector<Eigen::Vector3d>(std::mt19937_64&)>& place, std::size_t count, std::uint64_t seed);

}  // namespace mrnav::sim
