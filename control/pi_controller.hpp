#pragma once
// PI position controller (thesis 6.3.4: a two-dimensional PI controller over
// waypoints): the position error [m] becomes a propulsion gradient [T/m],
//   G = sat( kp e + ki integral(e dt) + G_ff ),
// on the controlled axes only (2D: e.g. x and z of a coronal plane; 3D: all).
// sat() scales the vector down to |G| <= max_amplitude (direction kept).
// Anti-windup by conditional integration (clamping): while the output is
// saturated, the integrator takes a step only if that step does not increase
// the unsaturated output's norm, so it can unwind but not wind up.

#include <Eigen/Core>
#include <array>
#include <string_view>

namespace mrnav::control {

struct PiGains {
  double kp_T_per_m_per_m = 0.5;     // [T/m per m of error]  (= mT/m per mm)
  double ki_T_per_m_per_m_s = 0.02;  // [T/m per m s]
};

// Throws mrnav::Error(kInvalidInput) naming the field: negative or non-finite gains, both zero.
void validate_gains(const PiGains& gains, std::string_view where = "gains");

class PiController {
 public:
  // feedforward_T_per_m (gravity/buoyancy compensation, the caller's) is added on every axis
  // before saturation. Throws kInvalidInput for bad gains, no controlled axis or max_amplitude <= 0.
  PiController(PiGains gains, std::array<bool, 3> controlled_axes, double max_amplitude_T_per_m,
               const Eigen::Vector3d& feedforward_T_per_m = Eigen::Vector3d::Zero());

  // One control step: error = target - estimate [m], held for dt_s [s] (the integrator's step).
  Eigen::Vector3d update(const Eigen::Vector3d& error_m, double dt_s);
  void reset() { integral_m_s_.setZero(); saturated_ = false; }

  const Eigen::Vector3d& integral_m_s() const { return integral_m_s_; }
  bool saturated() const { return saturated_; }  // of the last update
  const Eigen::Vector3d& axis_mask() const { return mask_; }

 private:
  Eigen::Vector3d unsaturated(const Eigen::Vector3d& error_m, const Eigen::Vector3d& integral_m_s) const;

  PiGains gains_;
  Eigen::Vector3d mask_;
  double max_amplitude_T_per_m_;
  Eigen::Vector3d feedforward_T_per_m_;
  Eigen::Vector3d integral_m_s_ = Eigen::Vector3d::Zero();
  bool saturated_ = false;
};

}  // namespace mrnav::control
