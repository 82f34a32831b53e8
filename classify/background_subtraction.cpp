#include "classify/background_subtraction.hpp"

#include "core/error.hpp"

namespace mrnav::classify {

void subtract_background(Volume<float>& image, const Volume<float>& reference, float level) {
  if (image.dims() != reference.dims())
    throw Error(ErrorCode::kInvalidInput, "background subtraction: the reference's dims differ from the image's");
  for (std::size_t i = 0; i < image.voxels().size(); ++i) image.voxels()[i] += level - reference.voxels()[i];
}

Volume<float> average_frames(const std::vector<Volume<float>>& frames) {
  if (frames.empty()) throw Error(ErrorCode::kInvalidInput, "frame averaging: no frames");
  Volume<float> mean(frames.front().geometry(), 0.0f);
  for (const Volume<float>& f : frames) {
    if (f.dims() != mean.dims()) throw Error(ErrorCode::kInvalidInput, "frame averaging: frames of different dims");
    for (std::size_t i = 0; i < f.voxels().size(); ++i) mean.voxels()[i] += f.voxels()[i];
  }
  const float n = static_cast<float>(frames.size());
  for (float& v : mean.voxels()) v /= n;
  return mean;
}

}  // namespace mrnav::classify
