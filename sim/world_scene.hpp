#pragma once
// The MR phantom of a navigation world, so the simulated scanner images the
// same geometry the capsules move in: the container's fluid below the water
// surface, air above it, the obstacles as solid walls, and each capsule's
// saturated core as a sphere of its magnetic volume (the shell carries no
// signal either, but its void is small next to the core's artifact: not
// modelled). Gravity must lie along a scanner axis (boxes are axis-aligned).

#include <string>

#include "sim/scene.hpp"
#include "sim/world.hpp"

namespace mrnav::sim {

struct PhantomMaterials {
  std::string fluid = "water";
  std::string walls = "acrylic";
  std::string above_surface = "air";
  std::string core = "ferrofluid";  // its relaxation and susceptibility; Ms is the capsule's
};

// Throws mrnav::Error(kInvalidInput) for gravity off the axes or unknown materials.
Scene world_scene(const World& world, double b0_T, double field_grid_mm, const PhantomMaterials& materials = {});

}  // namespace mrnav::sim
