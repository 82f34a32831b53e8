#pragma once
// Background subtraction against a reference (thesis 4.2, preprocessing): the
// image minus a reference of the empty scene (a calibration image, or the
// average of several frames to lower its noise), plus a constant level so the
// result keeps the image's units. What does not change between the reference
// and the image (a phantom's walls, coil shading, static susceptibility
// bands) becomes flat at `level`; what changed (a capsule's artifact) keeps
// its dark and bright parts relative to that level.

#include <cstddef>
#include <vector>

#include "core/volume.hpp"

namespace mrnav::classify {

// Throws mrnav::Error(kInvalidInput) when the dims differ.
void subtract_background(Volume<float>& image, const Volume<float>& reference, float level);

// The voxel-wise mean of equally sized frames (frame averaging). Throws kInvalidInput for none or
// differing dims.
Volume<float> average_frames(const std::vector<Volume<float>>& frames);

// A running-average background for a moving scene (exponential forgetting):
//   B_1 = F_1,  B_t = (1 - alpha) B_{t-1} + alpha F_t,  0 < alpha <= 1,
// so a frame's weight falls as (1 - alpha)^age and a change of the scene is
// absorbed with time constant about 1/alpha frames. A value the caller
// keeps between frames (the pipeline keeps it in PipelineState).
class RunningBackground {
 public:
  // Throws mrnav::Error(kInvalidInput) for alpha outside (0, 1].
  explicit RunningBackground(double alpha);
  // Throws kInvalidInput when the frame's dims differ from the earlier frames'.
  void update(const Volume<float>& frame);
  // frame - background + level against the background before this frame, then
  // update(frame); the first frame gives `level` everywhere.
  Volume<float> subtract_and_update(const Volume<float>& frame, float level);
  bool empty() const { return frames_ == 0; }
  std::size_t frames() const { return frames_; }
  double alpha() const { return alpha_; }
  const Volume<float>& background() const { return background_; }

 private:
  double alpha_;
  std::size_t frames_ = 0;
  Volume<float> background_;
};

}  // namespace mrnav::classify
