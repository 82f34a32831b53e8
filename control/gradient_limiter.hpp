#pragma once
// Propulsion gradient limits (amplitude, slew, coil-heating duty cycle) and the
// limiter every propulsion command passes. A LimitedGradient can only be made by
// the limiter, so a lobe that violates the limits cannot exist.
//
// Duty cycle, as the coil heating budget sees it: over a sliding window of
// `duty_window_s` ending at t,
//   duty(t) = integral_{t-W}^{t} |G|^2 dt / (Gmax^2 W),
// i.e. 1 for the full amplitude played all the time. The limiter keeps every
// lobe it has issued and scales a new command down (its timing never changes)
// until no window ending at or after the new lobes exceeds max_duty_cycle.

#include <Eigen/Core>
#include <cstddef>
#include <deque>
#include <string>

#include "mri/scanner.hpp"

namespace mrnav::control {

struct PropulsionLimits {
  double max_amplitude_T_per_m = 20e-3;   // |G| (vector norm); the thesis demonstration's 20 mT/m
  double max_slew_T_per_m_per_s = 100.0;  // per axis
  double max_duty_cycle = 0.5;            // of the sliding window, as defined above; (0, 1]
  double duty_window_s = 10.0;            // sliding window of the heating budget
  // Ramp of every lobe: full amplitude at the slew limit, so a lobe's timing does not depend on its amplitude.
  double ramp_s() const { return max_amplitude_T_per_m / max_slew_T_per_m_per_s; }
};

// Throws mrnav::Error(kInvalidInput) naming the field ("<where>.max_duty_cycle: ...") for
// non-positive or non-finite values and a duty cycle above 1.
void validate_limits(const PropulsionLimits& limits, const std::string& where = "limits");

// Trapezoid lobes (ramps of limits.ramp_s(), flat top of flat_s) of one amplitude, played
// `count` times every `period_s` from `t_start_s` (scanner clock).
class LimitedGradient {
 public:
  const Eigen::Vector3d& amplitude_T_per_m() const { return amplitude_T_per_m_; }
  double ramp_s() const { return ramp_s_; }
  double flat_s() const { return flat_s_; }
  double lobe_s() const { return 2.0 * ramp_s_ + flat_s_; }
  std::size_t count() const { return count_; }
  double period_s() const { return period_s_; }
  double t_start_s() const { return t_start_s_; }
  double t_end_s() const { return t_start_s_ + (count_ == 0 ? 0.0 : (count_ - 1) * period_s_ + lobe_s()); }
  // The amplitude asked for divided into the one played (1: nothing clipped or scaled).
  double scale() const { return scale_; }
  mri::GradientWaveform lobe() const;  // one lobe, time from 0
  // All lobes with zero in between, time from t_start_s (duration t_end_s - t_start_s).
  mri::GradientWaveform waveform() const;

 private:
  friend class GradientLimiter;
  LimitedGradient(const Eigen::Vector3d& amplitude_T_per_m, double ramp_s, double flat_s, std::size_t count,
                  double period_s, double t_start_s, double scale)
      : amplitude_T_per_m_(amplitude_T_per_m), ramp_s_(ramp_s), flat_s_(flat_s), count_(count), period_s_(period_s),
        t_start_s_(t_start_s), scale_(scale) {}

  Eigen::Vector3d amplitude_T_per_m_;
  double ramp_s_, flat_s_;
  std::size_t count_;
  double period_s_, t_start_s_, scale_;
};

class GradientLimiter {
 public:
  explicit GradientLimiter(PropulsionLimits limits);  // validates them
  const PropulsionLimits& limits() const { return limits_; }

  // The requested amplitude clipped to max_amplitude (direction kept), then scaled down so the
  // duty budget holds with everything issued before; the result joins the history. Throws
  // kInvalidInput for a negative or non-finite flat_s, a period shorter than the lobe, or a start
  // before the end of the last issued lobe.
  LimitedGradient shape(const Eigen::Vector3d& requested_T_per_m, double lobe_flat_s, std::size_t count, double period_s,
                        double t_start_s);

  // duty(t) of everything issued, exactly (trapezoids integrated in closed form); the history
  // is kept back to two windows before the latest shape, so t should not be earlier than that.
  double duty_used(double t_s) const;

 private:
  struct Issued {
    double start_s, ramp_s, flat_s, energy_rate_T2_per_m2;  // |A|^2
    double end_s() const { return start_s + 2.0 * ramp_s + flat_s; }
  };
  // Integral of |G|^2 of one lobe over [a, b].
  static double energy_between(const Issued& lobe, double a_s, double b_s);

  PropulsionLimits limits_;
  std::deque<Issued> issued_;
};

}  // namespace mrnav::control
