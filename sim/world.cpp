#include "sim/world.hpp"

#include <cmath>
#include <sstream>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "sim/vector_json.hpp"
#include "core/units.hpp"

namespace mrnav::sim {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw Error(ErrorCode::kInvalidInput, message); }

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string mm(const Eigen::Vector3d& p_m) {
  return "(" + num(p_m.x() * 1e3) + ", " + num(p_m.y() * 1e3) + ", " + num(p_m.z() * 1e3) + ") mm";
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

double CapsuleBody::volume_m3() const { return 4.0 / 3.0 * kPi * radius_m * radius_m * radius_m; }

Eigen::Vector3d World::up() const {
  const double g = gravity_m_s2.norm();
  return g > 0.0 ? Eigen::Vector3d(-gravity_m_s2 / g) : Eigen::Vector3d(0.0, -1.0, 0.0);
}

double World::floor_height_m() const {
  const Eigen::Vector3d u = up();
  return container.min_m.cwiseProduct(u).cwiseMin(container.max_m.cwiseProduct(u)).sum();
}

double World::top_height_m() const {
  const Eigen::Vector3d u = up();
  return container.min_m.cwiseProduct(u).cwiseMax(container.max_m.cwiseProduct(u)).sum();
}

void validate_world(const World& w, const std::string& where) {
  const Container& c = w.container;
  if (!c.min_m.allFinite() || !c.max_m.allFinite() || !(c.min_m.array() < c.max_m.array()).all())
    invalid(where + ".container: min_mm must be below max_mm on every axis, got min " + mm(c.min_m) + ", max " +
            mm(c.max_m));
  if (!w.gravity_m_s2.allFinite()) invalid(where + ".gravity_m_s2: must be finite");
  const Eigen::Vector3d up = w.up();
  const double floor = w.floor_height_m(), top = w.top_height_m();
  if (!std::isfinite(c.water_surface_m) || c.water_surface_m <= floor || c.water_surface_m > top + 1e-12)
    invalid(where + ".container.water_surface_mm: the surface height along up must lie in (" + num(floor * 1e3) +
            ", " + num(top * 1e3) + "] mm, got " + num(c.water_surface_m * 1e3));
  for (std::size_t k = 0; k < w.obstacles.size(); ++k) {
    const Obstacle& o = w.obstacles[k];
    if (!o.min_m.allFinite() || !o.max_m.allFinite() || !(o.min_m.array() < o.max_m.array()).all())
      invalid(where + ".obstacles[" + std::to_string(k) + "]: min_mm must be below max_mm on every axis");
  }
  if (!finite_positive(w.fluid.density_kg_m3)) invalid(where + ".fluid.density_kg_m3: must be > 0");
  if (!finite_positive(w.fluid.viscosity_Pa_s)) invalid(where + ".fluid.viscosity_Pa_s: must be > 0");
  validate_flow(w.flow, where + ".flow");
  if (!finite_positive(w.resting_speed_m_s)) invalid(where + ".resting_speed_mm_s: must be > 0");
  if (w.capsules.empty()) invalid(where + ".capsules: expected at least one capsule");
  if (w.start_positions_m.size() != w.capsules.size())
    invalid(where + ".capsules: " + std::to_string(w.capsules.size()) + " capsules but " +
            std::to_string(w.start_positions_m.size()) + " start positions");
  if (!w.start_velocities_m_s.empty() && w.start_velocities_m_s.size() != w.capsules.size())
    invalid(where + ".capsules: " + std::to_string(w.capsules.size()) + " capsules but " +
            std::to_string(w.start_velocities_m_s.size()) + " start velocities");
  for (std::size_t i = 0; i < w.capsules.size(); ++i) {
    const CapsuleBody& b = w.capsules[i];
    const std::string at = where + ".capsules[" + std::to_string(i) + "]";
    if (!finite_positive(b.radius_m)) invalid(at + ".radius_mm: must be > 0, got " + num(b.radius_m * 1e3));
    if (!finite_positive(b.mass_kg)) invalid(at + ".mass_g: must be > 0, got " + num(b.mass_kg * 1e3));
    if (!finite_positive(b.magnetic_volume_m3))
      invalid(at + ".magnetic_volume_mm3: must be > 0, got " + num(b.magnetic_volume_m3 * 1e9));
    if (b.magnetic_volume_m3 > b.volume_m3() * (1.0 + 1e-12))
      invalid(at + ".magnetic_volume_mm3: " + num(b.magnetic_volume_m3 * 1e9) +
              " mm^3 does not fit in the sphere of radius_mm " + num(b.radius_m * 1e3) + " (" +
              num(b.volume_m3() * 1e9) + " mm^3)");
    if (!finite_positive(b.saturation_A_per_m)) invalid(at + ".saturation_A_per_m: must be > 0");
    if (!(b.friction >= 0.0) || !std::isfinite(b.friction)) invalid(at + ".friction: must be >= 0");
    if (!(b.restitution >= 0.0 && b.restitution <= 1.0)) invalid(at + ".restitution: must lie in [0, 1]");
    if (b.floating && b.density_kg_m3() > w.fluid.density_kg_m3)
      invalid(at + ".floating: a capsule of density " + num(b.density_kg_m3()) +
              " kg/m^3 sinks in a fluid of density " + num(w.fluid.density_kg_m3) + " kg/m^3");
    if (b.floating && w.gravity_m_s2.norm() == 0.0) invalid(at + ".floating: needs gravity to define the surface");
    Eigen::Vector3d p = w.start_positions_m[i];
    if (!p.allFinite()) invalid(at + ".position_mm: must be finite");
    if (b.floating) p += (c.water_surface_m - p.dot(up)) * up;  // the height is the surface's
    if (!w.start_velocities_m_s.empty() && !w.start_velocities_m_s[i].allFinite())
      invalid(at + ".velocity_mm_s: must be finite");
    const double r = b.radius_m, slack = 1e-9;
    for (int e = 0; e < 3; ++e) {
      if (b.floating && std::abs(up[e]) > 0.99) continue;  // the faces above and below a floating capsule
      if (p[e] - r < c.min_m[e] - slack || p[e] + r > c.max_m[e] + slack)
        invalid(at + ".position_mm: the capsule at " + mm(p) + " (radius " + num(r * 1e3) +
                " mm) reaches outside the container " + mm(c.min_m) + " to " + mm(c.max_m));
    }
    if (!b.floating && p.dot(up) + r > c.water_surface_m + slack)
      invalid(at + ".position_mm: the capsule at " + mm(p) + " reaches above the water surface (height " +
              num(c.water_surface_m * 1e3) + " mm along up); mark it \"floating\" or lower it");
    for (std::size_t k = 0; k < w.obstacles.size(); ++k) {
      const double d = (p - w.obstacles[k].nearest_point_m(p)).norm();
      if (d < r - slack)
        invalid(at + ".position_mm: the capsule at " + mm(p) + " (radius " + num(r * 1e3) + " mm) overlaps obstacles[" +
                std::to_string(k) + "]");
    }
  }
}

void check_capsule_can_move(const World& w, double max_gradient_T_per_m, const std::string& where) {
  for (std::size_t i = 0; i < w.capsules.size(); ++i) {
    const CapsuleBody& b = w.capsules[i];
    const double weight_N = (b.mass_kg - w.fluid.density_kg_m3 * b.volume_m3()) * w.gravity_m_s2.norm();
    if (b.floating || weight_N <= 0.0) continue;  // no floor load: any force moves it
    const double force_N = b.magnetic_volume_m3 * b.saturation_A_per_m * std::abs(max_gradient_T_per_m);
    const double friction_N = b.friction * weight_N;
    if (force_N <= friction_N)
      invalid(where + ".capsules[" + std::to_string(i) + "]: the largest magnetic force " + num(force_N * 1e6) +
              " uN (at " + num(max_gradient_T_per_m * 1e3) + " mT/m) does not overcome the static friction " +
              num(friction_N * 1e6) + " uN of its weight on the floor: the capsule cannot move");
  }
}

World read_world(const json::Json& j, const std::string& where) {
  json::ObjectReader r(j, where);
  World w;
  {
    const std::string at = where + ".container";
    json::ObjectReader cr(r.child("container"), at);
    w.container.min_m = read_vec3(cr, "min_mm", at, 1e-3);
    w.container.max_m = read_vec3(cr, "max_mm", at, 1e-3);
    if (r.has("gravity_m_s2")) w.gravity_m_s2 = read_vec3(r, "gravity_m_s2", where, 1.0);
    w.container.water_surface_m = w.top_height_m();  // filled to the top by default
    if (cr.has("water_surface_mm")) w.container.water_surface_m = units::mm_to_m(cr.required<double>("water_surface_mm"));
    cr.finish();
  }
  if (r.has("obstacles")) {
    const json::Json& a = r.array("obstacles", kMaxObstacles);
    for (std::size_t k = 0; k < a.size(); ++k) {
      const std::string at = where + ".obstacles[" + std::to_string(k) + "]";
      json::ObjectReader orr(a[k], at);
      Obstacle o;
      o.min_m = read_vec3(orr, "min_mm", at, 1e-3);
      o.max_m = read_vec3(orr, "max_mm", at, 1e-3);
      orr.finish();
      w.obstacles.push_back(o);
    }
  }
  if (r.has("fluid")) {
    json::ObjectReader fr(r.child("fluid"), where + ".fluid");
    fr.optional("density_kg_m3", w.fluid.density_kg_m3);
    fr.optional("viscosity_Pa_s", w.fluid.viscosity_Pa_s);
    fr.finish();
  }
  if (r.has("flow")) w.flow = read_flow(r.child("flow"), where + ".flow");
  if (r.has("resting_speed_mm_s")) w.resting_speed_m_s = units::mm_to_m(r.required<double>("resting_speed_mm_s"));
  const json::Json& capsules = r.array("capsules", kMaxCapsules);
  bool any_velocity = false;
  std::vector<Eigen::Vector3d> velocities;
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const std::string at = where + ".capsules[" + std::to_string(i) + "]";
    json::ObjectReader cr(capsules[i], at);
    CapsuleBody b;
    b.name = "capsule" + std::to_string(i);
    cr.optional("name", b.name);
    b.radius_m = units::mm_to_m(cr.required<double>("radius_mm"));
    b.mass_kg = cr.required<double>("mass_g") * 1e-3;
    b.magnetic_volume_m3 = cr.required<double>("magnetic_volume_mm3") * 1e-9;
    b.saturation_A_per_m = cr.required<double>("saturation_A_per_m");
    cr.optional("floating", b.floating);
    cr.optional("friction", b.friction);
    cr.optional("restitution", b.restitution);
    w.capsules.push_back(b);
    w.start_positions_m.push_back(read_vec3(cr, "position_mm", at, 1e-3));
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    if (cr.has("velocity_mm_s")) {
      v = read_vec3(cr, "velocity_mm_s", at, 1e-3);
      any_velocity = true;
    }
    velocities.push_back(v);
    cr.finish();
  }
  if (any_velocity) w.start_velocities_m_s = velocities;
  r.finish();
  validate_world(w, where);
  return w;
}

json::Json world_to_json(const World& w) {
  json::Json j;
  j["container"] = {{"min_mm", vec3_json(w.container.min_m, 1e3)},
                    {"max_mm", vec3_json(w.container.max_m, 1e3)},
                    {"water_surface_mm", units::m_to_mm(w.container.water_surface_m)}};
  j["obstacles"] = json::Json::array();
  for (const Obstacle& o : w.obstacles)
    j["obstacles"].push_back({{"min_mm", vec3_json(o.min_m, 1e3)}, {"max_mm", vec3_json(o.max_m, 1e3)}});
  j["fluid"] = {{"density_kg_m3", w.fluid.density_kg_m3}, {"viscosity_Pa_s", w.fluid.viscosity_Pa_s}};
  j["flow"] = flow_to_json(w.flow);
  j["gravity_m_s2"] = vec3_json(w.gravity_m_s2, 1.0);
  j["resting_speed_mm_s"] = units::m_to_mm(w.resting_speed_m_s);
  j["capsules"] = json::Json::array();
  for (std::size_t i = 0; i < w.capsules.size(); ++i) {
    const CapsuleBody& b = w.capsules[i];
    json::Json c{{"name", b.name},
                 {"radius_mm", units::m_to_mm(b.radius_m)},
                 {"mass_g", b.mass_kg * 1e3},
                 {"magnetic_volume_mm3", b.magnetic_volume_m3 * 1e9},
                 {"saturation_A_per_m", b.saturation_A_per_m},
                 {"floating", b.floating},
                 {"friction", b.friction},
                 {"restitution", b.restitution},
                 {"position_mm", vec3_json(w.start_positions_m[i], 1e3)}};
    if (!w.start_velocities_m_s.empty()) c["velocity_mm_s"] = vec3_json(w.start_velocities_m_s[i], 1e3);
    j["capsules"].push_back(c);
  }
  return j;
}

}  // namespace mrnav::sim
