// mrnav navigate: the loop of `mrnav simulate` driven through a
// network scanner (igtl://HOST:PORT: a scanner bridge or `mrnav scanner-emulator`)
// with the same outputs. The localiser is set up on a local model of the
// scenario's world (the same calibration as simulate); the ground truth of the
// outputs is what the scanner publishes on GroundTruth (the emulator does).
// Adds network.json: link events, frame round trips, the watchdog's events, the scan plane.
// --follow-plane: slice following, PLANE_0 re-centred on the capsule before every ACQUIRE.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <optional>

#include "control/frame_allocator.hpp"
#include "control/igtl_connection.hpp"
#include "control/igtl_plane.hpp"
#include "control/igtl_scanner.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "core/staged_output.hpp"
#include "tools/commands.hpp"
#include "tools/navigation_report.hpp"
#include "tools/navigation_run.hpp"
#include "tools/scenario.hpp"
#include "tools/stop_signal.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct NavigateOptions {
  std::string scanner;
  fs::path scenario;
  fs::path out = "mrnav-navigate";
  double max_time_s = 0.0;
  double connect_timeout_s = 1.0, reply_timeout_s = 5.0;
  bool quiet = false;
  bool follow_plane = false;
  double follow_recentre_mm = -1.0;  // < 0: a quarter of the field of view
  double reconnect_budget_s = 10.0;
};

// The frames' plane centres as they arrived (the voxel n/2 of every axis: the centre a PLANE_n
// TRANSFORM names), for network.json.
class FrameGeometryLog : public mri::Scanner {
 public:
  explicit FrameGeometryLog(mri::Scanner& inner) : inner_(inner) {}
  mri::AcquiredFrame acquire(const mri::ImagingRequest& request) override {
    mri::AcquiredFrame f = inner_.acquire(request);
    const VolumeGeometry& g = f.image.geometry();
    Eigen::Vector3d c = g.origin_m;
    for (int a = 0; a < 3; ++a) c += static_cast<double>(g.dims[static_cast<std::size_t>(a)] / 2) * g.spacing_m[a] * g.direction.col(a);
    centers_mm.push_back({c.x() * 1e3, c.y() * 1e3, c.z() * 1e3});
    return f;
  }
  void apply(const mri::GradientWaveform& w) override { inner_.apply(w); }
  bool plays_projections() const override { return inner_.plays_projections(); }
  mri::AcquiredProjection acquire_projection(const mri::ProjectionRequest& r) override { return inner_.acquire_projection(r); }
  double time_s() const override { return inner_.time_s(); }
  std::string gone() const override {
    // SIGTERM/SIGINT while the loop runs: it ends after the cycle, and the outputs are written.
    if (stop_signal() != 0) return std::string("interrupted by ") + stop_signal_name();
    return inner_.gone();
  }
  json::Json centers_mm = json::Json::array();

 private:
  mri::Scanner& inner_;
};

json::Json stats_of(std::vector<double> v) {
  if (v.empty()) return {{"count", 0}};
  std::sort(v.begin(), v.end());
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return {{"count", v.size()}, {"mean_ms", mean * 1e3}, {"median_ms", v[v.size() / 2] * 1e3},
          {"p95_ms", v[std::min(v.size() - 1, v.size() * 95 / 100)] * 1e3}, {"max_ms", v.back() * 1e3}};
}

int run_navigate(const NavigateOptions& given) {
  NavigateOptions o = given;
  o.quiet = o.quiet || mrnav::Progress::silenced();  // `mrnav -q navigate` as `mrnav navigate -q`
  const auto [host, port] = control::igtl::parse_igtl_url(o.scanner, "--scanner");
  if (!std::isfinite(o.follow_recentre_mm)) throw Error(ErrorCode::kInvalidInput, "--follow-recentre-mm: not a number");
  control::keep_frame_buffers_on_heap();  // frames reuse heap pages instead of faulting in fresh ones
  Scenario s = o.scenario.empty() ? default_scenario() : read_scenario_file(o.scenario);
  if (o.max_time_s > 0.0) s.navigator.max_time_s = o.max_time_s;
  StagedPath staged(o.out, StagedPath::Kind::kDirectory);

  const auto wall0 = std::chrono::steady_clock::now();
  if (!o.quiet) std::fprintf(stderr, "navigate %s: calibrating the localiser on a model of the world\n", s.name.c_str());
  const std::unique_ptr<sim::SimulatedScanner> model = make_simulated_scanner(s);
  const NavigationLocalizer localizer(s, *model);
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() - localizer.calibration_wall_s();

  control::igtl::IgtlScannerOptions io;
  io.host = host;
  io.port = port;
  io.connect_timeout_s = o.connect_timeout_s;
  io.reply_timeout_s = o.reply_timeout_s;
  io.reconnect_budget_s = o.reconnect_budget_s;
  control::igtl::IgtlScanner scanner(io, s.navigator.imaging);
  scanner.send_duty_cycle(s.navigator.duty_cycle);
  if (!o.quiet) std::fprintf(stderr, "navigate %s: connected to %s:%d\n", s.name.c_str(), host.c_str(), port);

  // Slice following (--follow-plane): PLANE_0 before every ACQUIRE, re-centred on the target's estimate.
  std::optional<control::igtl::PlaneFollower> follower;
  if (o.follow_plane) {
    follower.emplace(s.navigator.imaging.params.encoding, o.follow_recentre_mm * 1e-3);
    scanner.set_scan_plane(follower->plane());
  }
  FrameGeometryLog logged(scanner);

  const bool tty = isatty(STDERR_FILENO) != 0;
  double next_line_s = 0.0;
  std::vector<Eigen::Vector3d> previous;
  auto progress = [&](const control::CycleRecord& c, const FrameRecord&) {
    std::vector<Eigen::Vector3d> estimates;
    for (const control::Track& t : c.tracks) estimates.push_back(t.position_m());
    scanner.publish(estimates, previous);
    previous = estimates;
    if (follower) {
      const std::size_t target = s.navigator.target;
      // Where the target will be at the next frame's k-space centre, about one cycle on (a capsule
      // at 25 mm/s moves a few voxels per cycle).
      if (target < c.tracks.size() && c.tracks[target].status != control::TrackStatus::kLost) {
        const control::Track& t = c.tracks[target];
        follower->update(t.position_m() + t.velocity_m_per_s() * (c.end_s - c.start_s));
      } else {
        follower->reset();
      }
      scanner.set_scan_plane(follower->plane());
    }
    if (o.quiet || (!tty && c.end_s < next_line_s)) return;
    next_line_s = c.end_s + 10.0;
    std::fprintf(stderr, "%snavigate %s: t %.1f s, waypoint %zu%s", tty ? "\r" : "", s.name.c_str(), c.end_s, c.waypoint_index, tty ? "   " : "\n");
  };
  catch_stop_signals();
  NavigationResult result = run_navigation_on(s, logged, localizer, [&] { return scanner.ground_truth(); },
                                               s.outputs.frames || s.outputs.dicom, progress,
                                               [&] { return scanner.projection_ground_truth(); });
  restore_stop_signals();
  if (tty && !o.quiet) std::fprintf(stderr, "\n");
  if (stop_signal() != 0) result.run.ended_by = "interrupted";
  if (result.run.ended_by != "completed" && result.run.ended_by != "max_time_s") {
    std::fprintf(stderr, "mrnav: navigate: the run ended: %s; writing the outputs up to then\n", result.run.events.back().detail.c_str());
  }
  const json::Json summary = scanner.stop();
  result.wall.setup_s = setup_s;
  result.wall.calibration_s = localizer.calibration_wall_s();
  // What only the scanner knows; absent from a scanner that is not the emulator.
  if (summary.contains("history"))
    for (const json::Json& h : summary["history"]) {
      std::vector<Eigen::Vector3d> p;
      for (const json::Json& v : h["p_m"]) p.emplace_back(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
      result.history.emplace_back(h["t_s"].get<double>(), std::move(p));
    }
  result.collisions = summary.value("collisions", std::size_t{0});
  result.wall.imaging_s = summary.value("imaging_wall_s", 0.0);
  result.wall.dynamics_s = summary.value("dynamics_wall_s", 0.0);
  // Frames without ground truth (a real scanner): the report's truth columns are unknown, not zero.
  const Eigen::Vector3d unknown = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  for (FrameRecord& f : result.frames)
    if (f.truth_m.size() < s.world.capsules.size()) f.truth_m.resize(s.world.capsules.size(), unknown);

  const json::Json metrics = navigation_metrics(s, result);
  write_navigation_outputs(s, result, metrics, staged.staging());
  json::Json links = json::Json::array();
  for (const control::igtl::LinkEvent& e : scanner.link_events()) links.push_back({{"time_s", e.time_s}, {"kind", e.kind}, {"detail", e.detail}});
  json::Json watchdog = json::Json::array();
  for (const control::Event& e : result.run.events) watchdog.push_back({{"time_s", e.time_s}, {"kind", e.kind}, {"detail", e.detail}});
  std::vector<double> acquire_s, localize_s;
  for (const control::CycleRecord& c : result.run.cycles) acquire_s.push_back(c.wall.acquire_s), localize_s.push_back(c.wall.localize_s);
  const json::Json network = {{"scanner", o.scanner},
                              {"outcome", result.run.ended_by},
                              {"frame_round_trip", stats_of(scanner.frame_round_trip_s())},
                              {"stage_wall", {{"acquire", stats_of(acquire_s)}, {"localize", stats_of(localize_s)}}},
                              {"link_events", links},
                              {"watchdog_events", watchdog},
                              {"scan_plane",
                               {{"follow", o.follow_plane},
                                {"recentre_mm", follower ? json::Json(o.follow_recentre_mm < 0.0 ? -1.0 : o.follow_recentre_mm) : json::Json(nullptr)},
                                {"planes_sent", scanner.planes_sent()},
                                {"recentres", follower ? follower->recentres() : 0},
                                {"localizer_geometries", localizer.moved_geometries()},
                                {"frame_centers_mm", logged.centers_mm}}}};
  std::ofstream(staged.staging() / "network.json") << network.dump(2) << "\n";
  staged.commit();

  const json::Json& out = metrics.at("outcome");
  const json::Json& m = metrics.at("metrics");
  std::printf("%s via %s: %s, %d/%d waypoints, %s, path error RMS %.1f mm, localisation error mean %.1f mm, "
              "%zu watchdog events, %zu link events, frame round trip median %.1f ms; wrote %s/{run.json,network.json,...}\n",
              s.name.c_str(), o.scanner.c_str(), out.at("completed").get<bool>() ? "completed" : "NOT completed",
              out.at("waypoints_reached").get<int>(), out.at("waypoints").get<int>(), lap_summary(s, out).c_str(),
              m["path_error_mm"]["rms"].is_number() ? m["path_error_mm"]["rms"].get<double>() : -1.0,
              m["localization_error_mm"]["mean"].is_number() ? m["localization_error_mm"]["mean"].get<double>() : -1.0,
              watchdog.size(), links.size(), network["frame_round_trip"].value("median_ms", 0.0), o.out.string().c_str());
  if (!out.at("completed").get<bool>()) return kExitNotCompleted;
  return 0;
}

}  // namespace

void add_navigate_command(CLI::App& app) {
  auto o = std::make_shared<NavigateOptions>();
  CLI::App* cmd = app.add_subcommand("navigate", "the closed loop of `simulate` against a network scanner (OpenIGTLink), same outputs "
                                                 "plus network.json");
  cmd->footer("Exit status: 0 the route was completed; 3 the run stopped before (max_time_s, a lost scanner, SIGTERM), its outputs written; "
              "2 bad input; 1 failure.");
  cmd->add_option("--scanner", o->scanner, "igtl://HOST:PORT (a scanner bridge or `mrnav scanner-emulator`)")->required();
  cmd->add_option("scenario,--scenario", o->scenario, "scenario JSON (default: the thesis parcours)");
  cmd->add_option("--out", o->out, "output folder")->default_val("mrnav-navigate");
  cmd->add_option("--max-time-s", o->max_time_s, "stop after this much scanner time (overrides navigator.max_time_s)");
  cmd->add_option("--connect-timeout-s", o->connect_timeout_s, "per connection attempt")->default_val(1.0);
  cmd->add_option("--reply-timeout-s", o->reply_timeout_s, "a frame or acknowledgement must arrive within this")->default_val(5.0);
  cmd->add_option("--reconnect-budget-s", o->reconnect_budget_s,
                  "a scanner that cannot be reached for this long (wall seconds) is lost: the run ends, its outputs are written, exit 3")
      ->default_val(10.0)
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
  CLI::Option* follow = cmd->add_flag("--follow-plane", o->follow_plane, "slice following: send PLANE_0 (the prescribed plane re-centred on the capsule "
                                                   "estimate along the encoded axes) before every ACQUIRE");
  cmd->add_option("--follow-recentre-mm", o->follow_recentre_mm, "with --follow-plane: re-centre when the estimate is this far from the "
                                                                 "plane's centre along an axis (default: a quarter of the field of view; "
                                                                 "0: before every frame)")
      ->needs(follow);
  cmd->callback([o] {
    if (const int rc = run_navigate(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
