#pragma once
// The rms transfer error e_rms of thesis eq. 7.7-7.9: displacement between an
// estimated and the true transform, forward over the target and backward over
// the base, averaged over the overlap.

#include <Eigen/Core>

namespace mrnav::reg {

struct ImageSize {
  int width = 0;
  int height = 0;
};

// Omega: target pixels whose true image falls inside the base (delta_1) and
// base pixels whose true preimage falls inside the target (delta_2), sampled
// every `step_px`. e_rms = sqrt((mean |delta_1|^2 + mean |delta_2|^2) / 2), in
// base pixels for delta_1 and target pixels for delta_2 (the thesis' symmetric
// form). Returns +inf when the true transform gives no overlap.
double rms_transfer_error(const Eigen::Matrix3d& T_estimated, const Eigen::Matrix3d& T_true, ImageSize base,
                          ImageSize target, int step_px = 4);

}  // namespace mrnav::reg
