#include <gtest/gtest.h>

#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "sim/capsule_dynamics.hpp"
#include "sim/fluid_flow.hpp"
#include "sim/world.hpp"

namespace mrnav::sim {
namespace {

using Eigen::Vector3d;

json::Json parse(const std::string& text) { return json::parse_text(text, "test.json"); }

// The thesis-like setting: a 30 cm water box, one upright wall, a swimming capsule.
const char* kParcours = R"({
  "container": {"min_mm": [-150, -150, -150], "max_mm": [150, 150, 150], "water_surface_mm": 100},
  "obstacles": [{"min_mm": [-5, -150, -150], "max_mm": [5, 150, 50]}],
  "fluid": {"density_kg_m3": 998.2, "viscosity_Pa_s": 0.001},
  "flow": {"kind": "uniform", "velocity_mm_s": [1, 0, 0], "pulsatile_amplitude": 0.2, "pulsatile_frequency_Hz": 1.2},
  "capsules": [{"name": "swimmer", "radius_mm": 5, "mass_g": 0.4, "magnetic_volume_mm3": 50,
                "saturation_A_per_m": 30000, "floating": true, "friction": 0.2, "restitution": 0.4,
                "position_mm": [-100, 0, -100], "velocity_mm_s": [0, 0, 1]}]
})";

TEST(World, ReadsTheKeysInMillimetres) {
  const World w = read_world(parse(kParcours), "world");
  EXPECT_DOUBLE_EQ(w.container.min_m.x(), -0.15);
  EXPECT_DOUBLE_EQ(w.container.water_surface_m, 0.1);
  ASSERT_EQ(w.obstacles.size(), 1u);
  EXPECT_DOUBLE_EQ(w.obstacles[0].max_m.z(), 0.05);
  EXPECT_EQ(w.flow.kind, FlowField::Kind::kUniform);
  EXPECT_DOUBLE_EQ(w.flow.uniform_velocity_m_s.x(), 1e-3);
  ASSERT_EQ(w.capsules.size(), 1u);
  const CapsuleBody& b = w.capsules[0];
  EXPECT_EQ(b.name, "swimmer");
  EXPECT_DOUBLE_EQ(b.radius_m, 5e-3);
  EXPECT_DOUBLE_EQ(b.mass_kg, 4e-4);
  EXPECT_DOUBLE_EQ(b.magnetic_volume_m3, 5e-8);
  EXPECT_TRUE(b.floating);
  EXPECT_DOUBLE_EQ(b.friction, 0.2);
  EXPECT_DOUBLE_EQ(w.start_positions_m[0].x(), -0.1);
  ASSERT_EQ(w.start_velocities_m_s.size(), 1u);
  EXPECT_DOUBLE_EQ(w.start_velocities_m_s[0].z(), 1e-3);
  // Default gravity: +y (supine, posterior down); up is -y.
  EXPECT_EQ(w.up(), Vector3d(0.0, -1.0, 0.0));
  // The floating capsule starts at the surface height (y = -100 mm).
  const CapsuleDynamics dyn(w);
  EXPECT_DOUBLE_EQ(dyn.positions_m()[0].y(), -0.1);
}

// Equal up to the rounding of the mm <-> m conversions (1e-12 relative).
void expect_same_json(const json::Json& a, const json::Json& b, const std::string& at) {
  ASSERT_EQ(a.type(), b.type()) << at;
  if (a.is_number()) {
    EXPECT_NEAR(a.get<double>(), b.get<double>(), 1e-12 * std::abs(a.get<double>())) << at;
  } else if (a.is_object()) {
    ASSERT_EQ(a.size(), b.size()) << at;
    for (const auto& [key, value] : a.items()) {
      ASSERT_TRUE(b.contains(key)) << at << "." << key;
      expect_same_json(value, b[key], at + "." + key);
    }
  } else if (a.is_array()) {
    ASSERT_EQ(a.size(), b.size()) << at;
    for (std::size_t i = 0; i < a.size(); ++i) expect_same_json(a[i], b[i], at + "[" + std::to_string(i) + "]");
  } else {
    EXPECT_EQ(a, b) << at;
  }
}

TEST(World, RoundTripsThroughJson) {
  const World a = read_world(parse(kParcours), "world");
  const World b = read_world(world_to_json(a), "echo");
  expect_same_json(world_to_json(a), world_to_json(b), "world");
  EXPECT_EQ(b.capsules[0].name, "swimmer");
  EXPECT_DOUBLE_EQ(b.flow.pulsatile_frequency_Hz, 1.2);
}

TEST(World, DefaultsFillTheContainerAndStartAtRest) {
  const World w = read_world(parse(R"({"container": {"min_mm": [0, 0, 0], "max_mm": [100, 50, 100]},
    "capsules": [{"radius_mm": 1, "mass_g": 0.01, "magnetic_volume_mm3": 1, "saturation_A_per_m": 1e6,
                  "position_mm": [50, 40, 50]}]})"),
                             "world");
  EXPECT_DOUBLE_EQ(w.container.water_surface_m, 0.0);  // up is -y: the top y = 0 has height 0
  EXPECT_TRUE(w.start_velocities_m_s.empty());
  EXPECT_EQ(w.flow.kind, FlowField::Kind::kNone);
  EXPECT_DOUBLE_EQ(w.fluid.density_kg_m3, 998.2);
  EXPECT_EQ(w.capsules[0].name, "capsule0");
}

void expect_invalid(const std::string& text, const std::string& fragment) {
  try {
    read_world(parse(text), "world");
    FAIL() << "accepted: " << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

std::string with_capsule(const std::string& capsule_keys, const std::string& extra = "") {
  return R"({"container": {"min_mm": [-150, -150, -150], "max_mm": [150, 150, 150]}, )" + extra +
         R"("capsules": [{"mass_g": 0.4, "magnetic_volume_mm3": 50, "saturation_A_per_m": 3e4, )" +
         capsule_keys + "}]}";
}

TEST(World, RefusesBadJsonNamingTheField) {
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0], "colour": "red")"), "world.capsules[0]: unknown key(s) \"colour\"");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0])", R"("walls": [], )"), "unknown key(s) \"walls\"");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0])"), "capsules[0].position_mm: expected three");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 200])"), "capsules[0].position_mm");
  expect_invalid(with_capsule(R"("radius_mm": -1, "position_mm": [0, 0, 0])"), "capsules[0].radius_mm: must be > 0");
  expect_invalid(with_capsule(R"("position_mm": [0, 0, 0])"), "capsules[0]: missing key \"radius_mm\"");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0], "restitution": 2)"), "capsules[0].restitution");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0])", R"("obstacles": [{"min_mm": [-10, -10, -10], "max_mm": [10, 10, 10]}], )"),
                 "overlaps obstacles[0]");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0])", R"("flow": {"kind": "vortex"}, )"), "world.flow.kind");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0])",
                              R"("flow": {"kind": "poiseuille", "axis_point_mm": [0,0,0], "axis": [0,0,0], "radius_mm": 5, "max_velocity_mm_s": 1}, )"),
                 "world.flow.axis");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0])", R"("fluid": {"density_kg_m3": 0}, )"), "fluid.density_kg_m3");
  expect_invalid(with_capsule(R"("radius_mm": 5, "position_mm": [0, 0, 0], "mass_g": 4, "floating": true)"), "capsules[0].floating");
  expect_invalid(R"({"container": {"min_mm": [-150, -150, -150], "max_mm": [150, 150, 150], "water_surface_mm": 400},
                    "capsules": []})",
                 "water_surface_mm");
  expect_invalid(R"({"container": {"min_mm": [-150, -150, -150], "max_mm": [150, 150, 150]}, "capsules": []})",
                 "world.capsules: expected at least one");
}

TEST(FlowField, PoiseuilleProfileAndPulsation) {
  const FlowField f = FlowField::poiseuille({0.0, 0.01, 0.0}, {2.0, 0.0, 0.0}, 4e-3, 0.02);
  EXPECT_EQ(f.axis, Vector3d::UnitX());
  EXPECT_TRUE(f.velocity_m_s({0.3, 0.01, 0.0}, 0.0).isApprox(Vector3d(0.02, 0.0, 0.0)));
  EXPECT_NEAR(f.velocity_m_s({-1.0, 0.01, 2e-3}, 0.0).x(), 0.02 * 0.75, 1e-15);  // r = R/2
  EXPECT_EQ(f.velocity_m_s({0.0, 0.01, 4e-3}, 0.0), Vector3d::Zero());           // the wall
  EXPECT_EQ(f.velocity_m_s({0.0, 0.02, 0.0}, 0.0), Vector3d::Zero());            // outside
  const FlowField p = f.pulsating(0.5, 2.0);
  EXPECT_NEAR(p.pulsatile_factor(0.125), 1.5, 1e-15);  // a quarter period: the peak
  EXPECT_NEAR(p.pulsatile_factor(0.375), 0.5, 1e-15);
  EXPECT_NEAR(p.velocity_m_s({0.0, 0.01, 0.0}, 0.125).x(), 0.03, 1e-15);
  const FlowField u = FlowField::uniform({0.0, 0.0, 1e-3}).pulsating(1.0, 1.0);
  EXPECT_NEAR(u.velocity_m_s(Vector3d::Zero(), 0.75).z(), 0.0, 1e-18);
  EXPECT_EQ(FlowField::none().velocity_m_s(Vector3d::Ones(), 1.0), Vector3d::Zero());
}

TEST(FlowField, JsonRoundTripAndRefusals) {
  const FlowField f = read_flow(parse(R"({"kind": "poiseuille", "axis_point_mm": [0, 10, 0], "axis": [0, 0, 3],
    "radius_mm": 4, "max_velocity_mm_s": 20, "pulsatile_amplitude": 0.3, "pulsatile_frequency_Hz": 1})"),
                                "flow");
  EXPECT_DOUBLE_EQ(f.radius_m, 4e-3);
  EXPECT_EQ(f.axis, Vector3d::UnitZ());
  EXPECT_EQ(flow_to_json(read_flow(flow_to_json(f), "echo")), flow_to_json(f));
  EXPECT_THROW(read_flow(parse(R"({"kind": "uniform", "velocity_mm_s": [1, 0, 0], "pulsatile_amplitude": 0.5})"), "flow"),
               Error);  // an amplitude needs a frequency
  EXPECT_THROW(read_flow(parse(R"({"kind": "uniform", "velocity_mm_s": [1, 0, 0], "speed": 1})"), "flow"), Error);
}

}  // namespace
}  // namespace mrnav::sim
