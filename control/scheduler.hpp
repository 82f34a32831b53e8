#pragma once
// When propulsion plays relative to imaging (thesis 6.3.4, the modified FLASH):
// - interleaved: a propulsion lobe after every imaging TR. For a duty cycle d
//   (the fraction of time spent propelling) the lobe lasts TR_img d / (1 - d),
//   so the played TR is TR_img / (1 - d);
// - block-wise: a whole frame, then a propulsion block of frame_time d / (1 - d).
// The frame is `repetitions` TRs (lines, partitions and dummy scans of the
// built sequence); the imaging rate is one frame per cycle.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "control/gradient_limiter.hpp"
#include "mri/scanner.hpp"

namespace mrnav::control {

enum class Scheduling { kInterleaved, kBlockwise };
Scheduling parse_scheduling(std::string_view name);  // "interleaved" | "blockwise"; throws kInvalidInput
std::string_view to_string(Scheduling scheduling);

struct CycleTiming {
  std::size_t repetitions = 0;   // TRs per frame
  double imaging_tr_s = 0.0;     // TR of the imaging block, as built
  double lobe_s = 0.0;           // one propulsion lobe: per TR (interleaved) or the block (block-wise)
  double played_tr_s = 0.0;      // interleaved: imaging_tr + lobe; block-wise: imaging_tr
  double frame_s = 0.0;          // repetitions x played TR
  double propulsion_block_s = 0.0;  // block-wise only
  double cycle_s = 0.0;          // frame + block
  double imaging_rate_Hz = 0.0;  // frames per second: 1 / cycle
};

// A projection between frames (control/projection_tracking.hpp): its TR, then its lobe at the same duty.
struct ProjectionTiming {
  double tr_s = 0.0;      // the projection's own TR
  double lobe_s = 0.0;    // tr d / (1 - d)
  double played_s = 0.0;  // tr + lobe
};

class Scheduler {
 public:
  // Builds the sequence (mri::build_sequence) to know TR and the repetitions. Throws
  // kInvalidInput naming "duty_cycle" outside (0, 1) or when the lobe is shorter than its two
  // ramps at the slew limit, and the builder's errors for bad imaging parameters.
  Scheduler(mri::ImagingRequest imaging, Scheduling scheduling, double duty_cycle, const PropulsionLimits& limits);

  const CycleTiming& timing() const { return timing_; }
  Scheduling scheduling() const { return scheduling_; }
  double duty_cycle() const { return duty_cycle_; }

  // The command through the limiter for one cycle. Interleaved: t_s is the frame start and the
  // lobes follow each imaging TR; block-wise: t_s is the start of the block after the frame.
  LimitedGradient shape(GradientLimiter& limiter, const Eigen::Vector3d& command_T_per_m, double t_s) const;

  // Throws kInvalidInput naming "tracking.tr_ms" when the lobe is shorter than its two ramps.
  ProjectionTiming projection_timing(const mri::ProjectionProtocol& protocol) const;
  // The command through the limiter for one projection starting at t_s (its lobe after its TR).
  LimitedGradient shape_projection(GradientLimiter& limiter, const Eigen::Vector3d& command_T_per_m,
                                   const ProjectionTiming& timing, double t_s) const;

  // Interleaved: the imaging request with the command's lobe after every TR; block-wise: the
  // request without propulsion.
  mri::ImagingRequest request(const LimitedGradient& command) const;
  // Block-wise: the block to apply after the frame; interleaved: none.
  std::optional<mri::GradientWaveform> block(const LimitedGradient& command) const;

 private:
  mri::ImagingRequest imaging_;
  Scheduling scheduling_;
  double duty_cycle_;
  double ramp_s_;
  CycleTiming timing_;
};

}  // namespace mrnav::control
