#include "sim/calibration_frames.hpp"

#include <string>

namespace mrnav::sim {

std::vector<mri::LabelledVolume> calibration_frames(
    FrameImager& imager, const mri::ImagingRequest& request,
    const std::function<std::vector<Eigen::Vector3d>(std::mt19937_64&)>& place, std::size_t count, std::uint64_t seed) {
  imager.prepare(request);
  std::mt19937_64 rng(seed);
  std::vector<mri::LabelledVolume> frames;
  for (std::size_t n = 0; n < count; ++n) {
    mri::LabelledVolume f;
    f.name = "calibration_" + std::to_string(n);
    f.capsule_centers_patient_m = place(rng);
    f.volume = imager.image_at(f.capsule_centers_patient_m);
    frames.push_back(std::move(f));
  }
  return frames;
}

}  // namespace mrnav::sim
