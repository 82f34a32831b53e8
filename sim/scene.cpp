#include "sim/scene.hpp"

#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace mrnav::sim {

MagneticObject read_magnetic_object(const json::Json& j, const std::string& where) {
  if (!j.is_object()) throw Error(ErrorCode::kInvalidInput, where + ": expected an object");
  json::ObjectReader r(j, where);
  MagneticObject o;
  o.shape = read_shape(r, where, "sphere, cube, cuboid, cylinder, disc, capsule");
  r.optional("name", o.name);
  if (o.shape.kind == Shape::Kind::kCapsule) {
    // A swimming capsule: non-magnetic shell (default acrylic) around a coaxial ferrofluid core.
    o.shell_material = find_material("acrylic", where);
    if (r.has("material")) o.shell_material = read_material(r.child("material"), where + ".material");
    Shape core;
    core.kind = Shape::Kind::kCylinder;
    core.center_m = o.shape.center_m;
    core.axis = o.shape.axis;
    double core_radius_mm = 0.75 * o.shape.radius_m * 1e3;
    double core_length_mm = std::max(0.0, o.shape.length_m - 2.0 * o.shape.radius_m) * 1e3;
    r.optional("core_radius_mm", core_radius_mm);
    r.optional("core_length_mm", core_length_mm);
    if (!(core_radius_mm > 0.0) || core_radius_mm * 1e-3 > o.shape.radius_m)
      throw Error(ErrorCode::kInvalidInput, where + ".core_radius_mm: must lie in (0, radius_mm]");
    if (!(core_length_mm > 0.0) || core_length_mm * 1e-3 > o.shape.length_m)
      throw Error(ErrorCode::kInvalidInput, where + ".core_length_mm: must lie in (0, length_mm]");
    core.radius_m = core_radius_mm * 1e-3;
    core.length_m = core_length_mm * 1e-3;
    o.core = core;
    o.material = find_material("ferrofluid", where);
    if (r.has("core_material")) o.material = read_material(r.child("core_material"), where + ".core_material");
  } else {
    o.material = read_material(r.child("material"), where + ".material");
  }
  std::string mode = o.material.is_ferromagnetic() ? "saturated" : "linear";
  r.optional("magnetisation", mode);
  if (mode == "saturated") {
    o.magnetisation = MagneticObject::Magnetisation::kSaturated;
    if (!o.material.is_ferromagnetic())
      throw Error(ErrorCode::kInvalidInput, where + ".magnetisation: \"saturated\" needs a material with mu0_ms_mT > 0");
  } else if (mode == "linear") {
    o.magnetisation = MagneticObject::Magnetisation::kLinear;
  } else {
    throw Error(ErrorCode::kInvalidInput, where + ".magnetisation: expected \"saturated\" or \"linear\", got \"" + mode + "\"");
  }
  r.finish();
  return o;
}


double MagneticObject::magnetisation_A_per_m(double b0_T) const {
  if (magnetisation == Magnetisation::kSaturated) return material.ms_A_per_m;
  return material.chi * b0_T / kMu0_T_m_per_A;
}

const Material& Scene::material_at(const Eigen::Vector3d& p) const {
  for (auto it = bodies.rbegin(); it != bodies.rend(); ++it)
    if (it->shape.contains(p)) return it->material;
  return find_material("air", "scene");
}

bool Scene::inside_object(const Eigen::Vector3d& p) const {
  for (const MagneticObject& o : objects)
    if (o.shape.contains(p)) return true;
  return false;
}

Eigen::Vector3d Scene::min_corner_m() const {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
  for (const Body& b : bodies) lo = lo.cwiseMin(b.shape.min_corner_m());
  return lo;
}
Eigen::Vector3d Scene::max_corner_m() const {
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);
  for (const Body& b : bodies) hi = hi.cwiseMax(b.shape.max_corner_m());
  return hi;
}

Scene without_objects(const Scene& scene) {
  Scene s = scene;
  s.objects.clear();
  return s;
}

Scene read_scene(const json::Json& j, const std::string& where) {
  if (!j.is_object()) throw Error(ErrorCode::kInvalidInput, where + ": a scene is a JSON object");
  json::ObjectReader r(j, where);
  Scene s;
  s.b0_T = r.required<double>("b0_T");
  if (!(s.b0_T > 0.0) || s.b0_T > 20.0)
    throw Error(ErrorCode::kInvalidInput, where + ".b0_T: must lie in (0, 20] T, got " + std::to_string(s.b0_T));
  r.optional("susceptibility_field", s.susceptibility_field);
  r.optional("linear_shim", s.linear_shim);
  r.optional("field_grid_mm", s.field_grid_mm);
  if (!(s.field_grid_mm >= 0.1 && s.field_grid_mm <= 10.0))
    throw Error(ErrorCode::kInvalidInput, where + ".field_grid_mm: must lie in [0.1, 10] mm");
  const json::Json& bodies = r.array("bodies", kMaxBodies);
  if (bodies.empty())
    throw Error(ErrorCode::kInvalidInput, where + ".bodies: expected a non-empty array of phantom bodies");
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const std::string w = where + ".bodies[" + std::to_string(i) + "]";
    if (!bodies[i].is_object()) throw Error(ErrorCode::kInvalidInput, w + ": expected an object");
    json::ObjectReader br(bodies[i], w);
    Body b;
    b.shape = read_shape(br, w, "box, cylinder, sphere, ellipsoid");
    b.material = read_material(br.child("material"), w + ".material");
    br.finish();
    s.bodies.push_back(b);
  }
  if (r.has("objects")) {
    const json::Json& objects = r.array("objects", kMaxObjects);
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const std::string w = where + ".objects[" + std::to_string(i) + "]";
      MagneticObject o = read_magnetic_object(objects[i], w);
      // Every extreme point of the object must lie in some body: a capsule in air is a mistake.
      const Eigen::Vector3d lo = o.shape.min_corner_m(), hi = o.shape.max_corner_m();
      for (int e = 0; e < 3; ++e)
        for (double v : {lo[e], hi[e]}) {
          Eigen::Vector3d p = o.shape.center_m;
          p[e] = v;
          bool in_body = false;
          for (const Body& b : s.bodies) in_body = in_body || b.shape.contains(p);
          if (!in_body)
            throw Error(ErrorCode::kInvalidInput, w + ": the object reaches outside the phantom bodies (at " +
                                                      std::to_string(p.x() * 1e3) + ", " + std::to_string(p.y() * 1e3) +
                                                      ", " + std::to_string(p.z() * 1e3) + " mm)");
        }
      if (o.name.empty()) o.name = "object" + std::to_string(i);
      s.objects.push_back(o);
    }
  }
  r.finish();
  return s;
}

Scene read_scene_file(const std::filesystem::path& path) {
  return read_scene(json::parse_file(path), path.filename().string());
}

json::Json scene_to_json(const Scene& s) {
  json::Json j{{"b0_T", s.b0_T},
               {"susceptibility_field", s.susceptibility_field},
               {"linear_shim", s.linear_shim},
               {"field_grid_mm", s.field_grid_mm}};
  j["bodies"] = json::Json::array();
  for (const Body& b : s.bodies) {
    json::Json jb = shape_to_json(b.shape);
    jb["material"] = material_to_json(b.material);
    j["bodies"].push_back(jb);
  }
  j["objects"] = json::Json::array();
  for (const MagneticObject& o : s.objects) {
    json::Json jo = shape_to_json(o.shape);
    jo["name"] = o.name;
    if (o.core) {
      jo["material"] = material_to_json(o.shell_material);
      jo["core_radius_mm"] = o.core->radius_m * 1e3;
      jo["core_length_mm"] = o.core->length_m * 1e3;
      jo["core_material"] = material_to_json(o.material);
    } else {
      jo["material"] = material_to_json(o.material);
    }
    jo["magnetisation"] = o.magnetisation == MagneticObject::Magnetisation::kSaturated ? "saturated" : "linear";
    j["objects"].push_back(jo);
  }
  return j;
}

std::vector<std::string> example_scene_names() {
  return {"agarose-spheres", "ferrofluid", "steel-in-tissue"};
}

json::Json example_scene(const std::string& name) {
  using json::Json;
  if (name == "agarose-spheres") {
    // Thesis 6.3.2: each steel sphere in its own agarose container, so that its artifact stays
    // inside the container (the thesis' 3 mm sphere fills a 20 cm field of view; spheres 28 mm
    // apart merged into one void that hid every cylinder). Three spheres of 0.5, 1.0 and 1.5 mm in
    // cylinders 80 mm apart, in a water bath.
    Json j = {{"b0_T", 3.0},
              {"bodies", Json::array({{{"shape", "box"}, {"size_mm", {240, 100, 60}}, {"material", "water"}}})},
              {"objects", Json::array()}};
    const double radii_mm[] = {0.25, 0.5, 0.75};
    for (int i = 0; i < 3; ++i) {
      const double x = -80.0 + 80.0 * i;
      j["bodies"].push_back({{"shape", "cylinder"}, {"radius_mm", 30}, {"length_mm", 50},
                             {"center_mm", {x, 0, 0}}, {"material", "agarose"}});
      j["objects"].push_back({{"shape", "sphere"}, {"radius_mm", radii_mm[i]}, {"center_mm", {x, 0, 0}},
                              {"material", "chrome_steel"}, {"name", "steel_d" + std::to_string(int(radii_mm[i] * 20)) }});
    }
    return j;
  }
  if (name == "ferrofluid") {
    // The thesis' swimming capsule: ferrofluid core (mu0 Ms = 30 mT) in an acrylic shell, in water.
    return {{"b0_T", 3.0},
            {"bodies", Json::array({{{"shape", "box"}, {"size_mm", {120, 120, 60}}, {"material", "water"}}})},
            {"objects", Json::array({{{"shape", "capsule"}, {"radius_mm", 3.0}, {"length_mm", 12.0},
                                      {"axis", {1, 0, 0}}, {"center_mm", {0, 0, 0}},
                                      {"core_radius_mm", 2.0}, {"core_length_mm", 5.0},
                                      {"name", "capsule"}}})}};
  }
  if (name == "steel-in-tissue") {
    return {{"b0_T", 3.0},
            {"bodies", Json::array({{{"shape", "box"}, {"size_mm", {120, 120, 60}}, {"material", "muscle"}}})},
            {"objects", Json::array({{{"shape", "sphere"}, {"radius_mm", 1.0}, {"center_mm", {10, -5, 0}},
                                      {"material", "chrome_steel"}, {"name", "steel_sphere"}}})}};
  }
  const std::string known = join(example_scene_names(), ", ");
  throw Error(ErrorCode::kInvalidInput, "--example " + name + ": unknown example (known: " + known + ")");
}

}  // namespace mrnav::sim
