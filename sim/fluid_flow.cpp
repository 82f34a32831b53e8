#include "sim/fluid_flow.hpp"

#include <cmath>
#include <vector>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "sim/vector_json.hpp"
#include "core/units.hpp"

namespace mrnav::sim {
namespace {

[[noreturn]] void invalid(const std::string& where, const std::string& what) {
  throw Error(ErrorCode::kInvalidInput, where + what);
}

}  // namespace

FlowField FlowField::uniform(const Eigen::Vector3d& velocity) {
  FlowField f;
  f.kind = Kind::kUniform;
  f.uniform_velocity_m_s = velocity;
  return f;
}

FlowField FlowField::poiseuille(const Eigen::Vector3d& point, const Eigen::Vector3d& direction, double radius,
                                double max_velocity) {
  FlowField f;
  f.kind = Kind::kPoiseuille;
  f.axis_point_m = point;
  f.axis = direction.norm() > 0.0 ? Eigen::Vector3d(direction.normalized()) : direction;
  f.radius_m = radius;
  f.max_velocity_m_s = max_velocity;
  return f;
}

FlowField FlowField::pulsating(double amplitude, double frequency_Hz) const {
  FlowField f = *this;
  f.pulsatile_amplitude = amplitude;
  f.pulsatile_frequency_Hz = frequency_Hz;
  return f;
}

double FlowField::pulsatile_factor(double t_s) const {
  if (pulsatile_amplitude == 0.0) return 1.0;
  return 1.0 + pulsatile_amplitude * std::sin(2.0 * kPi * pulsatile_frequency_Hz * t_s);
}

Eigen::Vector3d FlowField::velocity_m_s(const Eigen::Vector3d& p_m, double t_s) const {
  switch (kind) {
    case Kind::kNone: return Eigen::Vector3d::Zero();
    case Kind::kUniform: return pulsatile_factor(t_s) * uniform_velocity_m_s;
    case Kind::kPoiseuille: {
      const Eigen::Vector3d d = p_m - axis_point_m;
      const double r2 = (d - d.dot(axis) * axis).squaredNorm();
      const double R2 = radius_m * radius_m;
      if (r2 >= R2) return Eigen::Vector3d::Zero();
      return pulsatile_factor(t_s) * max_velocity_m_s * (1.0 - r2 / R2) * axis;
    }
  }
  return Eigen::Vector3d::Zero();
}

void validate_flow(const FlowField& f, const std::string& where) {
  if (f.kind == FlowField::Kind::kUniform && !f.uniform_velocity_m_s.allFinite())
    invalid(where, ".velocity_mm_s: must be finite");
  if (f.kind == FlowField::Kind::kPoiseuille) {
    if (!(f.radius_m > 0.0) || !std::isfinite(f.radius_m)) invalid(where, ".radius_mm: must be > 0");
    if (!(std::abs(f.axis.norm() - 1.0) < 1e-9)) invalid(where, ".axis: expected a non-zero vector [x, y, z]");
    if (!f.axis_point_m.allFinite()) invalid(where, ".axis_point_mm: must be finite");
    if (!std::isfinite(f.max_velocity_m_s)) invalid(where, ".max_velocity_mm_s: must be finite");
  }
  if (!(f.pulsatile_amplitude >= 0.0) || !std::isfinite(f.pulsatile_amplitude))
    invalid(where, ".pulsatile_amplitude: must be >= 0");
  if (f.pulsatile_amplitude > 0.0 && (!(f.pulsatile_frequency_Hz > 0.0) || !std::isfinite(f.pulsatile_frequency_Hz)))
    invalid(where, ".pulsatile_frequency_Hz: must be > 0 when pulsatile_amplitude > 0");
}

FlowField read_flow(const json::Json& j, const std::string& where) {
  json::ObjectReader r(j, where);
  const std::string kind = r.required<std::string>("kind");
  FlowField f;
  if (kind == "none") {
    f.kind = FlowField::Kind::kNone;
  } else if (kind == "uniform") {
    f = FlowField::uniform(read_vec3(r, "velocity_mm_s", where, 1e-3));
  } else if (kind == "poiseuille") {
    const Eigen::Vector3d point = read_vec3(r, "axis_point_mm", where, 1e-3);
    const Eigen::Vector3d axis = read_vec3(r, "axis", where, 1.0);
    if (!(axis.norm() > 1e-12)) invalid(where, ".axis: expected a non-zero vector [x, y, z]");
    f = FlowField::poiseuille(point, axis, units::mm_to_m(r.required<double>("radius_mm")),
                              units::mm_to_m(r.required<double>("max_velocity_mm_s")));
  } else {
    invalid(where, ".kind: expected \"none\", \"uniform\" or \"poiseuille\", got \"" + kind + "\"");
  }
  r.optional("pulsatile_amplitude", f.pulsatile_amplitude);
  r.optional("pulsatile_frequency_Hz", f.pulsatile_frequency_Hz);
  r.finish();
  validate_flow(f, where);
  return f;
}

json::Json flow_to_json(const FlowField& f) {
  json::Json j;
  switch (f.kind) {
    case FlowField::Kind::kNone: j["kind"] = "none"; break;
    case FlowField::Kind::kUniform:
      j["kind"] = "uniform";
      j["velocity_mm_s"] = vec3_json(f.uniform_velocity_m_s, 1e3);
      break;
    case FlowField::Kind::kPoiseuille:
      j["kind"] = "poiseuille";
      j["axis_point_mm"] = vec3_json(f.axis_point_m, 1e3);
      j["axis"] = vec3_json(f.axis, 1.0);
      j["radius_mm"] = units::m_to_mm(f.radius_m);
      j["max_velocity_mm_s"] = units::m_to_mm(f.max_velocity_m_s);
      break;
  }
  if (f.pulsatile_amplitude != 0.0) {
    j["pulsatile_amplitude"] = f.pulsatile_amplitude;
    j["pulsatile_frequency_Hz"] = f.pulsatile_frequency_Hz;
  }
  return j;
}

}  // namespace mrnav::sim
