#include "classify/background_subtraction.hpp"

#include <algorithm>
#include <string>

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

RunningBackground::RunningBackground(double alpha) : alpha_(alpha) {
  if (!(alpha > 0.0 && alpha <= 1.0)) {
    throw Error(ErrorCode::kInvalidInput, "running background: alpha must be in (0, 1], got " + std::to_string(alpha));
  }
}

void RunningBackground::update(const Volume<float>& frame) {
  if (frames_ == 0) {
    background_ = frame;
  } else {
    if (frame.dims() != background_.dims()) throw Error(ErrorCode::kInvalidInput, "running background: frame dims differ from earlier frames");
    const float a = static_cast<float>(alpha_), keep = 1.0f - a;
    float* b = background_.voxels().data();
    const float* f = frame.voxels().data();
    for (std::size_t i = 0, n = frame.voxels().size(); i < n; ++i) b[i] = keep * b[i] + a * f[i];
  }
  ++frames_;
}

Volume<float> RunningBackground::subtract_and_update(const Volume<float>& frame, float level) {
  Volume<float> out = frame;
  if (frames_ == 0) {
    std::fill(out.voxels().begin(), out.voxels().end(), level);
  } else {
    subtract_background(out, background_, level);
  }
  update(frame);
  return out;
}

}  // namespace mrnav::classify
