#include "control/scheduler.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "mri/sequence_builders.hpp"

namespace mrnav::control {

Scheduling parse_scheduling(std::string_view name) {
  if (name == "interleaved") return Scheduling::kInterleaved;
  if (name == "blockwise") return Scheduling::kBlockwise;
  throw Error(ErrorCode::kInvalidInput, "scheduling: \"" + std::string(name) + "\": expected interleaved or blockwise");
}

std::string_view to_string(Scheduling scheduling) {
  return scheduling == Scheduling::kInterleaved ? "interleaved" : "blockwise";
}

Scheduler::Scheduler(mri::ImagingRequest imaging, Scheduling scheduling, double duty_cycle, const PropulsionLimits& limits)
    : imaging_(std::move(imaging)), scheduling_(scheduling), duty_cycle_(duty_cycle) {
  if (!(duty_cycle > 0.0 && duty_cycle < 1.0))
    throw Error(ErrorCode::kInvalidInput, "duty_cycle: " + std::to_string(duty_cycle) + " must be in (0, 1)");
  validate_limits(limits);
  ramp_s_ = limits.ramp_s();
  imaging_.propulsion_per_tr.reset();
  const mri::BuiltSequence built = mri::build_sequence(imaging_.sequence, imaging_.params);
  CycleTiming& t = timing_;
  t.imaging_tr_s = built.tr_s;
  const double imaging_s = built.sequence.duration_s();
  t.repetitions = static_cast<std::size_t>(std::max(1.0, std::round(imaging_s / built.tr_s)));
  const double ratio = duty_cycle / (1.0 - duty_cycle);
  if (scheduling == Scheduling::kInterleaved) {
    t.lobe_s = t.imaging_tr_s * ratio;
    t.played_tr_s = t.imaging_tr_s + t.lobe_s;
    t.frame_s = static_cast<double>(t.repetitions) * t.played_tr_s;
  } else {
    t.played_tr_s = t.imaging_tr_s;
    t.frame_s = static_cast<double>(t.repetitions) * t.imaging_tr_s;
    t.lobe_s = t.propulsion_block_s = t.frame_s * ratio;
  }
  t.cycle_s = t.frame_s + t.propulsion_block_s;
  t.imaging_rate_Hz = 1.0 / t.cycle_s;
  if (t.lobe_s < 2.0 * ramp_s_)
    throw Error(ErrorCode::kInvalidInput,
                "duty_cycle: the propulsion lobe of " + std::to_string(t.lobe_s * 1e3) + " ms is shorter than its two ramps (" +
                    std::to_string(2e3 * ramp_s_) + " ms at max_slew_T_per_m_per_s for max_amplitude_T_per_m)");
}

LimitedGradient Scheduler::shape(GradientLimiter& limiter, const Eigen::Vector3d& command_T_per_m, double t_s) const {
  const double flat_s = timing_.lobe_s - 2.0 * ramp_s_;
  if (scheduling_ == Scheduling::kInterleaved)
    return limiter.shape(command_T_per_m, flat_s, timing_.repetitions, timing_.played_tr_s, t_s + timing_.imaging_tr_s);
  return limiter.shape(command_T_per_m, flat_s, 1, timing_.lobe_s, t_s);
}

ProjectionTiming Scheduler::projection_timing(const mri::ProjectionProtocol& protocol) const {
  ProjectionTiming t;
  t.tr_s = protocol.tr_s;
  t.lobe_s = t.tr_s * duty_cycle_ / (1.0 - duty_cycle_);
  t.played_s = t.tr_s + t.lobe_s;
  if (t.lobe_s < 2.0 * ramp_s_)
    throw Error(ErrorCode::kInvalidInput, "tracking.tr_ms: the projection's propulsion lobe of " + std::to_string(t.lobe_s * 1e3) +
                                              " ms (tr x duty_cycle / (1 - duty_cycle)) is shorter than its two ramps (" +
                                              std::to_string(2e3 * ramp_s_) + " ms)");
  return t;
}

LimitedGradient Scheduler::shape_projection(GradientLimiter& limiter, const Eigen::Vector3d& command_T_per_m,
                                            const ProjectionTiming& timing, double t_s) const {
  return limiter.shape(command_T_per_m, timing.lobe_s - 2.0 * ramp_s_, 1, timing.lobe_s, t_s + timing.tr_s);
}

mri::ImagingRequest Scheduler::request(const LimitedGradient& command) const {
  mri::ImagingRequest r = imaging_;
  if (scheduling_ == Scheduling::kInterleaved) r.propulsion_per_tr = command.lobe();
  return r;
}

std::optional<mri::GradientWaveform> Scheduler::block(const LimitedGradient& command) const {
  if (scheduling_ == Scheduling::kInterleaved) return std::nullopt;
  return command.lobe();
}

}  // namespace mrnav::control
