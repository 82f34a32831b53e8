#include "sim/capsule_dynamics.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace mrnav::sim {
namespace {

using Eigen::Vector3d;

constexpr double kSample_s = 5e-3;       // trajectory sampling (and the largest internal step, see below)
constexpr double kReleaseGap_m = 1e-7;   // a resting contact ends when the gap opens beyond this
constexpr double kStopSpeed_m_s = 1e-6;  // below this tangential speed a sliding capsule has stopped
constexpr double kTouchGap_m = 1e-9;     // a start position this close to a surface touches it
// Integration: Adams (the capsule ODE is not stiff at capsule sizes: the drag
// time constant m_eff / (6 pi mu r) is 0.1 s to seconds) with Newton iterations
// on a dense 6N system, which still copes with a stiff micro-sphere in oil.
// 1e-9 relative, 1e-11 m and 1e-11 m/s absolute keep the closed-form tests at
// 1e-6 relative; a 37 s lap of 10 ms advances with four breakpoints each costs
// ~0.3 s of wall time on this machine (~340k right-hand sides).
constexpr double kRelTol = 1e-9;
constexpr double kAbsTol = 1e-11;

// A plane (container face, water surface) or an obstacle box.
struct Surface {
  std::string name;
  bool plane = true;
  Vector3d normal = Vector3d::Zero();  // plane: unit normal pointing into the fluid
  double offset = 0.0;                 // plane: normal . p == offset on it
  std::size_t obstacle = 0;
  bool frictionless = false;           // the water surface
};

struct Contact {
  std::size_t surface = 0;
  Vector3d normal = Vector3d::Zero();  // fixed at contact: the constraint plane's normal
  bool frictionless = false;
};

struct CapsuleMode {
  std::vector<char> applicable;  // per surface
  std::vector<Contact> contacts;  // resting / sliding contacts
  bool stuck = false;             // static friction holds (only with contacts)
  Vector3d slide_dir = Vector3d::Zero();
  bool in_contact(std::size_t s) const {
    return std::any_of(contacts.begin(), contacts.end(), [s](const Contact& c) { return c.surface == s; });
  }
};

// CVODE's last error message (its handler would print to stderr otherwise);
// flags are checked at the call sites and the message goes into the exception.
thread_local std::string g_cvode_message;

void check(int flag, const char* what) {
  if (flag < 0)
    throw Error(ErrorCode::kInternal, std::string("capsule dynamics: CVODE ") + what + " failed with flag " +
                                          std::to_string(flag) + (g_cvode_message.empty() ? "" : ": " + g_cvode_message));
}

void keep_error_message(int, const char*, const char*, char* message, void*) { g_cvode_message = message; }

}  // namespace

struct CapsuleDynamics::Impl {
  World world;
  Vector3d up;
  std::vector<Surface> surfaces;
  std::vector<CapsuleMode> modes;
  std::vector<double> m_eff_kg;
  std::vector<Vector3d> weight_N;  // (m - rho_f V) g
  std::vector<double> magnetic_A_m2;  // V_m Ms
  std::size_t roots_per_capsule = 0;

  double t = 0.0;
  std::vector<Vector3d> p, v;
  std::vector<std::pair<double, std::vector<Vector3d>>> trajectory;
  std::vector<ContactEvent> events;
  std::size_t collisions = 0;

  // The current segment of the gradient: G(t) = g0 + (t - seg_t0) slope.
  double seg_t0 = 0.0;
  Vector3d g0 = Vector3d::Zero(), slope = Vector3d::Zero();

  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector abstol = nullptr;
  void* mem = nullptr;
  SUNMatrix jac = nullptr;
  SUNLinearSolver ls = nullptr;
  bool initialised = false;
  std::vector<int> root_info;

  explicit Impl(World w);
  ~Impl();

  double gap(std::size_t i, std::size_t s, const Vector3d& pos) const {
    const Surface& f = surfaces[s];
    const double r = world.capsules[i].radius_m;
    if (f.plane) return f.normal.dot(pos) - f.offset - r;
    return (pos - world.obstacles[f.obstacle].nearest_point_m(pos)).norm() - r;
  }
  // Unit normal from the surface towards the capsule centre (in-plane for floating capsules); zero if none.
  Vector3d normal(std::size_t i, std::size_t s, const Vector3d& pos) const {
    const Surface& f = surfaces[s];
    Vector3d n = f.plane ? f.normal : Vector3d(pos - world.obstacles[f.obstacle].nearest_point_m(pos));
    if (world.capsules[i].floating) n -= n.dot(up) * up;
    const double len = n.norm();
    return len > 1e-12 ? Vector3d(n / len) : Vector3d::Zero();
  }

  Vector3d free_acceleration(std::size_t i, double time, const Vector3d& pos, const Vector3d& vel) const {
    const CapsuleBody& b = world.capsules[i];
    const Fluid& fl = world.fluid;
    const Vector3d gradient = g0 + (time - seg_t0) * slope;
    Vector3d force = magnetic_A_m2[i] * gradient + weight_N[i];
    // Schiller-Naumann drag on the velocity relative to the flow, written as the
    // Stokes drag times (1 + 0.15 Re^0.687) below Re = 1000 so that Re = 0 is regular.
    const Vector3d u = vel - world.flow.velocity_m_s(pos, time);
    const double speed = u.norm();
    const double re = fl.density_kg_m3 * speed * 2.0 * b.radius_m / fl.viscosity_Pa_s;
    if (re < 1000.0)
      force -= 6.0 * kPi * fl.viscosity_Pa_s * b.radius_m * (1.0 + 0.15 * std::pow(re, 0.687)) * u;
    else
      force -= 0.5 * fl.density_kg_m3 * 0.44 * kPi * b.radius_m * b.radius_m * speed * u;
    Vector3d a = force / m_eff_kg[i];
    if (b.floating) a -= a.dot(up) * up;
    return a;
  }

  // Removes the components pressing into the contacts; `load` gets the sum of
  // the frictional normal loads per unit effective mass.
  static Vector3d constrain(const CapsuleMode& mode, Vector3d a, double& load) {
    load = 0.0;
    for (const Contact& c : mode.contacts) {
      const double an = a.dot(c.normal);
      if (an < 0.0) {
        a -= an * c.normal;
        if (!c.frictionless) load -= an;
      }
    }
    return a;
  }
  static Vector3d tangential(const CapsuleMode& mode, Vector3d vel) {
    for (const Contact& c : mode.contacts) vel -= vel.dot(c.normal) * c.normal;
    return vel;
  }

  Vector3d acceleration(std::size_t i, double time, const Vector3d& pos, const Vector3d& vel) const {
    const Vector3d a_free = free_acceleration(i, time, pos, vel);
    const CapsuleMode& mode = modes[i];
    if (mode.contacts.empty()) return a_free;
    if (mode.stuck) return Vector3d::Zero();
    double load = 0.0;
    Vector3d a = constrain(mode, a_free, load);
    const Vector3d vt = tangential(mode, vel);
    const double speed = vt.norm();
    const Vector3d dir = speed > 1e-15 ? Vector3d(vt / speed) : mode.slide_dir;
    return a - world.capsules[i].friction * load * dir;
  }

  void roots(double time, const double* state, double* g) const {
    const std::size_t ns = surfaces.size();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Map<const Vector3d> pos(state + 6 * i), vel(state + 6 * i + 3);
      const CapsuleMode& mode = modes[i];
      double* gi = g + i * roots_per_capsule;
      const Vector3d a_free = free_acceleration(i, time, pos, vel);
      for (std::size_t s = 0; s < ns; ++s) {
        gi[s] = 1.0;
        gi[ns + s] = 1.0;
        if (!mode.applicable[s]) continue;
        if (!mode.in_contact(s)) {
          gi[s] = gap(i, s, pos);
        } else {
          gi[s] = kReleaseGap_m - gap(i, s, pos);
        }
      }
      for (const Contact& c : mode.contacts) gi[ns + c.surface] = -a_free.dot(c.normal);
      double& friction_root = gi[2 * ns];
      friction_root = 1.0;
      if (!mode.contacts.empty()) {
        if (mode.stuck) {
          double load = 0.0;
          const Vector3d a = constrain(mode, a_free, load);
          friction_root = world.capsules[i].friction * load - a.norm();
        } else {
          friction_root = vel.dot(mode.slide_dir);
        }
      }
    }
  }

  void load_state() {
    double* s = N_VGetArrayPointer(y);
    for (std::size_t i = 0; i < p.size(); ++i) {
      Eigen::Map<Vector3d>(s + 6 * i) = p[i];
      Eigen::Map<Vector3d>(s + 6 * i + 3) = v[i];
    }
  }
  void store_state() {
    const double* s = N_VGetArrayPointer(y);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p[i] = Eigen::Map<const Vector3d>(s + 6 * i);
      v[i] = Eigen::Map<const Vector3d>(s + 6 * i + 3);
    }
  }

  // After any change of the contacts or forces: stuck, sliding along the
  // velocity, or starting to slide along the net tangential force.
  void update_friction_mode(std::size_t i) {
    CapsuleMode& mode = modes[i];
    if (mode.contacts.empty()) {
      mode.stuck = false;
      return;
    }
    for (const Contact& c : mode.contacts) v[i] -= std::min(0.0, v[i].dot(c.normal)) * c.normal;
    const Vector3d vt = tangential(mode, v[i]);
    if (vt.norm() > kStopSpeed_m_s) {
      mode.stuck = false;
      mode.slide_dir = vt.normalized();
      return;
    }
    v[i] -= vt;  // stopped in the contact planes; a separating normal speed stays
    double load = 0.0;
    const Vector3d a = constrain(mode, free_acceleration(i, t, p[i], v[i]), load);
    if (!(load > 0.0) || a.norm() > world.capsules[i].friction * load) {  // nothing holds it, or the force wins
      mode.stuck = false;
      if (a.norm() > 0.0) mode.slide_dir = a.normalized();
    } else {
      mode.stuck = true;
      v[i] = Vector3d::Zero();
    }
  }

  // Puts capsule i on surface s: a unilateral constraint that only takes
  // pressing forces, kept until the gap opens beyond kReleaseGap_m. Ending it
  // only at a positive gap keeps the gap root of the next approach a true sign change.
  void land(std::size_t i, std::size_t s, const Vector3d& n) {
    const double g = gap(i, s, p[i]);
    if (g < 0.0) p[i] -= g * n;
    v[i] -= v[i].dot(n) * n;  // no approach and no rebound: it rests
    if (!modes[i].in_contact(s)) modes[i].contacts.push_back({s, n, surfaces[s].frictionless});
  }

  // The gap to surface s closed: an impact, or a resting contact if slow.
  void touch(std::size_t i, std::size_t s) {
    const CapsuleBody& b = world.capsules[i];
    const Vector3d n = normal(i, s, p[i]);
    if (n.isZero()) return;  // e.g. a floating capsule passing over an obstacle below the surface
    const double vn = v[i].dot(n);
    if (vn >= 0.0 && gap(i, s, p[i]) > -kTouchGap_m) return;  // already leaving
    if (-vn > world.resting_speed_m_s) {
      // Newton's restitution on the normal velocity; a Coulomb impulse (mu times
      // the normal impulse) reduces the tangential velocity but never reverses it.
      const Vector3d vt = v[i] - vn * n;
      const double vt_norm = vt.norm();
      const double dvt = std::min(vt_norm, b.friction * (1.0 + b.restitution) * -vn);
      v[i] = (vt_norm > 0.0 ? Vector3d(vt * (1.0 - dvt / vt_norm)) : Vector3d::Zero()) - b.restitution * vn * n;
      events.push_back({t, i, surfaces[s].name, -vn, true});
      ++collisions;
      if (b.restitution * -vn > world.resting_speed_m_s) {
        const double g = gap(i, s, p[i]);
        if (g < 0.0) p[i] -= g * n;
        return;
      }
      land(i, s, n);  // the rebound is slower than a resting approach: it stays on
      return;
    }
    events.push_back({t, i, surfaces[s].name, std::max(0.0, -vn), false});
    land(i, s, n);
  }

  void handle_roots() {
    check(CVodeGetRootInfo(mem, root_info.data()), "CVodeGetRootInfo");
    const std::size_t ns = surfaces.size();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const int* info = root_info.data() + i * roots_per_capsule;
      CapsuleMode& mode = modes[i];
      bool changed = false;
      std::vector<char> released(ns, 0);
      for (std::size_t s = 0; s < ns; ++s) {
        if (!mode.in_contact(s)) continue;
        if (info[s] != 0) {  // the gap opened: lifted off, or slid off an obstacle's edge
          std::erase_if(mode.contacts, [s](const Contact& c) { return c.surface == s; });
          released[s] = 1;
          changed = true;
        } else if (info[ns + s] != 0) {
          changed = true;  // the force stopped pressing: friction no longer holds
        }
      }
      for (std::size_t s = 0; s < ns; ++s) {
        if (info[s] != 0 && !released[s] && !mode.in_contact(s)) {
          touch(i, s);
          changed = true;
        }
      }
      if (changed) {
        update_friction_mode(i);
      } else if (info[2 * ns] != 0) {
        if (mode.stuck) {
          double load = 0.0;
          const Vector3d a = constrain(mode, free_acceleration(i, t, p[i], v[i]), load);
          mode.stuck = false;
          mode.slide_dir = a.norm() > 0.0 ? Vector3d(a.normalized()) : mode.slide_dir;
        } else {
          update_friction_mode(i);  // the slide along slide_dir stopped: stuck, or on along the velocity/force
        }
      }
    }
  }

  // Restarts the integration at t. The forces may have jumped (a breakpoint of
  // the gradient, a new advance): the friction state is decided anew, since a
  // root cannot fire on a function that is already past zero at the start.
  void reinit() {
    for (std::size_t i = 0; i < p.size(); ++i) update_friction_mode(i);
    load_state();
    if (!initialised) {
      check(CVodeInit(mem, rhs, t, y), "CVodeInit");
      check(CVodeSVtolerances(mem, kRelTol, abstol), "CVodeSVtolerances");
      check(CVodeSetLinearSolver(mem, ls, jac), "CVodeSetLinearSolver");
      check(CVodeSetUserData(mem, this), "CVodeSetUserData");
      check(CVodeSetMaxNumSteps(mem, 100000), "CVodeSetMaxNumSteps");
      check(CVodeSetMaxStep(mem, kSample_s), "CVodeSetMaxStep");
      check(CVodeRootInit(mem, static_cast<int>(root_info.size()), root_fn), "CVodeRootInit");
      std::vector<int> directions(root_info.size(), -1);  // every root function is positive while nothing happens
      check(CVodeSetRootDirection(mem, directions.data()), "CVodeSetRootDirection");
      check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
      initialised = true;
    } else {
      check(CVodeReInit(mem, t, y), "CVodeReInit");

    }
  }

  void sample() { trajectory.emplace_back(t, p); }

  // Integrates from t to t_end under the current segment.
  void integrate_to(double t_end) {
    if (t_end - t <= 1e-12 * std::max(1.0, std::abs(t))) {
      t = std::max(t, t_end);
      return;
    }
    reinit();
    check(CVodeSetStopTime(mem, t_end), "CVodeSetStopTime");
    int stalled = 0;
    while (t < t_end) {
      const double t_out = std::min(t + kSample_s, t_end);
      realtype t_ret = t;
      const int flag = CVode(mem, t_out, y, &t_ret, CV_NORMAL);
      check(flag, "CVode");
      store_state();
      stalled = t_ret - t < 1e-12 ? stalled + 1 : 0;
      t = t_ret;
      if (flag == CV_ROOT_RETURN) {
        if (stalled > 100)
          throw Error(ErrorCode::kInternal, "capsule dynamics: contact events do not advance at t = " + std::to_string(t));
        handle_roots();
        sample();
        if (t_end - t <= 1e-12 * std::max(1.0, std::abs(t))) break;
        reinit();
        check(CVodeSetStopTime(mem, t_end), "CVodeSetStopTime");
      } else {
        sample();
      }
    }
    t = t_end;
  }

  static int rhs(realtype time, N_Vector state, N_Vector derivative, void* user) {
    const Impl& self = *static_cast<const Impl*>(user);
    const double* s = N_VGetArrayPointer(state);
    double* d = N_VGetArrayPointer(derivative);
    for (std::size_t i = 0; i < self.p.size(); ++i) {
      const Eigen::Map<const Vector3d> pos(s + 6 * i), vel(s + 6 * i + 3);
      Eigen::Map<Vector3d>(d + 6 * i) = self.modes[i].stuck ? Vector3d::Zero() : Vector3d(vel);
      Eigen::Map<Vector3d>(d + 6 * i + 3) = self.acceleration(i, time, pos, vel);
    }
    return 0;
  }
  static int root_fn(realtype time, N_Vector state, realtype* g, void* user) {
    static_cast<const Impl*>(user)->roots(time, N_VGetArrayPointer(state), g);
    return 0;
  }
};

CapsuleDynamics::Impl::Impl(World w) : world(std::move(w)) {
  validate_world(world);
  up = world.up();
  const Container& c = world.container;
  static const char* kAxes = "xyz";
  for (int e = 0; e < 3; ++e) {
    for (int side = 0; side < 2; ++side) {
      Surface f;
      f.normal = Vector3d::Zero();
      f.normal[e] = side == 0 ? 1.0 : -1.0;
      f.offset = side == 0 ? c.min_m[e] : -c.max_m[e];
      const double up_part = f.normal.dot(up);
      if (up_part < -0.99) continue;  // the lid: the water surface below it always comes first
      f.name = up_part > 0.99 ? "floor" : std::string("wall ") + kAxes[e] + (side == 0 ? "-" : "+");
      surfaces.push_back(f);
    }
  }
  Surface water;
  water.name = "surface";
  water.normal = -up;
  water.offset = -c.water_surface_m;
  water.frictionless = true;
  surfaces.push_back(water);
  for (std::size_t k = 0; k < world.obstacles.size(); ++k) {
    Surface f;
    f.name = "obstacle " + std::to_string(k);
    f.plane = false;
    f.obstacle = k;
    surfaces.push_back(f);
  }
  roots_per_capsule = 2 * surfaces.size() + 1;

  const std::size_t n = world.capsules.size();
  p = world.start_positions_m;
  v = world.start_velocities_m_s.empty() ? std::vector<Vector3d>(n, Vector3d::Zero()) : world.start_velocities_m_s;
  modes.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const CapsuleBody& b = world.capsules[i];
    const double fluid_mass = world.fluid.density_kg_m3 * b.volume_m3();
    m_eff_kg.push_back(b.mass_kg + 0.5 * fluid_mass);  // added mass of a sphere
    weight_N.push_back((b.mass_kg - fluid_mass) * world.gravity_m_s2);
    magnetic_A_m2.push_back(b.magnetic_volume_m3 * b.saturation_A_per_m);
    if (b.floating) {
      p[i] += (c.water_surface_m - p[i].dot(up)) * up;
      v[i] -= v[i].dot(up) * up;
    }
    modes[i].applicable.resize(surfaces.size(), 1);
    for (std::size_t s = 0; s < surfaces.size(); ++s)
      if (b.floating && surfaces[s].plane && std::abs(surfaces[s].normal.dot(up)) > 0.99) modes[i].applicable[s] = 0;
  }
  // Capsules that start touching a surface (and not leaving it) rest on it.
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t s = 0; s < surfaces.size(); ++s) {
      if (!modes[i].applicable[s] || gap(i, s, p[i]) > kTouchGap_m) continue;
      const Vector3d nrm = normal(i, s, p[i]);
      if (nrm.isZero() || v[i].dot(nrm) > 0.0) continue;
      land(i, s, nrm);
    }
    update_friction_mode(i);
  }

  check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
  const sunindextype size = static_cast<sunindextype>(6 * n);
  y = N_VNew_Serial(size, ctx);
  abstol = N_VNew_Serial(size, ctx);
  N_VConst(kAbsTol, abstol);
  mem = CVodeCreate(CV_ADAMS, ctx);
  if (y == nullptr || abstol == nullptr || mem == nullptr)
    throw Error(ErrorCode::kInternal, "capsule dynamics: CVODE allocation failed");
  check(CVodeSetErrHandlerFn(mem, keep_error_message, nullptr), "CVodeSetErrHandlerFn");
  jac = SUNDenseMatrix(size, size, ctx);
  ls = SUNLinSol_Dense(y, jac, ctx);
  root_info.resize(n * roots_per_capsule);
  sample();
}

CapsuleDynamics::Impl::~Impl() {
  if (mem != nullptr) CVodeFree(&mem);
  if (ls != nullptr) SUNLinSolFree(ls);
  if (jac != nullptr) SUNMatDestroy(jac);
  if (abstol != nullptr) N_VDestroy(abstol);
  if (y != nullptr) N_VDestroy(y);
  if (ctx != nullptr) SUNContext_Free(&ctx);
}

CapsuleDynamics::CapsuleDynamics(World world) : impl_(std::make_unique<Impl>(std::move(world))) {}
CapsuleDynamics::~CapsuleDynamics() = default;
CapsuleDynamics::CapsuleDynamics(CapsuleDynamics&&) noexcept = default;
CapsuleDynamics& CapsuleDynamics::operator=(CapsuleDynamics&&) noexcept = default;

void CapsuleDynamics::advance(const mri::GradientWaveform& g) {
  Impl& s = *impl_;
  if (g.time_s.size() != g.gradient_T_per_m.size())
    throw Error(ErrorCode::kInvalidInput, "gradient waveform: " + std::to_string(g.time_s.size()) + " times but " +
                                              std::to_string(g.gradient_T_per_m.size()) + " gradients");
  for (std::size_t k = 0; k < g.time_s.size(); ++k) {
    if (!std::isfinite(g.time_s[k]) || !g.gradient_T_per_m[k].allFinite() || g.time_s[k] < 0.0 ||
        (k > 0 && g.time_s[k] < g.time_s[k - 1]))
      throw Error(ErrorCode::kInvalidInput, "gradient waveform: breakpoint " + std::to_string(k) +
                                                " is not finite or its time is negative or decreasing");
  }
  s.trajectory.clear();
  s.sample();
  const double t_start = s.t;
  if (g.time_s.empty()) return;
  // Before the first breakpoint the waveform is zero.
  s.g0 = Eigen::Vector3d::Zero();
  s.slope = Eigen::Vector3d::Zero();
  s.seg_t0 = t_start;
  s.integrate_to(t_start + g.time_s.front());
  for (std::size_t k = 0; k + 1 < g.time_s.size(); ++k) {
    const double span = g.time_s[k + 1] - g.time_s[k];
    if (span <= 0.0) continue;
    s.seg_t0 = t_start + g.time_s[k];
    s.g0 = g.gradient_T_per_m[k];
    s.slope = (g.gradient_T_per_m[k + 1] - g.gradient_T_per_m[k]) / span;
    s.integrate_to(t_start + g.time_s[k + 1]);
  }
  s.t = t_start + g.duration_s();
}

void CapsuleDynamics::advance_zero(double duration_s) {
  if (!(duration_s >= 0.0) || !std::isfinite(duration_s))
    throw Error(ErrorCode::kInvalidInput, "advance_zero: duration must be >= 0 s, got " + std::to_string(duration_s));
  advance(mri::GradientWaveform::zero(duration_s));
}

double CapsuleDynamics::time_s() const { return impl_->t; }
const std::vector<Eigen::Vector3d>& CapsuleDynamics::positions_m() const { return impl_->p; }
const std::vector<Eigen::Vector3d>& CapsuleDynamics::velocities_m_s() const { return impl_->v; }

std::vector<std::pair<double, std::vector<Eigen::Vector3d>>> CapsuleDynamics::last_trajectory() const {
  return impl_->trajectory;
}

std::vector<Eigen::Vector3d> CapsuleDynamics::positions_at(double t_s) const {
  const auto& tr = impl_->trajectory;
  if (tr.empty() || t_s >= tr.back().first) return impl_->p;
  if (t_s <= tr.front().first) return tr.front().second;
  const auto upper = std::upper_bound(tr.begin(), tr.end(), t_s, [](double t, const auto& e) { return t < e.first; });
  const auto& b = *upper;
  const auto& a = *(upper - 1);
  const double span = b.first - a.first;
  const double w = span > 0.0 ? (t_s - a.first) / span : 1.0;
  std::vector<Eigen::Vector3d> out(a.second.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = (1.0 - w) * a.second[i] + w * b.second[i];
  return out;
}

std::vector<ContactEvent> CapsuleDynamics::take_events() {
  std::vector<ContactEvent> out;
  out.swap(impl_->events);
  return out;
}

std::size_t CapsuleDynamics::collisions() const { return impl_->collisions; }

std::vector<std::string> CapsuleDynamics::contacts(std::size_t capsule) const {
  std::vector<std::string> names;
  for (const auto& c : impl_->modes.at(capsule).contacts) names.push_back(impl_->surfaces[c.surface].name);
  return names;
}

double CapsuleDynamics::magnetic_force_N(const CapsuleBody& body, double gradient_T_per_m) {
  return body.magnetic_volume_m3 * body.saturation_A_per_m * std::abs(gradient_T_per_m);
}

const World& CapsuleDynamics::world() const { return impl_->world; }

}  // namespace mrnav::sim
