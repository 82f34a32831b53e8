#include "control/pi_controller.hpp"

#include <cmath>
#include <string>

#include "control/value_checks.hpp"
#include "core/error.hpp"

namespace mrnav::control {

void validate_gains(const PiGains& gains, std::string_view where) {
  const std::string w(where);
  detail::require_non_negative(gains.kp_T_per_m_per_m, w + ".kp_T_per_m_per_m");
  detail::require_non_negative(gains.ki_T_per_m_per_m_s, w + ".ki_T_per_m_per_m_s");
  if (gains.kp_T_per_m_per_m == 0.0 && gains.ki_T_per_m_per_m_s == 0.0)
    throw Error(ErrorCode::kInvalidInput, w + ".kp_T_per_m_per_m: kp and ki are both zero (no control)");
}

PiController::PiController(PiGains gains, std::array<bool, 3> controlled_axes, double max_amplitude_T_per_m,
                           const Eigen::Vector3d& feedforward_T_per_m)
    : gains_(gains), max_amplitude_T_per_m_(max_amplitude_T_per_m), feedforward_T_per_m_(feedforward_T_per_m) {
  validate_gains(gains_);
  if (!controlled_axes[0] && !controlled_axes[1] && !controlled_axes[2])
    throw Error(ErrorCode::kInvalidInput, "controlled_axes: at least one axis must be controlled");
  detail::require_positive(max_amplitude_T_per_m, "max_amplitude_T_per_m");
  if (!feedforward_T_per_m.allFinite()) throw Error(ErrorCode::kInvalidInput, "feedforward_T_per_m: must be finite");
  for (int a = 0; a < 3; ++a) mask_[a] = controlled_axes[static_cast<std::size_t>(a)] ? 1.0 : 0.0;
}

Eigen::Vector3d PiController::unsaturated(const Eigen::Vector3d& error_m, const Eigen::Vector3d& integral_m_s) const {
  return (gains_.kp_T_per_m_per_m * error_m + gains_.ki_T_per_m_per_m_s * integral_m_s).cwiseProduct(mask_) +
         feedforward_T_per_m_;
}

Eigen::Vector3d PiController::update(const Eigen::Vector3d& error_m, double dt_s) {
  const Eigen::Vector3d e = error_m.cwiseProduct(mask_);
  const Eigen::Vector3d stepped = integral_m_s_ + e * dt_s;
  const Eigen::Vector3d with_step = unsaturated(e, stepped);
  if (with_step.norm() <= max_amplitude_T_per_m_) {
    integral_m_s_ = stepped;
    saturated_ = false;
    return with_step;
  }
  saturated_ = true;
  // Clamping: integrate only if that moves the output back towards the limit.
  if (with_step.norm() < unsaturated(e, integral_m_s_).norm()) integral_m_s_ = stepped;
  const Eigen::Vector3d u = unsaturated(e, integral_m_s_);
  const double norm = u.norm();
  return norm > max_amplitude_T_per_m_ ? Eigen::Vector3d(u * (max_amplitude_T_per_m_ / norm)) : u;
}

}  // namespace mrnav::control
