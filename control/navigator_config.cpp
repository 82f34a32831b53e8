#include "control/navigator_config.hpp"

#include <cmath>
#include <optional>

#include "control/scheduler.hpp"
#include "control/waypoint_follower.hpp"
#include "control/value_checks.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace mrnav::control {
namespace {

using detail::bad_value;
using detail::format_number;
using detail::require_non_negative;
using detail::require_positive;

Eigen::Vector3d vec3(const std::vector<double>& v, const std::string& key, double to_si) {
  if (v.size() != 3) bad_value(key, "expected 3 numbers [x, y, z], got " + std::to_string(v.size()));
  return Eigen::Vector3d(v[0], v[1], v[2]) * to_si;
}

// A lap of the thesis has 8 waypoints; a route of more than this is a mistake.
constexpr std::size_t kMaxPoints = 10000;

std::vector<Eigen::Vector3d> points_mm(json::ObjectReader& r, const std::string& key, const std::string& where) {
  r.array(key, kMaxPoints);
  const auto list = r.required<std::vector<std::vector<double>>>(key);
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < list.size(); ++i)
    out.push_back(vec3(list[i], where + "." + key + "[" + std::to_string(i) + "]", 1e-3));
  return out;
}

json::Json to_mm(const Eigen::Vector3d& p_m) { return {units::m_to_mm(p_m.x()), units::m_to_mm(p_m.y()), units::m_to_mm(p_m.z())}; }

json::Json points_to_mm(const std::vector<Eigen::Vector3d>& points) {
  json::Json a = json::Json::array();
  for (const auto& p : points) a.push_back(to_mm(p));
  return a;
}

mri::ImagingRequest read_imaging(const json::Json& object, const std::string& where) {
  json::ObjectReader r(object, where);
  mri::ImagingRequest req = NavigatorConfig::default_imaging();
  mri::SequenceParams& p = req.params;
  mri::Encoding& e = p.encoding;
  r.optional("sequence", req.sequence);
  std::string plane = mri::plane_name(e.plane);
  r.optional("plane", plane);
  e.plane = mri::parse_plane(plane);
  std::vector<std::size_t> matrix{e.matrix[0], e.matrix[1], e.matrix[2]};
  r.optional("matrix", matrix);
  if (matrix.size() < 2 || matrix.size() > 3) bad_value(where + ".matrix", "expected [read, phase] or [read, phase, partitions]");
  e.matrix = {matrix[0], matrix[1], matrix.size() == 3 ? matrix[2] : 1};
  std::vector<double> fov{units::m_to_mm(e.fov_m[0]), units::m_to_mm(e.fov_m[1]), units::m_to_mm(e.fov_m[2])};
  r.optional("fov_mm", fov);
  e.fov_m = vec3(fov, where + ".fov_mm", 1e-3);
  std::vector<double> center{0.0, 0.0, 0.0};
  r.optional("center_mm", center);
  e.center_m = vec3(center, where + ".center_mm", 1e-3);
  double slice_mm = units::m_to_mm(e.slice_thickness_m), te_ms = units::s_to_ms(p.te_s), tr_ms = units::s_to_ms(p.tr_s);
  double flip_deg = units::rad_to_deg(p.flip_rad);
  r.optional("slice_thickness_mm", slice_mm);
  r.optional("te_ms", te_ms);
  r.optional("tr_ms", tr_ms);
  r.optional("flip_deg", flip_deg);
  r.optional("bandwidth_hz_per_px", p.bandwidth_Hz_per_px);
  r.optional("dummy_scans", p.dummy_scans);
  std::string rf = p.rf_shape == mri::RfShape::kHard ? "hard" : "sinc";
  r.optional("rf", rf);
  if (rf != "sinc" && rf != "hard") bad_value(where + ".rf", "\"" + rf + "\": expected sinc or hard");
  p.rf_shape = rf == "hard" ? mri::RfShape::kHard : mri::RfShape::kSinc;
  double gmax = units::T_per_m_to_mT_per_m(p.limits.max_amplitude_T_per_m);
  r.optional("max_gradient_mT_per_m", gmax);
  r.optional("max_slew_T_per_m_per_s", p.limits.max_slew_T_per_m_per_s);
  r.finish();
  require_positive(slice_mm, where + ".slice_thickness_mm");
  if (!(te_ms >= 0.0)) bad_value(where + ".te_ms", "must be >= 0 (0: the minimum)");
  if (!(tr_ms >= 0.0)) bad_value(where + ".tr_ms", "must be >= 0 (0: the minimum)");
  require_positive(gmax, where + ".max_gradient_mT_per_m");
  e.slice_thickness_m = e.is_3d() ? e.fov_m[2] / static_cast<double>(e.matrix[2]) : units::mm_to_m(slice_mm);
  p.te_s = units::ms_to_s(te_ms);
  p.tr_s = units::ms_to_s(tr_ms);
  p.flip_rad = units::deg_to_rad(flip_deg);
  p.limits.max_amplitude_T_per_m = units::mT_per_m_to_T_per_m(gmax);
  return req;
}

json::Json imaging_to_json(const mri::ImagingRequest& req) {
  const mri::SequenceParams& p = req.params;
  const mri::Encoding& e = p.encoding;
  return {{"sequence", req.sequence},
          {"plane", mri::plane_name(e.plane)},
          {"matrix", {e.matrix[0], e.matrix[1], e.matrix[2]}},
          {"fov_mm", to_mm(e.fov_m)},
          {"center_mm", to_mm(e.center_m)},
          {"slice_thickness_mm", units::m_to_mm(e.slice_thickness_m)},
          {"te_ms", units::s_to_ms(p.te_s)},
          {"tr_ms", units::s_to_ms(p.tr_s)},
          {"flip_deg", units::rad_to_deg(p.flip_rad)},
          {"bandwidth_hz_per_px", p.bandwidth_Hz_per_px},
          {"dummy_scans", p.dummy_scans},
          {"rf", p.rf_shape == mri::RfShape::kHard ? "hard" : "sinc"},
          {"max_gradient_mT_per_m", units::T_per_m_to_mT_per_m(p.limits.max_amplitude_T_per_m)},
          {"max_slew_T_per_m_per_s", p.limits.max_slew_T_per_m_per_s}};
}

std::array<bool, 3> parse_axes(const std::vector<std::string>& names, const std::string& key) {
  std::array<bool, 3> axes{false, false, false};
  for (const std::string& n : names) {
    if (n != "x" && n != "y" && n != "z") bad_value(key, "\"" + n + "\": expected axis names x, y, z");
    axes[static_cast<std::size_t>(n[0] - 'x')] = true;
  }
  return axes;
}

}  // namespace

mri::ImagingRequest read_imaging_request(const json::Json& object, const std::string& where) { return read_imaging(object, where); }
json::Json imaging_request_to_json(const mri::ImagingRequest& request) { return imaging_to_json(request); }

mri::ImagingRequest NavigatorConfig::default_imaging() {
  mri::ImagingRequest r;
  r.sequence = "gre";
  mri::Encoding& e = r.params.encoding;
  e.plane = mri::Plane::kCoronal;
  e.matrix = {64, 64, 1};
  e.fov_m = {0.3, 0.3, 0.01};
  e.slice_thickness_m = 0.01;
  r.params.flip_rad = units::deg_to_rad(15.0);
  return r;
}

void validate_navigator_config(const NavigatorConfig& c, const std::string& where) {
  const std::string w = where + ".";
  parse_scheduling(c.scheduling);
  if (!(c.duty_cycle > 0.0 && c.duty_cycle < 1.0)) bad_value(w + "duty_cycle", format_number(c.duty_cycle) + " must be in (0, 1)");
  require_positive(c.limits.max_amplitude_T_per_m, w + "limits.max_gradient_mT_per_m");
  require_positive(c.limits.max_slew_T_per_m_per_s, w + "limits.max_slew_T_per_m_per_s");
  require_positive(c.limits.max_duty_cycle, w + "limits.max_duty_cycle");
  if (c.limits.max_duty_cycle > 1.0) bad_value(w + "limits.max_duty_cycle", format_number(c.limits.max_duty_cycle) + " exceeds 1");
  require_positive(c.limits.duty_window_s, w + "limits.duty_window_s");
  for (const auto& [value, key] : {std::pair{c.gains.kp_T_per_m_per_m, "kp_mT_per_m_per_mm"},
                                   std::pair{c.gains.ki_T_per_m_per_m_s, "ki_mT_per_m_per_mm_s"}})
    require_non_negative(value, w + "gains." + key);
  if (c.gains.kp_T_per_m_per_m == 0.0 && c.gains.ki_T_per_m_per_m_s == 0.0)
    bad_value(w + "gains.kp_mT_per_m_per_mm", "kp and ki are both zero (no control)");
  if (!c.controlled_axes[0] && !c.controlled_axes[1] && !c.controlled_axes[2])
    bad_value(w + "controlled_axes", "at least one of x, y, z");
  if (!c.feedforward_T_per_m.allFinite()) bad_value(w + "feedforward_mT_per_m", "must be finite");
  if (c.feedforward_T_per_m.norm() > c.limits.max_amplitude_T_per_m)
    bad_value(w + "feedforward_mT_per_m", "exceeds limits.max_gradient_mT_per_m: nothing would be left to steer with");
  if (c.waypoints_m.empty()) bad_value(w + "waypoints_mm", "at least one waypoint is needed");
  for (std::size_t i = 0; i < c.waypoints_m.size(); ++i)
    if (!c.waypoints_m[i].allFinite()) bad_value(w + "waypoints_mm[" + std::to_string(i) + "]", "must be finite");
  require_positive(c.acceptance_radius_m, w + "acceptance_radius_mm");
  try {
    parse_waypoint_passing(c.waypoint_passing);
  } catch (const Error& e) {
    throw Error(e.code(), w + std::string(e.what()));
  }
  if (c.expected_start_m.empty()) bad_value(w + "expected_start_mm", "one position per capsule is needed");
  if (c.target >= c.expected_start_m.size())
    bad_value(w + "target", std::to_string(c.target) + " has no entry in expected_start_mm (" +
                          std::to_string(c.expected_start_m.size()) + " capsules)");
  require_positive(c.max_time_s, w + "max_time_s");
  const TrackerOptions& t = c.tracker;
  require_positive(t.accel_sigma_m_per_s2_per_rtHz, w + "tracker.accel_sigma_mm_per_s2_per_rtHz");
  for (int a = 0; a < 3; ++a) require_positive(t.measurement_sigma_m[a], w + "tracker.measurement_sigma_mm");
  require_positive(t.initial_velocity_sigma_m_per_s, w + "tracker.initial_velocity_sigma_mm_per_s");
  require_positive(t.gate_chi2, w + "tracker.gate_chi2");
  if (t.lost_after_misses == 0) bad_value(w + "tracker.lost_after_misses", "must be at least 1");
  require_positive(t.reacquire_radius_m, w + "tracker.reacquire_radius_mm");
  require_non_negative(c.watchdog.late_tolerance_s, w + "watchdog.late_tolerance_ms");
  std::optional<Scheduler> scheduler;
  try {  // contradictions between the limits and the timing (a lobe shorter than its ramps), bad imaging
    scheduler.emplace(c.imaging, parse_scheduling(c.scheduling), c.duty_cycle, c.limits);
  } catch (const Error& e) {
    throw Error(e.code(), w + std::string(e.what()));
  }
  // Named as the scenario's top-level "tracking" object (tools/scenario.cpp checks it with its file's name first).
  validate_projection_tracking(c.tracking, "tracking");
  if (c.tracking.enabled()) scheduler->projection_timing(c.tracking.protocol);
}

NavigatorConfig read_navigator_config(const json::Json& object, const std::string& where) {
  json::ObjectReader r(object, where);
  NavigatorConfig c;
  if (r.has("imaging")) c.imaging = read_imaging(r.child("imaging"), r.child_where("imaging"));
  r.optional("scheduling", c.scheduling);
  r.optional("duty_cycle", c.duty_cycle);
  if (r.has("limits")) {
    json::ObjectReader l(r.child("limits"), r.child_where("limits"));
    double gmax = units::T_per_m_to_mT_per_m(c.limits.max_amplitude_T_per_m);
    l.optional("max_gradient_mT_per_m", gmax);
    c.limits.max_amplitude_T_per_m = units::mT_per_m_to_T_per_m(gmax);
    l.optional("max_slew_T_per_m_per_s", c.limits.max_slew_T_per_m_per_s);
    l.optional("max_duty_cycle", c.limits.max_duty_cycle);
    l.optional("duty_window_s", c.limits.duty_window_s);
    l.finish();
  }
  if (r.has("gains")) {
    // mT/m per mm is T/m per m: the numbers carry over unchanged.
    json::ObjectReader g(r.child("gains"), r.child_where("gains"));
    g.optional("kp_mT_per_m_per_mm", c.gains.kp_T_per_m_per_m);
    g.optional("ki_mT_per_m_per_mm_s", c.gains.ki_T_per_m_per_m_s);
    g.finish();
  }
  if (r.has("controlled_axes"))
    c.controlled_axes = parse_axes(r.required<std::vector<std::string>>("controlled_axes"), where + ".controlled_axes");
  if (r.has("feedforward_mT_per_m"))
    c.feedforward_T_per_m = vec3(r.required<std::vector<double>>("feedforward_mT_per_m"), where + ".feedforward_mT_per_m", 1e-3);
  c.waypoints_m = points_mm(r, "waypoints_mm", where);
  double radius_mm = units::m_to_mm(c.acceptance_radius_m);
  r.optional("acceptance_radius_mm", radius_mm);
  c.acceptance_radius_m = units::mm_to_m(radius_mm);
  r.optional("loop_back_to_start", c.loop_back_to_start);
  r.optional("waypoint_passing", c.waypoint_passing);
  if (r.has("tracker")) {
    json::ObjectReader t(r.child("tracker"), r.child_where("tracker"));
    TrackerOptions& o = c.tracker;
    double accel = units::m_to_mm(o.accel_sigma_m_per_s2_per_rtHz), v0 = units::m_to_mm(o.initial_velocity_sigma_m_per_s);
    double reacquire = units::m_to_mm(o.reacquire_radius_m);
    t.optional("accel_sigma_mm_per_s2_per_rtHz", accel);
    t.optional("initial_velocity_sigma_mm_per_s", v0);
    t.optional("reacquire_radius_mm", reacquire);
    t.optional("gate_chi2", o.gate_chi2);
    t.optional("lost_after_misses", o.lost_after_misses);
    if (t.has("measurement_sigma_mm")) {
      const json::Json& s = t.child("measurement_sigma_mm");
      o.measurement_sigma_m = s.is_number() ? Eigen::Vector3d::Constant(units::mm_to_m(s.get<double>()))
                                            : vec3(t.required<std::vector<double>>("measurement_sigma_mm"),
                                                   t.child_where("measurement_sigma_mm"), 1e-3);
    }
    t.finish();
    o.accel_sigma_m_per_s2_per_rtHz = units::mm_to_m(accel);
    o.initial_velocity_sigma_m_per_s = units::mm_to_m(v0);
    o.reacquire_radius_m = units::mm_to_m(reacquire);
  }
  if (r.has("watchdog")) {
    json::ObjectReader d(r.child("watchdog"), r.child_where("watchdog"));
    double late_ms = units::s_to_ms(c.watchdog.late_tolerance_s);
    d.optional("late_tolerance_ms", late_ms);
    c.watchdog.late_tolerance_s = units::ms_to_s(late_ms);
    d.finish();
  }
  c.expected_start_m = points_mm(r, "expected_start_mm", where);
  r.optional("target", c.target);
  r.optional("max_time_s", c.max_time_s);
  r.finish();
  validate_navigator_config(c, where);
  return c;
}

json::Json navigator_config_to_json(const NavigatorConfig& c) {
  json::Json axes = json::Json::array();
  for (std::size_t a = 0; a < 3; ++a)
    if (c.controlled_axes[a]) axes.push_back(std::string(1, static_cast<char>('x' + a)));
  const TrackerOptions& t = c.tracker;
  return {{"imaging", imaging_to_json(c.imaging)},
          {"scheduling", c.scheduling},
          {"duty_cycle", c.duty_cycle},
          {"limits",
           {{"max_gradient_mT_per_m", units::T_per_m_to_mT_per_m(c.limits.max_amplitude_T_per_m)},
            {"max_slew_T_per_m_per_s", c.limits.max_slew_T_per_m_per_s},
            {"max_duty_cycle", c.limits.max_duty_cycle},
            {"duty_window_s", c.limits.duty_window_s}}},
          {"gains", {{"kp_mT_per_m_per_mm", c.gains.kp_T_per_m_per_m}, {"ki_mT_per_m_per_mm_s", c.gains.ki_T_per_m_per_m_s}}},
          {"controlled_axes", axes},
          {"feedforward_mT_per_m",
           {units::T_per_m_to_mT_per_m(c.feedforward_T_per_m.x()), units::T_per_m_to_mT_per_m(c.feedforward_T_per_m.y()),
            units::T_per_m_to_mT_per_m(c.feedforward_T_per_m.z())}},
          {"waypoints_mm", points_to_mm(c.waypoints_m)},
          {"acceptance_radius_mm", units::m_to_mm(c.acceptance_radius_m)},
          {"loop_back_to_start", c.loop_back_to_start},
          {"waypoint_passing", c.waypoint_passing},
          {"tracker",
           {{"accel_sigma_mm_per_s2_per_rtHz", units::m_to_mm(t.accel_sigma_m_per_s2_per_rtHz)},
            {"measurement_sigma_mm", to_mm(t.measurement_sigma_m)},
            {"initial_velocity_sigma_mm_per_s", units::m_to_mm(t.initial_velocity_sigma_m_per_s)},
            {"gate_chi2", t.gate_chi2},
            {"lost_after_misses", t.lost_after_misses},
            {"reacquire_radius_mm", units::m_to_mm(t.reacquire_radius_m)}}},
          {"watchdog", {{"late_tolerance_ms", units::s_to_ms(c.watchdog.late_tolerance_s)}}},
          {"expected_start_mm", points_to_mm(c.expected_start_m)},
          {"target", c.target},
          {"max_time_s", c.max_time_s}};
}

}  // namespace mrnav::control
