#include "sim/world_scene.hpp"

#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace mrnav::sim {
namespace {

Body box_body(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Material& m) {
  Body b;
  b.shape.kind = Shape::Kind::kBox;
  b.shape.center_m = 0.5 * (lo + hi);
  b.shape.size_m = hi - lo;
  b.material = m;
  return b;
}

}  // namespace

Scene world_scene(const World& world, double b0_T, double field_grid_mm, const PhantomMaterials& materials) {
  const Eigen::Vector3d up = world.up();
  int axis = -1;
  for (int a = 0; a < 3; ++a)
    if (std::abs(std::abs(up[a]) - 1.0) < 1e-9) axis = a;
  if (axis < 0) throw Error(ErrorCode::kInvalidInput, "world.gravity_m_s2: the imaged phantom needs gravity along x, y or z");
  const Container& c = world.container;
  // The surface plane along the axis: p . up = water_surface_m with up = +-e_axis.
  const double surface = world.container.water_surface_m * up[axis];
  Eigen::Vector3d fluid_lo = c.min_m, fluid_hi = c.max_m, air_lo = c.min_m, air_hi = c.max_m;
  if (up[axis] > 0) fluid_hi[axis] = surface, air_lo[axis] = surface;
  else fluid_lo[axis] = surface, air_hi[axis] = surface;

  Scene scene;
  scene.b0_T = b0_T;
  scene.field_grid_mm = field_grid_mm;
  const std::string where = "phantom materials";
  if (air_hi[axis] > air_lo[axis]) scene.bodies.push_back(box_body(air_lo, air_hi, find_material(materials.above_surface, where)));
  scene.bodies.push_back(box_body(fluid_lo, fluid_hi, find_material(materials.fluid, where)));
  for (const Obstacle& o : world.obstacles) scene.bodies.push_back(box_body(o.min_m, o.max_m, find_material(materials.walls, where)));
  for (std::size_t i = 0; i < world.capsules.size(); ++i) {
    const CapsuleBody& body = world.capsules[i];
    MagneticObject o;
    o.name = body.name.empty() ? "capsule " + std::to_string(i) : body.name;
    o.shape.kind = Shape::Kind::kSphere;
    o.shape.radius_m = std::cbrt(3.0 * body.magnetic_volume_m3 / (4.0 * kPi));
    o.shape.center_m = world.start_positions_m.at(i);
    o.material = find_material(materials.core, where);
    o.material.ms_A_per_m = body.saturation_A_per_m;
    o.magnetisation = MagneticObject::Magnetisation::kSaturated;
    scene.objects.push_back(o);
  }
  return scene;
}

}  // namespace mrnav::sim
