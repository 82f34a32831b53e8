#include "control/gradient_limiter.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "control/value_checks.hpp"

namespace mrnav::control {

using detail::bad_value;
using detail::format_number;
using detail::require_positive;

void validate_limits(const PropulsionLimits& limits, const std::string& where) {
  require_positive(limits.max_amplitude_T_per_m, where + ".max_amplitude_T_per_m");
  require_positive(limits.max_slew_T_per_m_per_s, where + ".max_slew_T_per_m_per_s");
  require_positive(limits.max_duty_cycle, where + ".max_duty_cycle");
  if (limits.max_duty_cycle > 1.0) bad_value(where + ".max_duty_cycle", format_number(limits.max_duty_cycle) + " exceeds 1");
  require_positive(limits.duty_window_s, where + ".duty_window_s");
}

mri::GradientWaveform LimitedGradient::lobe() const {
  return mri::GradientWaveform::trapezoid(amplitude_T_per_m_, ramp_s_, flat_s_);
}

mri::GradientWaveform LimitedGradient::waveform() const {
  mri::GradientWaveform w;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < count_; ++k) {
    const double t0 = static_cast<double>(k) * period_s_;
    for (const auto& [t, g] : {std::pair{t0, zero}, std::pair{t0 + ramp_s_, amplitude_T_per_m_},
                               std::pair{t0 + ramp_s_ + flat_s_, amplitude_T_per_m_}, std::pair{t0 + lobe_s(), zero}}) {
      if (!w.time_s.empty() && t <= w.time_s.back() && g == w.gradient_T_per_m.back()) continue;  // joined lobes, no flat
      w.time_s.push_back(t);
      w.gradient_T_per_m.push_back(g);
    }
  }
  return w;
}

GradientLimiter::GradientLimiter(PropulsionLimits limits) : limits_(limits) { validate_limits(limits_); }

double GradientLimiter::energy_between(const Issued& lobe, double a_s, double b_s) {
  const double r = lobe.ramp_s, f = lobe.flat_s, length = 2.0 * r + f;
  // Energy from the lobe start to tau (|A|^2 = 1): t^3 / (3 r^2) on the ramps, linear on the flat top.
  auto from_start = [&](double tau) {
    tau = std::clamp(tau, 0.0, length);
    if (tau <= r) return tau * tau * tau / (3.0 * r * r);
    if (tau <= r + f) return r / 3.0 + (tau - r);
    const double left = length - tau;
    return 2.0 * r / 3.0 + f - left * left * left / (3.0 * r * r);
  };
  if (b_s <= a_s) return 0.0;
  return lobe.energy_rate_T2_per_m2 * (from_start(b_s - lobe.start_s) - from_start(a_s - lobe.start_s));
}

LimitedGradient GradientLimiter::shape(const Eigen::Vector3d& requested_T_per_m, double lobe_flat_s, std::size_t count,
                                       double period_s, double t_start_s) {
  if (!std::isfinite(lobe_flat_s) || lobe_flat_s < 0.0) bad_value("lobe_flat_s", format_number(lobe_flat_s) + " must be >= 0");
  if (!std::isfinite(t_start_s)) bad_value("t_start_s", "must be finite");
  if (!requested_T_per_m.allFinite()) bad_value("requested_T_per_m", "must be finite");
  const double ramp = limits_.ramp_s(), length = 2.0 * ramp + lobe_flat_s;
  if (count > 1 && !(period_s >= length * (1.0 - 1e-12)))
    bad_value("period_s", format_number(period_s) + " s is shorter than the lobe (" + format_number(length) + " s)");
  if (!issued_.empty() && t_start_s < issued_.back().end_s() - 1e-9)
    bad_value("t_start_s", format_number(t_start_s) + " s is before the end of the last issued lobe (" +
                               format_number(issued_.back().end_s()) + " s)");

  const double gmax = limits_.max_amplitude_T_per_m, window = limits_.duty_window_s;
  Eigen::Vector3d amplitude = requested_T_per_m;
  const double requested_norm = amplitude.norm();
  if (requested_norm > gmax) amplitude *= gmax / requested_norm;

  // Lobes that can no longer reach a window ending at or after the new ones.
  while (!issued_.empty() && issued_.front().end_s() < t_start_s - 2.0 * window - length) issued_.pop_front();

  // Duty: a window [t - W, t] ending inside new lobe k (or in the gap after it) lies inside
  // [e_k - W - L, e_k], e_k its end and L its length; counting every lobe that overlaps that wider
  // interval in full bounds the energy of every such window, so s^2 n_k E1 + H_k <= budget for each k
  // keeps every window within the budget (conservative by at most one lobe's energy).
  const double lobe_energy_per_T2 = lobe_flat_s + 2.0 * ramp / 3.0;  // integral of |G|^2 / |A|^2
  const double unit_energy = amplitude.squaredNorm() * lobe_energy_per_T2;
  const double budget = limits_.max_duty_cycle * gmax * gmax * window;
  double scale2 = 1.0;
  if (unit_energy > 0.0 && count > 0) {
    std::vector<double> prefix(issued_.size() + 1, 0.0);  // history energy, cumulative from the oldest
    for (std::size_t i = 0; i < issued_.size(); ++i) {
      const Issued& h = issued_[i];
      prefix[i + 1] = prefix[i] + h.energy_rate_T2_per_m2 * (h.flat_s + 2.0 * h.ramp_s / 3.0);
    }
    std::size_t first_history = 0;  // first issued lobe ending after the interval start (starts only increase)
    std::size_t first_new = 0;
    for (std::size_t k = 0; k < count; ++k) {
      const double end_k = t_start_s + static_cast<double>(k) * period_s + length;
      const double from = end_k - window - length;
      while (first_history < issued_.size() && issued_[first_history].end_s() <= from) ++first_history;
      while (t_start_s + static_cast<double>(first_new) * period_s + length <= from) ++first_new;
      const double history = prefix.back() - prefix[first_history];
      const double new_lobes = static_cast<double>(k + 1 - first_new);
      const double room = std::max(0.0, budget - history);
      scale2 = std::min(scale2, room / (new_lobes * unit_energy));
    }
  }
  // A hair below the bound so rounding in the caller's integration never reads as a violation.
  const double duty_scale = scale2 >= 1.0 ? 1.0 : std::sqrt(scale2) * (1.0 - 1e-9);
  amplitude *= duty_scale;
  const double scale = requested_norm > 0.0 ? amplitude.norm() / requested_norm : 1.0;

  for (std::size_t k = 0; k < count; ++k)
    issued_.push_back({t_start_s + static_cast<double>(k) * period_s, ramp, lobe_flat_s, amplitude.squaredNorm()});
  return LimitedGradient(amplitude, ramp, lobe_flat_s, count, count > 1 ? period_s : std::max(period_s, length),
                         t_start_s, scale);
}

double GradientLimiter::duty_used(double t_s) const {
  const double window = limits_.duty_window_s, gmax = limits_.max_amplitude_T_per_m;
  double energy = 0.0;
  for (const Issued& lobe : issued_)
    if (lobe.end_s() > t_s - window && lobe.start_s < t_s) energy += energy_between(lobe, t_s - window, t_s);
  return energy / (gmax * gmax * window);
}

}  // namespace mrnav::control
