#include "mri/kspace.hpp"

#include <algorithm>
#include <cmath>

#include "core/constants.hpp"
#include "core/units.hpp"

namespace mrnav::mri {
namespace {

// Integral of a piecewise-linear waveform over [a, b] (times in the block).
double integral(const std::vector<Gradient::Point>& p, double a, double b) {
  if (p.size() < 2 || b <= a) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double t0 = std::max(a, p[i - 1].t_s), t1 = std::min(b, p[i].t_s);
    if (t1 <= t0) continue;
    const double span = p[i].t_s - p[i - 1].t_s;
    auto value = [&](double t) {
      return p[i - 1].value_Hz_per_m + (p[i].value_Hz_per_m - p[i - 1].value_Hz_per_m) * (t - p[i - 1].t_s) / span;
    };
    sum += 0.5 * (value(t0) + value(t1)) * (t1 - t0);
  }
  return sum;
}

}  // namespace

double flip_angle_rad(const RfPulse& rf) {
  // Sample i covers the cell between the midpoints to its neighbours (the pulse edges at the ends).
  double area = 0.0;
  const std::size_t n = rf.magnitude.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double left = i == 0 ? 0.0 : 0.5 * (rf.t_s[i - 1] + rf.t_s[i]);
    const double right = i + 1 == n ? rf.shape_duration_s : 0.5 * (rf.t_s[i] + rf.t_s[i + 1]);
    area += rf.amplitude_Hz * rf.magnitude[i] * std::cos(rf.phase_rad[i]) * (right - left);  // sinc lobes subtract
  }
  return 2.0 * kPi * std::abs(area);
}

std::vector<Eigen::Vector3d> kspace_trajectory(const Sequence& seq) {
  std::vector<Eigen::Vector3d> k_samples;
  k_samples.reserve(seq.sample_count());
  Eigen::Vector3d k = Eigen::Vector3d::Zero();
  for (const Block& blk : seq.blocks) {
    std::vector<Gradient::Point> wf[3];
    for (int a = 0; a < 3; ++a)
      if (blk.gradient(a)) wf[a] = blk.gradient(a)->breakpoints();
    double t = 0.0;
    auto advance = [&](double to) {
      for (int a = 0; a < 3; ++a) k[a] += integral(wf[a], t, to);
      t = to;
    };
    // Events in time order: the RF centre, then the ADC samples (ADC never overlaps RF here).
    struct Event {
      double t_s;
      int kind;  // 0: RF centre, 1: sample
    };
    std::vector<Event> events;
    double rf_center = -1.0;
    if (blk.rf) {
      rf_center = blk.rf->delay_s + (blk.rf->center_s >= 0.0 ? blk.rf->center_s : 0.5 * blk.rf->shape_duration_s);
      events.push_back({rf_center, 0});
    }
    if (blk.adc)
      for (std::size_t i = 0; i < blk.adc->num_samples; ++i) events.push_back({blk.adc->sample_time_s(i), 1});
    std::stable_sort(events.begin(), events.end(), [](const Event& x, const Event& y) { return x.t_s < y.t_s; });
    for (const Event& e : events) {
      advance(e.t_s);
      if (e.kind == 1) {
        k_samples.push_back(k);
        continue;
      }
      const bool refocus = blk.rf->use == 'r' || (blk.rf->use != 'e' && flip_angle_rad(*blk.rf) >= units::deg_to_rad(150.0));
      if (refocus) k = -k;
      else k.setZero();
    }
    advance(blk.duration_s);
  }
  return k_samples;
}

}  // namespace mrnav::mri
