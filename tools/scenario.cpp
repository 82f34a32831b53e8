#include "tools/scenario.hpp"

#include "control/scheduler.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace mrnav::tools {
namespace {

[[noreturn]] void invalid(const std::string& where, const std::string& what) {
  throw Error(ErrorCode::kInvalidInput, where + what);
}

ScannerSettings read_scanner(const json::Json& j, const std::string& where) {
  json::ObjectReader r(j, where);
  ScannerSettings s;
  r.optional("b0_T", s.b0_T);
  r.optional("snr", s.snr);
  r.optional("motion_segments", s.motion_segments);
  r.optional("field_grid_mm", s.field_grid_mm);
  r.optional("spins_per_voxel", s.spins_per_voxel);
  r.optional("spins_per_slice", s.spins_per_slice);
  double reconstruction_ms = s.reconstruction_s * 1e3;
  r.optional("reconstruction_ms", reconstruction_ms);
  s.reconstruction_s = reconstruction_ms * 1e-3;
  r.optional("seed", s.seed);
  r.optional("translation_kernel", s.translation_kernel);
  r.finish();
  if (!(s.b0_T > 0.0)) invalid(where, ".b0_T: must be > 0");
  if (!(s.snr >= 0.0)) invalid(where, ".snr: must be >= 0 (0: no noise)");
  if (s.motion_segments < 1 || s.motion_segments > 64) invalid(where, ".motion_segments: must lie in 1..64");
  if (!(s.field_grid_mm >= 0.5 && s.field_grid_mm <= 20.0)) invalid(where, ".field_grid_mm: must lie in [0.5, 20]");
  if (s.spins_per_voxel < 1 || s.spins_per_voxel > 8) invalid(where, ".spins_per_voxel: must lie in 1..8");
  if (s.spins_per_slice < 1 || s.spins_per_slice > 16) invalid(where, ".spins_per_slice: must lie in 1..16");
  if (!(s.reconstruction_s >= 0.0 && s.reconstruction_s < 10.0)) invalid(where, ".reconstruction_ms: must lie in [0, 10000)");
  return s;
}

LocalizerSettings read_localizer(const json::Json& j, const std::string& where) {
  json::ObjectReader r(j, where);
  LocalizerSettings s;
  r.optional("method", s.method);
  r.optional("model", s.model);
  r.optional("calibration_frames", s.calibration_frames);
  r.optional("roi_margin_voxels", s.roi_margin_voxels);
  r.optional("reference_frames", s.reference_frames);
  double match_mm = s.match_radius_m * 1e3;
  r.optional("match_radius_mm", match_mm);
  s.match_radius_m = match_mm * 1e-3;
  r.finish();
  if (s.method != "model" && s.method != "svm") invalid(where, ".method: expected \"model\" or \"svm\"");
  if (s.model.empty()) invalid(where, ".model: expected \"calibrate\", \"builtin\" or a model file");
  if (s.model == "calibrate" && (s.calibration_frames < 4 || s.calibration_frames > 1000))
    invalid(where, ".calibration_frames: must lie in 4..1000");
  if (s.roi_margin_voxels < 0 || s.roi_margin_voxels > 10) invalid(where, ".roi_margin_voxels: must lie in 0..10");
  if (!(s.match_radius_m > 0.0)) invalid(where, ".match_radius_mm: must be > 0");
  if (s.reference_frames > 64) invalid(where, ".reference_frames: must lie in 0..64");
  return s;
}

OutputSettings read_outputs(const json::Json& j, const std::string& where) {
  json::ObjectReader r(j, where);
  OutputSettings s;
  r.optional("frames", s.frames);
  r.optional("dicom", s.dicom);
  r.finish();
  return s;
}

bool inside_box(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double margin) {
  return (p.array() >= lo.array() + margin).all() && (p.array() <= hi.array() - margin).all();
}

// Waypoints must be reachable: inside the container by the target's radius, outside every
// obstacle by it, and (floating capsules) in the surface plane is implied by the dynamics.
void check_waypoints(const Scenario& s, const std::string& where) {
  const sim::World& w = s.world;
  const std::size_t target = s.navigator.target;
  const double r = w.capsules.at(target).radius_m;
  for (std::size_t i = 0; i < s.navigator.waypoints_m.size(); ++i) {
    const Eigen::Vector3d& p = s.navigator.waypoints_m[i];
    const std::string at = where + ".navigator.waypoints_mm[" + std::to_string(i) + "]";
    const Eigen::Vector3d mm = p * 1e3;
    const std::string pos = " (" + std::to_string(mm.x()) + ", " + std::to_string(mm.y()) + ", " + std::to_string(mm.z()) + " mm)";
    if (!inside_box(p, w.container.min_m, w.container.max_m, r))
      throw Error(ErrorCode::kInvalidInput, at + ": outside the phantom" + pos + " (container and capsule radius)");
    for (std::size_t o = 0; o < w.obstacles.size(); ++o)
      if ((w.obstacles[o].nearest_point_m(p) - p).norm() < r)
        throw Error(ErrorCode::kInvalidInput, at + ": inside or touching obstacle " + std::to_string(o) + pos);
    if (!w.capsules[target].floating && p.dot(w.up()) > w.container.water_surface_m - r)
      throw Error(ErrorCode::kInvalidInput, at + ": above the water surface" + pos);
  }
}

// "feedforward_mT_per_m": "gravity": the lobe whose mean force over a cycle holds the target's
// weight less its buoyancy, (m - rho_f V) g = V_m Ms G_mean, with G_mean = G_lobe x (flat top + one
// ramp) / period, the period being the played TR (interleaved) or the cycle (block-wise).
Eigen::Vector3d gravity_feedforward(const sim::World& w, const control::NavigatorConfig& n) {
  const sim::CapsuleBody& c = w.capsules.at(n.target);
  const Eigen::Vector3d weight_N = (c.mass_kg - w.fluid.density_kg_m3 * c.volume_m3()) * w.gravity_m_s2;
  const control::Scheduler scheduler(n.imaging, control::parse_scheduling(n.scheduling), n.duty_cycle, n.limits);
  const control::CycleTiming& t = scheduler.timing();
  const double ramp_s = n.limits.ramp_s();
  const double mean_fraction = scheduler.scheduling() == control::Scheduling::kInterleaved
                                   ? (t.lobe_s - ramp_s) / t.played_tr_s
                                   : (t.propulsion_block_s - ramp_s) / t.cycle_s;
  return -weight_N / (c.magnetic_volume_m3 * c.saturation_A_per_m * mean_fraction);
}

}  // namespace

Scenario read_scenario(const json::Json& j, const std::string& where) {
  if (!j.is_object()) throw Error(ErrorCode::kInvalidInput, where + ": expected a scenario object");
  json::ObjectReader r(j, where);
  Scenario s;
  s.name = "scenario";
  r.optional("name", s.name);
  r.optional("description", s.description);
  s.world = sim::read_world(r.child("world"), where + ".world");
  // The navigator's expected starts default to the world's (the user placed the capsules).
  json::Json nav = r.child("navigator");
  if (nav.is_object() && !nav.contains("expected_start_mm")) {
    json::Json starts = json::Json::array();
    for (const Eigen::Vector3d& p : s.world.start_positions_m) starts.push_back({p.x() * 1e3, p.y() * 1e3, p.z() * 1e3});
    nav["expected_start_mm"] = starts;
  }
  const bool gravity_ff = nav.is_object() && nav.contains("feedforward_mT_per_m") && nav["feedforward_mT_per_m"] == "gravity";
  if (gravity_ff) nav.erase("feedforward_mT_per_m");
  s.navigator = control::read_navigator_config(nav, where + ".navigator");
  if (gravity_ff) {
    s.navigator.feedforward_T_per_m = gravity_feedforward(s.world, s.navigator);
    control::validate_navigator_config(s.navigator, where + ".navigator");  // the limit still applies
  }
  if (r.has("tracking")) {
    s.navigator.tracking = control::read_projection_tracking(r.child("tracking"), where + ".tracking");
    try {  // the projection's lobe against the navigator's duty and slew, named as this file's key
      if (s.navigator.tracking.enabled())
        control::Scheduler(s.navigator.imaging, control::parse_scheduling(s.navigator.scheduling), s.navigator.duty_cycle,
                           s.navigator.limits)
            .projection_timing(s.navigator.tracking.protocol);
    } catch (const Error& e) {
      throw Error(e.code(), where + "." + e.what());
    }
  }
  if (r.has("scanner")) s.scanner = read_scanner(r.child("scanner"), where + ".scanner");
  if (r.has("localizer")) s.localizer = read_localizer(r.child("localizer"), where + ".localizer");
  if (r.has("outputs")) s.outputs = read_outputs(r.child("outputs"), where + ".outputs");
  r.finish();
  if (s.navigator.expected_start_m.size() != s.world.capsules.size())
    invalid(where, ".navigator.expected_start_mm: " + std::to_string(s.navigator.expected_start_m.size()) +
                       " positions for " + std::to_string(s.world.capsules.size()) + " capsules");
  if (s.navigator.target >= s.world.capsules.size())
    invalid(where, ".navigator.target: capsule " + std::to_string(s.navigator.target) + " does not exist (" +
                       std::to_string(s.world.capsules.size()) + " capsules)");
  check_waypoints(s, where);
  sim::check_capsule_can_move(s.world, s.navigator.limits.max_amplitude_T_per_m, where + ".world");
  return s;
}

Scenario read_scenario_file(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw Error(ErrorCode::kInvalidInput, path.string() + ": no such scenario file");
  return read_scenario(json::parse_file(path), path.string());
}

Scenario default_scenario() { return read_scenario(json::parse_text(default_scenario_text(), "built-in parcours"), "built-in parcours"); }

json::Json scenario_to_json(const Scenario& s) {
  return {{"name", s.name},
          {"description", s.description},
          {"world", sim::world_to_json(s.world)},
          {"navigator", control::navigator_config_to_json(s.navigator)},
          {"tracking", control::projection_tracking_to_json(s.navigator.tracking)},
          {"scanner",
           {{"b0_T", s.scanner.b0_T},
            {"snr", s.scanner.snr},
            {"motion_segments", s.scanner.motion_segments},
            {"field_grid_mm", s.scanner.field_grid_mm},
            {"spins_per_voxel", s.scanner.spins_per_voxel},
            {"spins_per_slice", s.scanner.spins_per_slice},
            {"reconstruction_ms", s.scanner.reconstruction_s * 1e3},
            {"seed", s.scanner.seed},
            {"translation_kernel", s.scanner.translation_kernel}}},
          {"localizer",
           {{"method", s.localizer.method},
            {"model", s.localizer.model},
            {"calibration_frames", s.localizer.calibration_frames},
            {"roi_margin_voxels", s.localizer.roi_margin_voxels},
            {"reference_frames", s.localizer.reference_frames},
            {"match_radius_mm", s.localizer.match_radius_m * 1e3}}},
          {"outputs", {{"frames", s.outputs.frames}, {"dicom", s.outputs.dicom}}}};
}

}  // namespace mrnav::tools
