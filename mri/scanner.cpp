#include "mri/scanner.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace mrnav::mri {

AcquiredProjection Scanner::acquire_projection(const ProjectionRequest&) {
  throw Error(ErrorCode::kUnavailable, "this scanner does not play projections");
}

Eigen::Vector3d GradientWaveform::at(double t_s) const {
  if (time_s.empty() || t_s < time_s.front() || t_s > time_s.back()) return Eigen::Vector3d::Zero();
  const auto upper = std::upper_bound(time_s.begin(), time_s.end(), t_s);
  if (upper == time_s.end()) return gradient_T_per_m.back();
  const std::size_t i = static_cast<std::size_t>(upper - time_s.begin());
  const double span = time_s[i] - time_s[i - 1];
  const double w = span > 0.0 ? (t_s - time_s[i - 1]) / span : 1.0;
  return (1.0 - w) * gradient_T_per_m[i - 1] + w * gradient_T_per_m[i];
}

double GradientWaveform::energy_T2_per_m2_s() const {
  // |G|^2 of a linear segment a -> b integrates exactly to dt (a.a + a.b + b.b) / 3.
  double energy = 0.0;
  for (std::size_t i = 1; i < time_s.size(); ++i) {
    const Eigen::Vector3d& a = gradient_T_per_m[i - 1];
    const Eigen::Vector3d& b = gradient_T_per_m[i];
    energy += (time_s[i] - time_s[i - 1]) * (a.dot(a) + a.dot(b) + b.dot(b)) / 3.0;
  }
  return energy;
}

Eigen::Vector3d GradientWaveform::peak_T_per_m() const {
  Eigen::Vector3d peak = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& g : gradient_T_per_m)
    if (g.norm() > peak.norm()) peak = g;
  return peak;
}

double GradientWaveform::max_slew_T_per_m_per_s() const {
  double slew = 0.0;
  for (std::size_t i = 1; i < time_s.size(); ++i) {
    const double dt = time_s[i] - time_s[i - 1];
    const double step = (gradient_T_per_m[i] - gradient_T_per_m[i - 1]).cwiseAbs().maxCoeff();
    if (step > 0.0) slew = std::max(slew, dt > 0.0 ? step / dt : INFINITY);
  }
  return slew;
}

GradientWaveform GradientWaveform::zero(double duration_s) {
  return {{0.0, duration_s}, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
}

GradientWaveform GradientWaveform::trapezoid(const Eigen::Vector3d& flat_T_per_m, double ramp_s, double flat_s) {
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  return {{0.0, ramp_s, ramp_s + flat_s, 2.0 * ramp_s + flat_s}, {zero, flat_T_per_m, flat_T_per_m, zero}};
}

}  // namespace mrnav::mri
