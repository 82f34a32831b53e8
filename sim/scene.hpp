#pragma once
// A scene: the scanner's B0, phantom bodies (later bodies are nested inside
// and replace earlier ones where they overlap; air outside all of them) and
// the magnetic objects in them. Read from JSON (docs/simulator.md has every key).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/json.hpp"
#include "sim/material.hpp"
#include "sim/shape.hpp"

namespace mrnav::sim {

struct Body {
  Shape shape;
  Material material;
};

struct MagneticObject {
  enum class Magnetisation { kSaturated, kLinear };
  std::string name;
  Shape shape;         // the whole object: spins inside it carry no signal
  Material material;   // of the magnetic part
  Magnetisation magnetisation = Magnetisation::kSaturated;
  // Capsules: the magnetic core (coaxial cylinder) inside a non-magnetic shell (`shape`).
  std::optional<Shape> core;
  Material shell_material;

  const Shape& magnetic_shape() const { return core ? *core : shape; }
  // Moves the object rigidly (shell and core) so that its magnetic part is centred at `center_m`.
  void move_magnetic_centre_to(const Eigen::Vector3d& center_m) {
    const Eigen::Vector3d d = center_m - magnetic_shape().center_m;
    shape.center_m += d;
    if (core) core->center_m += d;
  }
  // Magnetisation along B0 [A/m]: Ms when saturated, chi B0 / mu0 when linear (weak chi).
  double magnetisation_A_per_m(double b0_T) const;
  double moment_A_m2(double b0_T) const { return magnetisation_A_per_m(b0_T) * magnetic_shape().volume_m3(); }
};

// What a scene may hold: every spin looks up its body, and the field stage
// sums every object. Far above any phantom of the thesis (1-6 bodies).
inline constexpr std::size_t kMaxBodies = 256;
inline constexpr std::size_t kMaxObjects = 64;

struct Scene {
  double b0_T = 3.0;
  std::vector<Body> bodies;
  std::vector<MagneticObject> objects;
  // Field of the bodies' susceptibility (tissue/air interfaces) by the FFT dipole kernel.
  bool susceptibility_field = true;
  bool linear_shim = true;  // remove the first-order part of that field over the phantom, as a scanner's shim does
  double field_grid_mm = 1.0;

  // The material at p: the last body containing p, else air. Objects are not considered.
  const Material& material_at(const Eigen::Vector3d& p_m) const;
  bool inside_object(const Eigen::Vector3d& p_m) const;
  Eigen::Vector3d min_corner_m() const;  // of all bodies
  Eigen::Vector3d max_corner_m() const;
};

// The scene with its bodies and none of its objects: the phantom's own field and tissue.
Scene without_objects(const Scene& scene);

Scene read_scene(const json::Json& j, const std::string& where);
// One entry of a scene's "objects" (shape, size, material or capsule core, magnetisation).
MagneticObject read_magnetic_object(const json::Json& j, const std::string& where);
Scene read_scene_file(const std::filesystem::path& path);
json::Json scene_to_json(const Scene& scene);

// Shipped example scenes (names in `example_scene_names()`), as JSON text users can copy.
std::vector<std::string> example_scene_names();
json::Json example_scene(const std::string& name);

}  // namespace mrnav::sim
