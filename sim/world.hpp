#pragma once
// The world the capsules move in: a fluid-filled
// box container with solid box obstacles, the fluid, an optional background
// flow, gravity, and the capsules with their start states. Plain data in SI
// (metres, kg, s); read from and written to JSON in mm at the boundary
// (docs/navigation.md, "World"). CapsuleDynamics (sim/capsule_dynamics.hpp)
// moves the capsules through it.

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "core/json.hpp"
#include "sim/fluid_flow.hpp"

namespace mrnav::sim {

// A rigid sphere for the hydrodynamics and the contacts.
struct CapsuleBody {
  std::string name;
  double radius_m = 0.0;            // outer radius
  double mass_kg = 0.0;             // whole capsule (shell + core)
  double magnetic_volume_m3 = 0.0;  // V_m of the saturated core
  double saturation_A_per_m = 0.0;  // Ms (saturated along B0 = +z): F = V_m Ms grad(Bz) = V_m Ms G
  bool floating = false;            // constrained to the water surface (2D motion in that plane)
  double friction = 0.3;            // Coulomb coefficient (static = kinetic) against walls, floor, obstacles
  double restitution = 0.5;         // normal restitution at impacts, in [0, 1]

  double volume_m3() const;         // 4/3 pi r^3
  double density_kg_m3() const { return mass_kg / volume_m3(); }
};

struct Fluid {
  double density_kg_m3 = 998.2;     // water at 20 C
  double viscosity_Pa_s = 1.0e-3;   // dynamic viscosity of water at 20 C
};

// What a scenario's world may hold: the loop images and steps every capsule
// each cycle, and checks every obstacle at every step.
inline constexpr std::size_t kMaxCapsules = 16;
inline constexpr std::size_t kMaxObstacles = 256;

// A solid axis-aligned box (a wall inside the container).
struct Obstacle {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();

  Eigen::Vector3d nearest_point_m(const Eigen::Vector3d& p_m) const { return p_m.cwiseMax(min_m).cwiseMin(max_m); }
};

// The fluid-filled interior of an axis-aligned box. "Up" is -gravity;
// water_surface_m is the height of the surface along the up axis, i.e. the value
// of p . up on the surface (with the default gravity +y, up is -y, so a surface
// at y = -0.1 m has water_surface_m = 0.1).
struct Container {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  double water_surface_m = 0.0;
};

struct World {
  Container container;
  std::vector<Obstacle> obstacles;
  Fluid fluid;
  FlowField flow;
  Eigen::Vector3d gravity_m_s2{0.0, 9.81, 0.0};  // LPS, supine table: +y (posterior) is down
  std::vector<CapsuleBody> capsules;
  std::vector<Eigen::Vector3d> start_positions_m;
  std::vector<Eigen::Vector3d> start_velocities_m_s;  // empty: all at rest
  // Below this normal speed an approach to a surface becomes a resting or
  // sliding contact instead of an impact (no bounce, not counted as a collision).
  double resting_speed_m_s = 1.0e-3;

  // Unit vector opposite to gravity (-y when gravity is zero).
  Eigen::Vector3d up() const;
  // The container's extent along `up` (its lowest and highest p . up).
  double floor_height_m() const;
  double top_height_m() const;
};

// Throws mrnav::Error(kInvalidInput) naming the field when the world cannot be
// simulated: container or obstacle with min >= max, a water surface outside the
// container, non-positive fluid density/viscosity, non-positive radius, mass,
// magnetic volume or saturation, a magnetic volume larger than the capsule,
// friction < 0, restitution outside [0, 1], a floating capsule denser than the
// fluid, a start position (sphere included) outside the container, above the
// surface or overlapping an obstacle, a bad flow. `where` prefixes the messages.
void validate_world(const World& world, const std::string& where = "world");

// Refuses (kInvalidInput) a sinking, non-floating capsule whose largest
// magnetic force V_m Ms G_max is not above the static friction mu (m - rho_f V) g
// of its weight on the floor: it could never be moved.
void check_capsule_can_move(const World& world, double max_gradient_T_per_m, const std::string& where = "world");

// Strict JSON (unknown keys are errors; mm, mm/s, g, mm^3 at the boundary).
World read_world(const json::Json& j, const std::string& where);
json::Json world_to_json(const World& world);

}  // namespace mrnav::sim
