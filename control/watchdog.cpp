#include "control/watchdog.hpp"

#include <algorithm>
#include <cmath>

#include "control/value_checks.hpp"

namespace mrnav::control {
namespace {

using detail::format_number;

// Integral of |G|^2 over [a, b] of a piecewise-linear waveform (zero outside it).
double energy_between(const mri::GradientWaveform& w, double a_s, double b_s) {
  double energy = 0.0;
  for (std::size_t i = 1; i < w.time_s.size(); ++i) {
    const double lo = std::max(a_s, w.time_s[i - 1]), hi = std::min(b_s, w.time_s[i]);
    if (hi <= lo) continue;
    const Eigen::Vector3d ga = w.at(lo), gb = w.at(hi);
    energy += (hi - lo) * (ga.dot(ga) + ga.dot(gb) + gb.dot(gb)) / 3.0;
  }
  return energy;
}

}  // namespace

std::optional<std::string> limit_violation(const mri::GradientWaveform& w, const PropulsionLimits& limits) {
  // Relative slack for rounding in the waveform's own arithmetic.
  constexpr double kSlack = 1e-9;
  if (w.time_s.size() != w.gradient_T_per_m.size()) return "breakpoint times and gradients differ in count";
  for (std::size_t i = 0; i < w.time_s.size(); ++i) {
    if (!w.gradient_T_per_m[i].allFinite() || !std::isfinite(w.time_s[i])) return "non-finite breakpoint";
    if (i > 0 && w.time_s[i] < w.time_s[i - 1]) return "breakpoint times decrease";
  }
  const double peak = w.peak_T_per_m().norm();
  if (peak > limits.max_amplitude_T_per_m * (1.0 + kSlack))
    return "amplitude " + format_number(peak * 1e3) + " mT/m exceeds " + format_number(limits.max_amplitude_T_per_m * 1e3) + " mT/m";
  const double slew = w.max_slew_T_per_m_per_s();
  if (slew > limits.max_slew_T_per_m_per_s * (1.0 + kSlack))
    return "slew " + format_number(slew) + " T/m/s exceeds " + format_number(limits.max_slew_T_per_m_per_s) + " T/m/s";
  const double window = limits.duty_window_s;
  const double budget = limits.max_duty_cycle * limits.max_amplitude_T_per_m * limits.max_amplitude_T_per_m * window;
  if (w.energy_T2_per_m2_s() <= budget) return std::nullopt;  // no window can hold more than all of it
  for (double t : w.time_s) {
    const double worst = std::max(energy_between(w, t - window, t), energy_between(w, t, t + window));
    if (worst > budget * (1.0 + kSlack))
      return "duty " + format_number(worst / budget * limits.max_duty_cycle) + " over " + format_number(window) + " s exceeds " +
             format_number(limits.max_duty_cycle);
  }
  return std::nullopt;
}

Watchdog::Watchdog(WatchdogOptions options, PropulsionLimits limits) : options_(options), limits_(limits) {
  detail::require_non_negative(options_.late_tolerance_s, "watchdog.late_tolerance_s");
  validate_limits(limits_);
}

WatchdogVerdict Watchdog::check(const CycleObservation& o) const {
  WatchdogVerdict v;
  auto raise = [&](const char* kind, std::string detail) { v.events.push_back({o.time_s, kind, std::move(detail)}); };
  if (!o.frame_timing) {
    raise("missing_frame", o.missing_detail.empty() ? "no frame" : o.missing_detail);
  } else {
    const double delay = o.frame_timing->arrival_s - o.frame_timing->end_s;
    if (delay > options_.late_tolerance_s)
      raise("late_frame", "frame " + std::to_string(o.frame_timing->index) + " arrived " + format_number(delay * 1e3) +
                              " ms after its end (tolerance " + format_number(options_.late_tolerance_s * 1e3) + " ms)");
  }
  if (o.localizer_error) raise("localizer_failure", *o.localizer_error);
  if (o.target_lost) raise("lost_target", "the target's track is lost");
  if (o.command)
    if (const auto why = limit_violation(*o.command, limits_)) raise("command_outside_limits", *why);
  v.zero_propulsion = !v.events.empty();
  return v;
}

}  // namespace mrnav::control
