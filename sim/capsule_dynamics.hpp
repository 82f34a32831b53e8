#pragma once
// The world's mechanics (PHYSICS.md, "Capsule dynamics"): rigid
// spheres pushed by the scanner's gradient (F = V_m Ms G, saturated along B0),
// with Schiller-Naumann drag relative to the background flow, added mass,
// buoyancy and gravity, impacts with restitution and friction and resting or
// sliding contact with Coulomb friction against the container, the water
// surface and the obstacles. Integrated with SUNDIALS CVODE (reinitialised at
// every breakpoint of the gradient and at every contact event; the contacts are
// root functions on the gap). Floating capsules keep their height at the water
// surface and move in that plane. Capsules do not collide with each other.

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mri/scanner.hpp"
#include "sim/world.hpp"

namespace mrnav::sim {

struct ContactEvent {
  double time_s = 0.0;
  std::size_t capsule = 0;
  std::string what;               // "floor", "surface", "lid", "wall x-", "wall z+", "obstacle 2", ...
  double normal_speed_m_s = 0.0;  // approach speed along the surface normal before the event (>= 0)
  bool impact = true;             // false: a slow approach that became a resting/sliding contact
};

class CapsuleDynamics {
 public:
  // Validates the world (validate_world: throws mrnav::Error kInvalidInput naming
  // the field). Floating capsules start at the surface height. Capsules that
  // start touching a surface (not moving away from it) start in resting contact.
  explicit CapsuleDynamics(World world);
  ~CapsuleDynamics();
  CapsuleDynamics(CapsuleDynamics&&) noexcept;
  CapsuleDynamics& operator=(CapsuleDynamics&&) noexcept;

  // Advances every capsule by the waveform's duration under the gradient G(t)
  // (piecewise linear, on the scanner's axes). Dynamics time continues from time_s().
  void advance(const mri::GradientWaveform& gradient);
  void advance_zero(double duration_s);  // no gradient

  double time_s() const;
  const std::vector<Eigen::Vector3d>& positions_m() const;
  const std::vector<Eigen::Vector3d>& velocities_m_s() const;
  // (t, positions) over the last advance(): its start, every 5 ms, every
  // breakpoint and every contact event; linear interpolation between samples is
  // accurate to well below a micrometre at capsule speeds.
  std::vector<std::pair<double, std::vector<Eigen::Vector3d>>> last_trajectory() const;
  // Positions at time t_s within the last advance(), interpolated linearly in last_trajectory().
  std::vector<Eigen::Vector3d> positions_at(double t_s) const;
  std::vector<ContactEvent> take_events();  // since the last call
  std::size_t collisions() const;           // impacts counted so far (not resting contacts)
  // The surfaces capsule `capsule` rests or slides on now ("floor", "wall x+", ...).
  std::vector<std::string> contacts(std::size_t capsule) const;

  // The force of a gradient of this magnitude on the capsule: V_m Ms |G| [N].
  static double magnetic_force_N(const CapsuleBody& body, double gradient_T_per_m);
  const World& world() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrnav::sim
