#include "sim/balanced_ssfp.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "core/constants.hpp"

namespace mrnav::sim {
namespace {

Eigen::Matrix3d matrix(const Rotation& r) {
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return m;
}

// Free precession (and the frame's extra turn) with relaxation over t.
Eigen::Matrix3d free_evolution(double t_s, double extra_turn_rad, double t1_s, double t2_s, double f_Hz) {
  const Eigen::Matrix3d p = matrix(z_rotation(-2.0 * kPi * f_Hz * t_s + extra_turn_rad));
  const Eigen::Vector3d e(std::exp(-t_s / t2_s), std::exp(-t_s / t2_s), std::exp(-t_s / t1_s));
  return e.asDiagonal() * p;
}

}  // namespace

std::complex<double> balanced_ssfp_echo(const BalancedSsfp& s, double t1_s, double t2_s, double f_Hz) {
  const double free_s = s.tr_s - s.pulse_duration_s;
  const Eigen::Matrix3d r = matrix(s.pulse);
  const Eigen::Matrix3d a = r * free_evolution(free_s, s.alternating ? kPi : 0.0, t1_s, t2_s, f_Hz);
  const Eigen::Vector3d b = r * Eigen::Vector3d(0.0, 0.0, 1.0 - std::exp(-free_s / t1_s));
  const Eigen::Vector3d after_pulse = (Eigen::Matrix3d::Identity() - a).partialPivLu().solve(b);
  const Eigen::Vector3d at_echo = free_evolution(s.te_s - 0.5 * s.pulse_duration_s, 0.0, t1_s, t2_s, f_Hz) * after_pulse;
  return {at_echo.x(), at_echo.y()};
}

}  // namespace mrnav::sim
