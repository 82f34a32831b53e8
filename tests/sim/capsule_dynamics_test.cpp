// Capsule dynamics against closed forms (PHYSICS.md, "Capsule dynamics").
// Each tolerance says why it is what it is; CVODE runs at 1e-9 relative, so
// where the closed form is exact for the model the tolerance is ~1e-6.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "sim/capsule_dynamics.hpp"

namespace mrnav::sim {
namespace {

using Eigen::Vector3d;

double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

// A capsule of radius r and density rho_c, fully magnetic with Ms, in a 10 m box
// (far from every wall unless the test puts it near one).
World open_world(double r, double rho_c, double ms, const Fluid& fluid, const Vector3d& start) {
  World w;
  w.container.min_m = Vector3d::Constant(-5.0);
  w.container.max_m = Vector3d::Constant(5.0);
  w.container.water_surface_m = 5.0;  // up is -y: the top is y = -5
  w.fluid = fluid;
  CapsuleBody b;
  b.name = "test";
  b.radius_m = r;
  b.mass_kg = rho_c * sphere_volume(r);
  b.magnetic_volume_m3 = sphere_volume(r);
  b.saturation_A_per_m = ms;
  w.capsules = {b};
  w.start_positions_m = {start};
  return w;
}

// A fluid whose drag is negligible (1e-6 kg/m^3, 1e-9 Pa s): for the contact tests.
const Fluid kThinFluid{1e-6, 1e-9};

mri::GradientWaveform constant_gradient(const Vector3d& g_T_per_m, double duration_s) {
  return {{0.0, duration_s}, {g_T_per_m, g_T_per_m}};
}

// Schiller-Naumann drag magnitude at speed u (the model's law, written once more here).
double drag_N(double u, double r, const Fluid& f) {
  const double re = f.density_kg_m3 * u * 2.0 * r / f.viscosity_Pa_s;
  const double cd = re < 1000.0 ? 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44;
  return 0.5 * f.density_kg_m3 * cd * kPi * r * r * u * u;
}

// The speed where the drag balances `force_N` (drag is increasing in u: bisection).
double terminal_speed(double force_N, double r, const Fluid& f) {
  double lo = 0.0, hi = 100.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (drag_N(mid, r, f) < force_N ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(CapsuleDynamics, StokesTerminalVelocityAndTransient) {
  // A 0.5 mm neutrally buoyant sphere in a viscous oil (1 Pa s): Re ~ 1e-4,
  // where Schiller-Naumann differs from Stokes by 0.15 Re^0.687 ~ 3e-4.
  const Fluid oil{960.0, 1.0};
  const double r = 0.5e-3, ms = 1e5, g = 0.02;
  World w = open_world(r, oil.density_kg_m3, ms, oil, Vector3d::Zero());
  w.gravity_m_s2 = {0.0, 9.81, 0.0};  // neutral: no net weight
  CapsuleDynamics dyn(w);
  const double force = sphere_volume(r) * ms * g;
  EXPECT_DOUBLE_EQ(CapsuleDynamics::magnetic_force_N(w.capsules[0], g), force);
  const double v_stokes = force / (6.0 * kPi * oil.viscosity_Pa_s * r);
  const double m_eff = 1.5 * oil.density_kg_m3 * sphere_volume(r);
  const double tau = m_eff / (6.0 * kPi * oil.viscosity_Pa_s * r);
  // Transient: v = v_t (1 - exp(-t/tau)); within 1e-3 of v_t (the Re correction above, plus margin).
  for (double t : {0.5 * tau, tau, 2.0 * tau}) {
    dyn.advance(constant_gradient({g, 0.0, 0.0}, t - dyn.time_s()));
    EXPECT_NEAR(dyn.velocities_m_s()[0].x(), v_stokes * (1.0 - std::exp(-t / tau)), 1e-3 * v_stokes) << t;
  }
  dyn.advance(constant_gradient({g, 0.0, 0.0}, 50.0 * tau));
  const Vector3d v = dyn.velocities_m_s()[0];
  EXPECT_NEAR(v.x(), v_stokes, 1e-3 * v_stokes);
  // Against the model's own law solved by bisection: only the integrator's error (1e-9 relative) remains.
  EXPECT_NEAR(v.x(), terminal_speed(force, r, oil), 1e-6 * v_stokes);
  EXPECT_LT(v_stokes - v.x(), 1e-3 * v_stokes);
  EXPECT_GT(v_stokes - v.x(), 0.0);  // the Re correction is there, and it slows
  EXPECT_NEAR(v.y(), 0.0, 1e-12);
  EXPECT_NEAR(v.z(), 0.0, 1e-12);
}

TEST(CapsuleDynamics, QuadraticDragTerminalVelocity) {
  // A 5 mm neutrally buoyant sphere in water at 40 mT/m: v_t = sqrt(2F/(rho Cd A)) ~ 0.35 m/s,
  // Re ~ 3500 (the Cd = 0.44 regime). After 2 s (15 time constants of the tanh approach)
  // the closed form holds to the integrator's tolerance: 1e-6 relative.
  const Fluid water;
  const double r = 5e-3, ms = 1e5, g = 0.04;
  CapsuleDynamics dyn(open_world(r, water.density_kg_m3, ms, water, {-4.0, 0.0, 0.0}));
  dyn.advance(constant_gradient({g, 0.0, 0.0}, 2.0));
  const double force = sphere_volume(r) * ms * g;
  const double v_t = std::sqrt(2.0 * force / (water.density_kg_m3 * 0.44 * kPi * r * r));
  ASSERT_GT(water.density_kg_m3 * v_t * 2.0 * r / water.viscosity_Pa_s, 1000.0);
  EXPECT_NEAR(dyn.velocities_m_s()[0].x(), v_t, 1e-6 * v_t);
}

TEST(CapsuleDynamics, FreeFallWithBuoyancyAndAddedMass) {
  // A 1 mm steel sphere released in water: a0 = (m - rho V) g / (m + rho V / 2).
  // After 1 ms (v ~ 8 mm/s) the drag is 1e-3 of the net weight and has acted for
  // half of the time on average: velocity within 1e-3 relative.
  const Fluid water;
  const double r = 1e-3, rho_c = 7800.0;
  World w = open_world(r, rho_c, 1e5, water, Vector3d::Zero());
  CapsuleDynamics dyn(w);
  const double a0 = (rho_c - water.density_kg_m3) / (rho_c + 0.5 * water.density_kg_m3) * 9.81;
  dyn.advance_zero(1e-3);
  EXPECT_NEAR(dyn.velocities_m_s()[0].y(), a0 * 1e-3, 1e-3 * a0 * 1e-3);
  EXPECT_NEAR(dyn.positions_m()[0].y(), 0.5 * a0 * 1e-6, 1e-3 * 0.5 * a0 * 1e-6);
  EXPECT_NEAR(dyn.positions_m()[0].x(), 0.0, 1e-15);
}

TEST(CapsuleDynamics, SettlingVelocityInTheSchillerNaumannRange) {
  // A 0.5 mm glass bead (2500 kg/m^3) sinking in water: Re ~ 100, the middle of the
  // correlation. Against the force balance solved by bisection: 1e-6 relative.
  const Fluid water;
  const double r = 0.5e-3, rho_c = 2500.0;
  CapsuleDynamics dyn(open_world(r, rho_c, 1e5, water, {0.0, -4.0, 0.0}));
  dyn.advance_zero(3.0);
  const double weight = (rho_c - water.density_kg_m3) * sphere_volume(r) * 9.81;
  const double v_t = terminal_speed(weight, r, water);
  const double re = water.density_kg_m3 * v_t * 2.0 * r / water.viscosity_Pa_s;
  EXPECT_GT(re, 20.0);
  EXPECT_LT(re, 500.0);
  EXPECT_NEAR(dyn.velocities_m_s()[0].y(), v_t, 1e-6 * v_t);
}

// A sphere of 5 mm in the drag-free fluid, no gravity, moving along +x toward the wall at x = 0.5 m.
World wall_world(double restitution, double friction, const Vector3d& v0) {
  World w = open_world(5e-3, 1000.0, 1e5, kThinFluid, {0.3, 0.0, 0.0});
  w.container.min_m = Vector3d::Constant(-0.5);
  w.container.max_m = Vector3d::Constant(0.5);
  w.container.water_surface_m = 0.5;
  w.gravity_m_s2 = Vector3d::Zero();
  w.capsules[0].restitution = restitution;
  w.capsules[0].friction = friction;
  w.start_velocities_m_s = {v0};
  return w;
}

TEST(CapsuleDynamics, ElasticBounceKeepsTheSpeedAtThePredictedTime) {
  // Drag here decelerates by < 1e-7 m/s^2: over 3 s, < 1e-6 relative in speed and
  // < 1e-6 s on the impact time; the root is found to CVODE's root tolerance (~1e-12 s).
  CapsuleDynamics dyn(wall_world(1.0, 0.0, {0.1, 0.0, 0.0}));
  dyn.advance_zero(3.0);
  const auto events = dyn.take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].what, "wall x+");
  EXPECT_TRUE(events[0].impact);
  EXPECT_NEAR(events[0].time_s, (0.5 - 5e-3 - 0.3) / 0.1, 1e-6);
  EXPECT_NEAR(events[0].normal_speed_m_s, 0.1, 1e-7);
  EXPECT_NEAR(dyn.velocities_m_s()[0].x(), -0.1, 1e-7);
  EXPECT_NEAR(dyn.positions_m()[0].x(), 0.495 - 0.1 * (3.0 - 1.95), 1e-6);
  EXPECT_EQ(dyn.collisions(), 1u);
  EXPECT_TRUE(dyn.take_events().empty());
  // The trajectory of the last advance reaches the wall at the impact time.
  EXPECT_NEAR(dyn.positions_at(1.95)[0].x(), 0.495, 1e-6);
}

TEST(CapsuleDynamics, RestitutionHalvesTheNormalSpeedAndFrictionSlowsTheTangent) {
  // Normal 0.1 m/s, tangential 0.1 m/s, e = 0.5, mu = 0.2: the Coulomb impulse
  // takes mu (1 + e) 0.1 = 0.03 m/s off the tangent. Exact up to the drag (1e-7).
  CapsuleDynamics dyn(wall_world(0.5, 0.2, {0.1, 0.1, 0.0}));
  dyn.advance_zero(2.5);
  EXPECT_NEAR(dyn.velocities_m_s()[0].x(), -0.05, 1e-7);
  EXPECT_NEAR(dyn.velocities_m_s()[0].y(), 0.07, 1e-7);
  // A large friction coefficient stops the tangent but never reverses it.
  CapsuleDynamics sticky(wall_world(0.5, 5.0, {0.1, 0.01, 0.0}));
  sticky.advance_zero(2.5);
  EXPECT_NEAR(sticky.velocities_m_s()[0].x(), -0.05, 1e-7);
  EXPECT_EQ(sticky.velocities_m_s()[0].y(), 0.0);
}

TEST(CapsuleDynamics, BouncesOffAnObstacle) {
  World w = wall_world(1.0, 0.0, {0.1, 0.0, 0.0});
  w.obstacles = {{{0.4, -0.1, -0.1}, {0.45, 0.1, 0.1}}};
  CapsuleDynamics dyn(w);
  dyn.advance_zero(3.0);
  const auto events = dyn.take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].what, "obstacle 0");
  EXPECT_NEAR(events[0].time_s, (0.4 - 5e-3 - 0.3) / 0.1, 1e-6);
  EXPECT_NEAR(dyn.velocities_m_s()[0].x(), -0.1, 1e-7);
}

// A steel sphere resting on the floor (y = +0.5 m, gravity +y) in the drag-free fluid.
World floor_world(const Vector3d& v0, double friction) {
  World w = open_world(5e-3, 7800.0, 1e5, kThinFluid, {0.0, 0.5 - 5e-3, 0.0});
  w.container.min_m = Vector3d::Constant(-0.5);
  w.container.max_m = Vector3d::Constant(0.5);
  w.container.water_surface_m = 0.5;
  w.capsules[0].friction = friction;
  w.start_velocities_m_s = {v0};
  return w;
}

TEST(CapsuleDynamics, FrictionStopsASlideInThePredictedDistance) {
  // Kinetic friction mu N with the buoyant weight N = (m - rho_f V) g as the load and
  // the added mass in the inertia: d = v0^2 m_eff / (2 mu N) (= v0^2 / (2 mu g') for
  // a negligible added mass). The drag-free fluid leaves the integrator's error: 1e-6 relative.
  const double v0 = 0.05, mu = 0.3;
  const World w = floor_world({v0, 0.0, 0.0}, mu);
  CapsuleDynamics dyn(w);
  ASSERT_EQ(dyn.contacts(0), std::vector<std::string>{"floor"});
  const CapsuleBody& b = w.capsules[0];
  const double fluid_mass = kThinFluid.density_kg_m3 * b.volume_m3();
  const double m_eff = b.mass_kg + 0.5 * fluid_mass;
  const double load = (b.mass_kg - fluid_mass) * 9.81;
  const double distance = v0 * v0 * m_eff / (2.0 * mu * load);
  const double stop_time = v0 * m_eff / (mu * load);
  dyn.advance_zero(0.5 * stop_time);
  EXPECT_NEAR(dyn.velocities_m_s()[0].x(), 0.5 * v0, 1e-6 * v0);
  dyn.advance_zero(2.0 * stop_time);
  EXPECT_NEAR(dyn.positions_m()[0].x(), distance, 1e-6 * distance);
  EXPECT_EQ(dyn.velocities_m_s()[0].norm(), 0.0);  // stuck, not creeping back
  EXPECT_DOUBLE_EQ(dyn.positions_m()[0].y(), 0.5 - 5e-3);
  EXPECT_EQ(dyn.collisions(), 0u);
}

TEST(CapsuleDynamics, StaticFrictionHoldsBelowMuTimesTheLoadAndSlidesAbove) {
  const World w = floor_world(Vector3d::Zero(), 0.3);
  const CapsuleBody& b = w.capsules[0];
  const double fluid_mass = kThinFluid.density_kg_m3 * b.volume_m3();
  const double load = (b.mass_kg - fluid_mass) * 9.81;
  const double g_hold = 0.3 * load / (b.magnetic_volume_m3 * b.saturation_A_per_m);
  {
    CapsuleDynamics dyn(w);
    dyn.advance(constant_gradient({0.9 * g_hold, 0.0, 0.0}, 1.0));
    EXPECT_EQ(dyn.positions_m()[0].x(), 0.0);
  }
  {
    // At twice the holding gradient: x = (F - mu N) t^2 / (2 m_eff), 1e-6 relative.
    CapsuleDynamics dyn(w);
    dyn.advance(constant_gradient({2.0 * g_hold, 0.0, 0.0}, 0.2));
    const double a = 0.3 * load / (b.mass_kg + 0.5 * fluid_mass);
    EXPECT_NEAR(dyn.positions_m()[0].x(), 0.5 * a * 0.04, 1e-6 * 0.5 * a * 0.04);
    EXPECT_DOUBLE_EQ(dyn.positions_m()[0].y(), 0.5 - 5e-3);
  }
  {
    // Pulled up harder than its weight, it leaves the floor.
    CapsuleDynamics dyn(w);
    dyn.advance(constant_gradient({0.0, -2.0 * load / (b.magnetic_volume_m3 * b.saturation_A_per_m), 0.0}, 0.1));
    EXPECT_LT(dyn.positions_m()[0].y(), 0.5 - 5e-3 - 1e-3);
    EXPECT_TRUE(dyn.contacts(0).empty());
  }
}

TEST(CapsuleDynamics, SinkingCapsuleLandsOnTheFloorAndRests) {
  // Water, restitution 0.5: it bounces until the approach is slower than the
  // resting speed, then rests on the floor exactly (the contact is a constraint).
  World w = floor_world(Vector3d::Zero(), 0.3);
  w.fluid = Fluid{};
  w.start_positions_m = {{0.0, 0.45, 0.0}};
  CapsuleDynamics dyn(w);
  dyn.advance_zero(2.0);
  EXPECT_DOUBLE_EQ(dyn.positions_m()[0].y(), 0.5 - 5e-3);
  EXPECT_EQ(dyn.velocities_m_s()[0].norm(), 0.0);
  EXPECT_EQ(dyn.contacts(0), std::vector<std::string>{"floor"});
  EXPECT_GE(dyn.collisions(), 1u);
  const auto events = dyn.take_events();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().what, "floor");
  // It stayed after an approach slower than the resting speed, or a rebound that would have been.
  const ContactEvent& last = events.back();
  EXPECT_LE(last.impact ? w.capsules[0].restitution * last.normal_speed_m_s : last.normal_speed_m_s,
            w.resting_speed_m_s);
}

TEST(CapsuleDynamics, FloatingCapsuleStaysOnTheSurface) {
  // A floating capsule (500 kg/m^3) pushed with a vertical gradient component too:
  // only the in-plane part moves it; its height stays the surface's exactly.
  const Fluid water;
  World w = open_world(3e-3, 500.0, 1e5, water, {0.0, 0.0, 0.0});
  w.container.min_m = Vector3d::Constant(-0.15);
  w.container.max_m = Vector3d::Constant(0.15);
  w.container.water_surface_m = 0.1;  // y = -0.1
  w.capsules[0].floating = true;
  CapsuleDynamics dyn(w);
  EXPECT_DOUBLE_EQ(dyn.positions_m()[0].y(), -0.1);
  dyn.advance(constant_gradient({0.02, 0.02, 0.0}, 5.0));
  const Vector3d p = dyn.positions_m()[0];
  EXPECT_DOUBLE_EQ(p.y(), -0.1);
  EXPECT_EQ(dyn.velocities_m_s()[0].y(), 0.0);
  EXPECT_GT(p.x(), 0.01);
  EXPECT_NEAR(p.z(), 0.0, 1e-12);
  for (const auto& [t, ps] : dyn.last_trajectory()) EXPECT_DOUBLE_EQ(ps[0].y(), -0.1) << t;
}

TEST(CapsuleDynamics, FloatingCapsuleStopsAtAWallWithoutAFloor) {
  // Pushed into the wall x+ slowly, it ends resting against it (no floor contact is ever made).
  const Fluid water;
  World w = open_world(3e-3, 500.0, 1e5, water, {0.13, 0.0, 0.0});
  w.container.min_m = Vector3d::Constant(-0.15);
  w.container.max_m = Vector3d::Constant(0.15);
  w.container.water_surface_m = 0.1;
  w.capsules[0].floating = true;
  w.resting_speed_m_s = 0.5;  // every approach is slow: a resting contact
  CapsuleDynamics dyn(w);
  dyn.advance(constant_gradient({0.02, 0.0, 0.0}, 10.0));
  EXPECT_NEAR(dyn.positions_m()[0].x(), 0.15 - 3e-3, 1e-12);
  EXPECT_EQ(dyn.contacts(0), std::vector<std::string>{"wall x+"});
  for (const ContactEvent& e : dyn.take_events()) EXPECT_NE(e.what, "floor");
}

TEST(CapsuleDynamics, PoiseuilleFlowCarriesANeutralSphereAtTheLocalVelocity) {
  // A 0.5 mm neutral sphere in water (tau = m_eff / (6 pi mu r) ~ 0.08 s) at half the
  // tube radius: after 2 s (25 tau) it moves at vmax (1 - 1/4) to 1e-6 relative, with no drift across.
  const Fluid water;
  World w = open_world(0.5e-3, water.density_kg_m3, 1e5, water, {5e-3, 0.0, 0.0});
  w.flow = FlowField::poiseuille(Vector3d::Zero(), Vector3d::UnitZ(), 10e-3, 5e-3);
  CapsuleDynamics dyn(w);
  dyn.advance_zero(2.0);
  const Vector3d v = dyn.velocities_m_s()[0];
  EXPECT_NEAR(v.z(), 5e-3 * 0.75, 1e-6 * 5e-3);
  EXPECT_NEAR(v.x(), 0.0, 1e-15);
  EXPECT_NEAR(dyn.positions_m()[0].x(), 5e-3, 1e-15);
}

TEST(CapsuleDynamics, PulsatileFlowIsFollowedWithTheFirstOrderLag) {
  // Stokes regime (a 4 mm neutral sphere in a 0.1 Pa s fluid, Re ~ 2e-3): the velocity
  // obeys tau dv/dt = u(t) - v, whose steady state for u = U (1 + a sin wt) is
  // U + U a sin(wt - atan(w tau)) / sqrt(1 + (w tau)^2). The Re correction changes the
  // drag by 0.2%: 1% of the oscillation amplitude.
  const Fluid fluid{998.0, 0.1};
  const double r = 4e-3, U = 1e-4, a = 0.5, f = 2.0;
  World w = open_world(r, fluid.density_kg_m3, 1e5, fluid, Vector3d::Zero());
  w.flow = FlowField::uniform({U, 0.0, 0.0}).pulsating(a, f);
  CapsuleDynamics dyn(w);
  const double tau = 1.5 * fluid.density_kg_m3 * sphere_volume(r) / (6.0 * kPi * fluid.viscosity_Pa_s * r);
  const double wt = 2.0 * kPi * f * tau;
  dyn.advance_zero(2.5);  // 47 tau: the start transient is gone
  for (int k = 0; k < 10; ++k) {
    dyn.advance_zero(0.05);
    const double t = dyn.time_s();
    const double expected = U + U * a * std::sin(2.0 * kPi * f * t - std::atan(wt)) / std::sqrt(1.0 + wt * wt);
    EXPECT_NEAR(dyn.velocities_m_s()[0].x(), expected, 0.01 * U * a) << t;
  }
}

TEST(CapsuleDynamics, WaveformBreakpointsAreFollowed) {
  // A trapezoid lobe on a neutral sphere in the drag-free fluid: the velocity gain is
  // the impulse V_m Ms integral(G dt) / m_eff; exact to the integrator (1e-6 relative).
  World w = wall_world(1.0, 0.0, Vector3d::Zero());
  CapsuleDynamics dyn(w);
  const double g = 0.02, ramp = 1e-3, flat = 8e-3;
  dyn.advance(mri::GradientWaveform::trapezoid({g, 0.0, 0.0}, ramp, flat));
  const CapsuleBody& b = w.capsules[0];
  const double m_eff = b.mass_kg + 0.5 * kThinFluid.density_kg_m3 * b.volume_m3();
  const double dv = b.magnetic_volume_m3 * b.saturation_A_per_m * g * (ramp + flat) / m_eff;
  EXPECT_NEAR(dyn.velocities_m_s()[0].x(), dv, 1e-6 * dv);
  EXPECT_NEAR(dyn.time_s(), 2.0 * ramp + flat, 1e-15);
  const auto trajectory = dyn.last_trajectory();
  ASSERT_GE(trajectory.size(), 5u);  // start, breakpoints, 5 ms samples
  EXPECT_EQ(trajectory.front().first, 0.0);
  EXPECT_NEAR(trajectory.back().first, 2.0 * ramp + flat, 1e-15);
  for (std::size_t k = 1; k < trajectory.size(); ++k) {
    EXPECT_GT(trajectory[k].first, trajectory[k - 1].first);
    EXPECT_LE(trajectory[k].first - trajectory[k - 1].first, 5e-3 + 1e-12);
  }
}

TEST(CapsuleDynamics, TwoCapsulesMoveAsEachWouldAlone) {
  // One CVODE system for both: the shared error control changes the steps, not the
  // answer beyond the tolerance (1e-9 relative): 1e-6 relative on the positions.
  const Fluid water;
  World both = open_world(3e-3, 500.0, 1e5, water, {-0.05, 0.0, 0.0});
  both.container.min_m = Vector3d::Constant(-0.15);
  both.container.max_m = Vector3d::Constant(0.15);
  both.container.water_surface_m = 0.1;
  both.capsules[0].floating = true;
  CapsuleBody sinker = both.capsules[0];
  sinker.floating = false;
  sinker.mass_kg = 3000.0 * sinker.volume_m3();
  both.capsules.push_back(sinker);
  both.start_positions_m.push_back({0.05, 0.0, 0.0});
  World first = both, second = both;
  first.capsules.pop_back();
  first.start_positions_m.pop_back();
  second.capsules.erase(second.capsules.begin());
  second.start_positions_m.erase(second.start_positions_m.begin());
  CapsuleDynamics a(both), b(first), c(second);
  const auto lobe = mri::GradientWaveform::trapezoid({0.02, 0.0, 0.01}, 1e-3, 8e-3);
  for (int k = 0; k < 100; ++k) {
    for (CapsuleDynamics* d : {&a, &b, &c}) {
      d->advance(lobe);
      d->advance_zero(5e-3);
    }
  }
  EXPECT_NEAR((a.positions_m()[0] - b.positions_m()[0]).norm(), 0.0, 1e-6 * 0.1);
  EXPECT_NEAR((a.positions_m()[1] - c.positions_m()[0]).norm(), 0.0, 1e-6 * 0.1);
  EXPECT_GT(a.positions_m()[1].y(), 0.1);  // the sinker went down (+y) ...
  EXPECT_EQ(a.contacts(1), std::vector<std::string>{"floor"});  // ... and rests on the floor
  EXPECT_DOUBLE_EQ(a.positions_m()[0].y(), -0.1);
}

TEST(CapsuleDynamics, BuoyantSubmergedCapsuleStopsUnderTheSurface) {
  // Not floating but lighter than water: it rises to the surface, which holds it like a frictionless ceiling.
  const Fluid water;
  World w = open_world(3e-3, 500.0, 1e5, water, {0.0, 0.0, 0.0});
  w.container.min_m = Vector3d::Constant(-0.15);
  w.container.max_m = Vector3d::Constant(0.15);
  w.container.water_surface_m = 0.1;
  CapsuleDynamics dyn(w);
  dyn.advance_zero(5.0);
  EXPECT_NEAR(dyn.positions_m()[0].y(), -0.1 + 3e-3, 1e-12);
  EXPECT_EQ(dyn.contacts(0), std::vector<std::string>{"surface"});
  const auto events = dyn.take_events();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().what, "surface");
  // The surface has no friction: a small sideways gradient moves it at once.
  dyn.advance(constant_gradient({1e-4, 0.0, 0.0}, 1.0));
  EXPECT_GT(dyn.positions_m()[0].x(), 0.0);
}

TEST(CapsuleDynamics, RandomCommandsNeverLeaveTheContainerOrEnterAnObstacle) {
  // 20 s of random 10 ms lobes up to 40 mT/m on a floating and a sinking capsule among
  // upright walls: at every trajectory sample the spheres stay inside the water and
  // outside the obstacles to 1e-6 m (the root location and the release gap are far smaller).
  const Fluid water;
  World w = open_world(4e-3, 500.0, 3e5, water, {-0.1, 0.0, -0.1});
  w.container.min_m = Vector3d::Constant(-0.15);
  w.container.max_m = Vector3d::Constant(0.15);
  w.container.water_surface_m = 0.1;
  w.obstacles = {{{-0.03, -0.15, -0.15}, {-0.02, 0.15, 0.05}}, {{0.02, -0.15, -0.05}, {0.03, 0.15, 0.15}},
                 {{-0.08, 0.05, 0.05}, {-0.06, 0.15, 0.07}}};
  w.capsules[0].floating = true;
  CapsuleBody sinker = w.capsules[0];
  sinker.floating = false;
  sinker.mass_kg = 1500.0 * sinker.volume_m3();
  sinker.restitution = 0.8;
  w.capsules.push_back(sinker);
  w.start_positions_m.push_back({0.1, 0.1, 0.1});
  CapsuleDynamics dyn(w);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> g(-0.04, 0.04);
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    dyn.advance(mri::GradientWaveform::trapezoid({g(rng), g(rng), g(rng)}, 5e-4, 9e-3));
    for (const auto& [t, ps] : dyn.last_trajectory()) {
      for (std::size_t i = 0; i < ps.size(); ++i) {
        const double r = w.capsules[i].radius_m;
        for (int e = 0; e < 3; ++e) {
          if (i == 0 && e == 1) continue;  // the floating capsule's height is the surface's
          worst = std::max({worst, w.container.min_m[e] + r - ps[i][e], ps[i][e] + r - w.container.max_m[e]});
        }
        if (i == 1) worst = std::max(worst, ps[i].dot(w.up()) + r - w.container.water_surface_m);
        for (const Obstacle& o : w.obstacles) worst = std::max(worst, r - (ps[i] - o.nearest_point_m(ps[i])).norm());
      }
    }
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(dyn.collisions(), 0u);
  EXPECT_DOUBLE_EQ(dyn.positions_m()[0].y(), -0.1);
}

void expect_refused(const World& w, const std::string& fragment) {
  try {
    CapsuleDynamics dyn(w);
    FAIL() << "accepted a world that should be refused for " << fragment;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(CapsuleDynamics, RefusesBadWorldsNamingTheField) {
  const World good = floor_world(Vector3d::Zero(), 0.3);
  {
    World w = good;
    w.start_positions_m[0] = {0.0, 0.0, 0.6};
    expect_refused(w, "capsules[0].position_mm");
  }
  {
    World w = good;
    w.start_positions_m[0] = {0.0, 0.0, 0.498};  // the sphere reaches through the wall
    expect_refused(w, "outside the container");
  }
  {
    World w = good;
    w.obstacles = {{{-0.1, 0.4, -0.1}, {0.002, 0.5, 0.1}}};
    expect_refused(w, "overlaps obstacles[0]");
  }
  {
    World w = good;
    w.capsules[0].radius_m = 0.0;
    expect_refused(w, "radius_mm");
  }
  {
    World w = good;
    w.capsules[0].mass_kg = -1.0;
    expect_refused(w, "mass_g");
  }
  {
    World w = good;
    w.capsules[0].magnetic_volume_m3 = 0.0;
    expect_refused(w, "magnetic_volume_mm3");
  }
  {
    World w = good;
    w.capsules[0].floating = true;
    expect_refused(w, "floating");
  }
  {
    World w = good;
    w.capsules[0].restitution = 1.5;
    expect_refused(w, "restitution");
  }
  {
    World w = good;
    w.container.max_m.x() = -0.6;
    expect_refused(w, "container");
  }
  {
    World w = good;
    w.flow = FlowField::poiseuille(Vector3d::Zero(), Vector3d::UnitZ(), -1.0, 1e-3);
    expect_refused(w, "flow.radius_mm");
  }
}

TEST(CapsuleDynamics, RefusesACapsuleTheGradientCannotMove) {
  // The PHYSICS.md bead: 1.5 mm chrome steel, ~95 uN at 40 mT/m against ~135 uN weight.
  World w = floor_world(Vector3d::Zero(), 0.3);
  w.fluid = Fluid{};
  w.capsules[0].radius_m = 0.75e-3;
  w.capsules[0].mass_kg = 7830.0 * sphere_volume(0.75e-3);
  w.capsules[0].magnetic_volume_m3 = sphere_volume(0.75e-3);
  w.capsules[0].saturation_A_per_m = 1.34e6;
  w.start_positions_m = {{0.0, 0.5 - 0.75e-3, 0.0}};
  EXPECT_NEAR(CapsuleDynamics::magnetic_force_N(w.capsules[0], 0.04), 95e-6, 1e-6);
  EXPECT_NO_THROW(check_capsule_can_move(w, 0.04));  // 95 uN > 0.3 x 118 uN
  try {
    check_capsule_can_move(w, 0.01);  // 24 uN < 35 uN
    FAIL() << "accepted an immovable capsule";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("capsules[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot move"), std::string::npos) << e.what();
  }
  w.capsules[0].floating = false;
  w.capsules[0].mass_kg = 0.5 * Fluid{}.density_kg_m3 * sphere_volume(0.75e-3);  // buoyant: no floor load
  EXPECT_NO_THROW(check_capsule_can_move(w, 1e-6));
}

}  // namespace
}  // namespace mrnav::sim
