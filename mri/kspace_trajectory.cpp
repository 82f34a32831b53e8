#include "mri/kspace_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include "core/constants.hpp"

namespace mrnav::mri {
namespace {

// Integral of a gradient from its block's start to t, through its piecewise-linear breakpoints.
double area_until(const std::vector<Gradient::Point>& p, double t) {
  double a = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double t0 = p[i - 1].t_s, t1 = p[i].t_s;
    if (t <= t0) break;
    if (t1 <= t0) continue;
    const double te = std::min(t, t1);
    const double v0 = p[i - 1].value_Hz_per_m, v1 = p[i].value_Hz_per_m;
    a += 0.5 * (v0 + v0 + (v1 - v0) * (te - t0) / (t1 - t0)) * (te - t0);
  }
  return a;
}

}  // namespace

double flip_angle_rad(const RfPulse& rf) {
  std::complex<double> sum = 0.0;
  const std::size_t n = rf.magnitude.size();
  if (!rf.time_shaped) {
    for (std::size_t i = 0; i < n; ++i) sum += std::polar(rf.magnitude[i], rf.phase_rad[i]) * rf.raster_s;
  } else {
    for (std::size_t i = 1; i < n; ++i)
      sum += 0.5 * (std::polar(rf.magnitude[i], rf.phase_rad[i]) + std::polar(rf.magnitude[i - 1], rf.phase_rad[i - 1])) *
             (rf.t_s[i] - rf.t_s[i - 1]);
  }
  return 2 * kPi * std::abs(sum) * std::abs(rf.amplitude_Hz);
}

char rf_role(const RfPulse& rf) {
  switch (rf.use) {
    case 'e':
    case 'i':
    case 's': return 'e';
    case 'r': return 'r';
    default: return flip_angle_rad(rf) < 90.01 * kPi / 180.0 ? 'e' : 'r';
  }
}

KSpaceTrajectory kspace_trajectory(const Sequence& sequence) {
  KSpaceTrajectory out;
  Eigen::Vector3d k = Eigen::Vector3d::Zero();
  std::map<std::string, int> counters;
  double start = 0.0, t_exc = 0.0;
  std::size_t readout = 0;
  for (std::size_t bi = 0; bi < sequence.blocks.size(); ++bi) {
    const Block& b = sequence.blocks[bi];
    std::vector<Gradient::Point> pts[3];
    for (int a = 0; a < 3; ++a)
      if (b.gradient(a)) pts[a] = b.gradient(a)->breakpoints();
    auto area = [&](double t) {
      Eigen::Vector3d v;
      for (int a = 0; a < 3; ++a) v[a] = pts[a].empty() ? 0.0 : area_until(pts[a], t);
      return v;
    };
    double t_rf = -1.0;
    Eigen::Vector3d k_after = Eigen::Vector3d::Zero();
    if (b.rf) {
      t_rf = b.rf->delay_s + std::max(0.0, b.rf->center_s);
      if (rf_role(*b.rf) == 'e') {
        t_exc = start + t_rf;
        out.excitation_times_s.push_back(t_exc);
      } else {
        k_after = -(k + area(t_rf));
      }
    }
    auto k_at = [&](double t) -> Eigen::Vector3d {
      if (t_rf < 0.0 || t < t_rf) return k + area(t);
      return k_after + area(t) - area(t_rf);
    };
    for (const Label& l : b.labels) counters[l.name] = l.op == Label::Op::kSet ? l.value : counters[l.name] + l.value;
    if (b.adc) {
      for (std::size_t i = 0; i < b.adc->num_samples; ++i) {
        const double t = b.adc->sample_time_s(i);
        out.samples.push_back({bi, readout, i, start + t, start + t - t_exc, k_at(t)});
      }
      out.labels.push_back(counters);
      ++readout;
    }
    k = k_at(b.duration_s);
    start += b.duration_s;
  }
  return out;
}

}  // namespace mrnav::mri
