#pragma once
// Background flow of the fluid the capsules move in (PHYSICS.md, "Capsule
// dynamics": vessel scenarios add a flow field). The drag acts on the velocity
// relative to this flow. Either kind may pulsate: the whole field is scaled by
// (1 + amplitude sin(2 pi f t)), the cardiac-like modulation of Folio & Ferreira.

#include <Eigen/Core>
#include <string>

#include "core/json.hpp"

namespace mrnav::sim {

struct FlowField {
  enum class Kind { kNone, kUniform, kPoiseuille };
  Kind kind = Kind::kNone;
  // kUniform: the same velocity everywhere.
  Eigen::Vector3d uniform_velocity_m_s = Eigen::Vector3d::Zero();
  // kPoiseuille: a straight tube through `axis_point_m` along `axis` (unit) of
  // radius `radius_m`; v = max_velocity (1 - r^2/R^2) along the axis inside, 0 outside.
  Eigen::Vector3d axis_point_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double radius_m = 0.0;
  double max_velocity_m_s = 0.0;
  // Pulsation (both kinds): factor 1 + amplitude sin(2 pi frequency t); amplitude 0 is steady.
  double pulsatile_amplitude = 0.0;
  double pulsatile_frequency_Hz = 0.0;

  static FlowField none() { return {}; }
  static FlowField uniform(const Eigen::Vector3d& velocity_m_s);
  static FlowField poiseuille(const Eigen::Vector3d& axis_point_m, const Eigen::Vector3d& axis, double radius_m,
                              double max_velocity_m_s);
  FlowField pulsating(double amplitude, double frequency_Hz) const;

  double pulsatile_factor(double t_s) const;
  Eigen::Vector3d velocity_m_s(const Eigen::Vector3d& p_m, double t_s) const;
};

// Throws mrnav::Error(kInvalidInput) naming `where` and the field when the flow
// is not usable (a tube of non-positive radius, a zero axis, a negative amplitude...).
void validate_flow(const FlowField& flow, const std::string& where);

// JSON (mm and mm/s at the boundary; docs/navigation.md, "World"):
//   {"kind": "none"} | {"kind": "uniform", "velocity_mm_s": [x, y, z]} |
//   {"kind": "poiseuille", "axis_point_mm": [..], "axis": [..], "radius_mm": R, "max_velocity_mm_s": v}
//   plus optional "pulsatile_amplitude" and "pulsatile_frequency_Hz" for either.
FlowField read_flow(const json::Json& j, const std::string& where);
json::Json flow_to_json(const FlowField& flow);

}  // namespace mrnav::sim
