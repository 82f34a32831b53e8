// The physical bound on a scenario's lap (issue 20): no controller, however it localises, laps faster
// than this capsule can cover the shortest route under the same force, drag and duty limits.
//
// Speed: the capsule's drag D(v) is convex (Schiller-Naumann), so over a lap that starts at rest
// T D(mean v) <= integral D(v) dt <= integral F dt = V_m Ms integral |G| dt (Jensen; the kinetic energy
// left at the end only lowers the drag's share), and the duty budget bounds integral |G| dt by
// sqrt(T E(T)) (Cauchy-Schwarz), E(T) = Gmax^2 (n d W + min(d W, T - n W)) with n = floor(T / W): n
// whole windows of W, each at most d Gmax^2 W, and the rest, at most d Gmax^2 W and at most Gmax^2
// for its length. The mean speed along the route is therefore at most v*(G), the steady speed of the
// capsule under the constant gradient G = sqrt(E(T) / T), measured
// here with the world's own dynamics (sim::CapsuleDynamics: drag, added mass, surface). Slew and the
// time imaging takes only lengthen a lap.
// Route: the shortest path from the start through the acceptance balls of the waypoints in order
// (on the controlled axes, where the follower measures), obstacles ignored (they only lengthen it).
// The bound is the shortest T with T v*(G(T)) >= L_min (G(T) is not monotonic in T: scanned upward
// in steps of 10 ms from L_min / v*(Gmax), the lap at full gradient throughout). Prints L_min, v*, the
// bound and, running the scenario with `mrnav simulate`, its lap and the ratio.
//
// usage: lap_bound_bench [SCENARIO.json=examples/scenarios/parcours.json] [--no-run]

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/machine_line.hpp"
#include "control/gradient_limiter.hpp"
#include "control/navigator_config.hpp"
#include "control/scheduler.hpp"
#include "core/constants.hpp"
#include "core/json.hpp"
#include "sim/capsule_dynamics.hpp"
#include "sim/world.hpp"

namespace mrnav {
namespace {

using Point = Eigen::VectorXd;  // on the controlled axes

// The point of the ball (c, r) minimising |p - a| + |p - b| (b absent: |p - a| alone).
Point best_in_ball(const Point& a, const Point* b, const Point& c, double r) {
  if (!b) {
    const Point d = a - c;
    return d.norm() <= r ? a : Point(c + r * d / d.norm());
  }
  // The segment meets the ball: its point nearest the centre is on both.
  const Point ab = *b - a;
  const double t = ab.squaredNorm() > 0.0 ? std::clamp((c - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  const Point on = a + t * ab;
  if ((on - c).norm() <= r) return on;
  // Otherwise on the boundary: dense directions, then refined about the best.
  const long n = c.size() == 2 ? 3600 : 20000;
  double best = std::numeric_limits<double>::infinity();
  Point arg = c;
  for (long i = 0; i < n; ++i) {
    Point u(c.size());
    if (c.size() == 2) {
      const double th = 2.0 * kPi * static_cast<double>(i) / static_cast<double>(n);
      u << std::cos(th), std::sin(th);
    } else {  // a Fibonacci sphere
      const double z = 1.0 - 2.0 * (static_cast<double>(i) + 0.5) / static_cast<double>(n), s = std::sqrt(1.0 - z * z);
      const double phi = static_cast<double>(i) * kPi * (3.0 - std::sqrt(5.0));
      u << s * std::cos(phi), s * std::sin(phi), z;
    }
    const Point p = c + r * u;
    const double f = (p - a).norm() + (p - *b).norm();
    if (f < best) best = f, arg = p;
  }
  for (int k = 0; k < 200; ++k) {  // projected gradient steps from there
    const Point g = (arg - a).normalized() + (arg - *b).normalized();
    Point p = arg - 1e-4 * r * g;
    p = c + r * (p - c).normalized();
    if ((p - a).norm() + (p - *b).norm() < best) best = (p - a).norm() + (p - *b).norm(), arg = p;
  }
  return arg;
}

// Coordinate descent over the convex problem: each touch point optimal given its neighbours.
double shortest_route_m(const Point& start, const std::vector<Point>& centres, double radius_m) {
  std::vector<Point> p = centres;
  double length = 0.0;
  for (int sweep = 0; sweep < 400; ++sweep) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Point& prev = i == 0 ? start : p[i - 1];
      p[i] = best_in_ball(prev, i + 1 < p.size() ? &p[i + 1] : nullptr, centres[i], radius_m);
    }
    double l = (p[0] - start).norm();
    for (std::size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
    if (sweep > 0 && std::abs(length - l) < 1e-12) return l;
    length = l;
  }
  return length;
}

// Steady speed of the target under a constant gradient along +x (or the first controlled axis).
double steady_speed_m_s(const sim::World& world, std::size_t target, const Eigen::Vector3d& direction, double gradient_T_per_m) {
  sim::CapsuleDynamics d(world);
  double speed = 0.0;
  for (int k = 0; k < 8; ++k) {
    d.advance(mri::GradientWaveform::trapezoid(direction * gradient_T_per_m, 0.0, 0.5));
    const double v = d.velocities_m_s()[target].dot(direction);
    if (k > 2 && std::abs(v - speed) < 1e-4 * v) return v;
    speed = v;
  }
  return speed;
}

// The bound of the loop's own scheme (interleaved scheduling, frames only): no command before its
// first frame is imaged, propulsion only in the lobes after each imaging TR at full amplitude (as
// far as the limiter lets), and the lap read at a frame's k-space centre (linear order: TR
// repetitions / 2, at TE). Straight along `direction` from rest with the world's dynamics, until the
// velocity over a cycle repeats: the distance then grows by v_s per cycle, s(t) = v_s (t - t_lag)
// (t from the first lobe); the bound is the first k-space centre with s >= L. Returns 0 for block-wise.
struct SchemeBound {
  double cycle_s = 0.0, mean_speed_m_s = 0.0, lag_s = 0.0, lap_s = 0.0;
};
SchemeBound scheme_bound(const sim::World& world, std::size_t target, const Eigen::Vector3d& direction,
                         const control::NavigatorConfig& c, double route_m) {
  const control::Scheduler scheduler(c.imaging, control::parse_scheduling(c.scheduling), c.duty_cycle, c.limits);
  if (scheduler.scheduling() != control::Scheduling::kInterleaved) return {};
  const control::CycleTiming& t = scheduler.timing();
  control::GradientLimiter limiter(c.limits);
  sim::CapsuleDynamics d(world);
  const Eigen::Vector3d start = d.positions_m()[target];
  SchemeBound b;
  b.cycle_s = t.cycle_s;
  double previous_cycle_m = 0.0;
  for (std::size_t k = 1; k < 40; ++k) {  // frame k; frame 0 images the capsule at rest
    const double frame_start_s = static_cast<double>(k) * t.cycle_s;
    const control::LimitedGradient g = scheduler.shape(limiter, direction * c.limits.max_amplitude_T_per_m, frame_start_s);
    const double before_m = (d.positions_m()[target] - start).dot(direction);
    for (std::size_t r = 0; r < t.repetitions; ++r) {
      d.advance_zero(t.imaging_tr_s);
      d.advance(g.lobe());
    }
    const double travelled_m = (d.positions_m()[target] - start).dot(direction), cycle_m = travelled_m - before_m;
    if (k > 2 && std::abs(cycle_m - previous_cycle_m) < 1e-6 * cycle_m) {
      b.mean_speed_m_s = cycle_m / t.cycle_s;
      b.lag_s = static_cast<double>(k) * t.cycle_s - travelled_m / b.mean_speed_m_s;
      break;
    }
    previous_cycle_m = cycle_m;
  }
  if (b.mean_speed_m_s <= 0.0) return b;
  const double k_centre_s = static_cast<double>(t.repetitions / 2) * t.played_tr_s + c.imaging.params.te_s;
  for (std::size_t k = 1;; ++k) {
    b.lap_s = static_cast<double>(k) * t.cycle_s + k_centre_s;
    if (b.mean_speed_m_s * (b.lap_s - t.cycle_s - b.lag_s) >= route_m) return b;
  }
}

int run(const std::string& scenario_path, bool run_loop) {
  std::ifstream in(scenario_path);
  if (!in) {
    std::fprintf(stderr, "lap_bound_bench: cannot read %s\n", scenario_path.c_str());
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();
  const json::Json j = json::Json::parse(text.str());
  const sim::World world = sim::read_world(j.at("world"), scenario_path + ": world");
  json::Json nav = j.at("navigator");
  if (!nav.contains("expected_start_mm")) {
    json::Json starts = json::Json::array();
    for (const Eigen::Vector3d& p : world.start_positions_m) starts.push_back({p.x() * 1e3, p.y() * 1e3, p.z() * 1e3});
    nav["expected_start_mm"] = starts;
  }
  if (nav.contains("feedforward_mT_per_m") && nav["feedforward_mT_per_m"].is_string()) nav.erase("feedforward_mT_per_m");
  const control::NavigatorConfig c = control::read_navigator_config(nav, scenario_path + ": navigator");
  std::vector<int> axes;
  for (int a = 0; a < 3; ++a)
    if (c.controlled_axes[static_cast<std::size_t>(a)]) axes.push_back(a);
  const auto on_axes = [&](const Eigen::Vector3d& p) {
    Point q(static_cast<Eigen::Index>(axes.size()));
    for (std::size_t i = 0; i < axes.size(); ++i) q[static_cast<Eigen::Index>(i)] = p[axes[i]];
    return q;
  };
  std::vector<Point> centres;
  for (const Eigen::Vector3d& w : c.waypoints_m) centres.push_back(on_axes(w));
  if (c.loop_back_to_start) centres.push_back(on_axes(c.expected_start_m[c.target]));
  const double route_m = shortest_route_m(on_axes(c.expected_start_m[c.target]), centres, c.acceptance_radius_m);

  const double gmax = c.limits.max_amplitude_T_per_m, d = c.limits.max_duty_cycle, window_s = c.limits.duty_window_s;
  const Eigen::Vector3d direction = Eigen::Vector3d::Unit(axes.front());
  double lap_s = route_m / steady_speed_m_s(world, c.target, direction, gmax), gradient = gmax, speed = 0.0;
  for (;; lap_s += 0.01) {
    const double whole = std::floor(lap_s / window_s);
    gradient = gmax * std::sqrt((whole * d * window_s + std::min(d * window_s, lap_s - whole * window_s)) / lap_s);
    speed = steady_speed_m_s(world, c.target, direction, gradient);
    if (lap_s * speed >= route_m) break;
  }
  std::printf("lap_bound_bench: %s, %s\n", bench::machine_line().c_str(), scenario_path.c_str());
  std::printf("  shortest route through the %.0f mm acceptance balls %.1f mm; steady speed %.2f mm/s at %.2f mT/m "
              "(%.0f mT/m, duty %.2f over %.0f s); bound %.1f s\n",
              c.acceptance_radius_m * 1e3, route_m * 1e3, speed * 1e3, gradient * 1e3, gmax * 1e3, d, window_s, lap_s);
  const SchemeBound scheme = scheme_bound(world, c.target, direction, c, route_m);
  if (scheme.lap_s > 0.0)
    std::printf("  the loop's scheme (interleaved at duty %.2f, frames only, %.3f s apart): %.2f mm/s on average after a lag "
                "of %.2f s, first command after the first frame, the lap read at a k-space centre: bound %.2f s\n",
                c.duty_cycle, scheme.cycle_s, scheme.mean_speed_m_s * 1e3, scheme.lag_s, scheme.lap_s);
  if (!run_loop) return 0;
  const std::filesystem::path out = std::filesystem::temp_directory_path() / ("mrnav-lap-bound-" + std::to_string(getpid()));
  const std::string cmd = std::string("'") + MRNAV_BINARY + "' simulate '" + scenario_path + "' -q --out '" + out.string() + "' > /dev/null";
  const int rc = std::system(cmd.c_str());
  if (rc != 0 && WEXITSTATUS(rc) != 3) {
    std::fprintf(stderr, "lap_bound_bench: %s failed\n", cmd.c_str());
    return 1;
  }
  std::ifstream run_in(out / "run.json");
  std::stringstream run_text;
  run_text << run_in.rdbuf();
  const json::Json r = json::Json::parse(run_text.str());
  std::filesystem::remove_all(out);
  const double loop_lap_s = r["outcome"]["lap_time_s"].get<double>();
  std::printf("  the loop: %s, lap %.1f s = %.2f x the bound", r["outcome"]["completed"].get<bool>() ? "completed" : "NOT completed",
              loop_lap_s, loop_lap_s / lap_s);
  if (scheme.lap_s > 0.0) std::printf(", %.2f x its scheme's", loop_lap_s / scheme.lap_s);
  std::printf("\n");
  return 0;
}

}  // namespace
}  // namespace mrnav

int main(int argc, char** argv) {
  std::string scenario = std::string(MRNAV_SOURCE_DIR) + "/examples/scenarios/parcours.json";
  bool run_loop = true;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--no-run") run_loop = false;
    else scenario = argv[i];
  }
  return mrnav::run(scenario, run_loop);
}
