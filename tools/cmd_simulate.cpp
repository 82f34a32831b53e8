// mrnav simulate: the main job - a capsule navigated through a
// phantom by the scanner's gradients, imaged and localised every cycle, all
// simulated; with no scenario the thesis parcours.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "core/staged_output.hpp"
#include "tools/commands.hpp"
#include "tools/navigation_report.hpp"
#include "tools/navigation_run.hpp"
#include "tools/scenario.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

// What a folder holds, as "{a,b/,c}": the outputs as written (frames/ and dicom/ only when they were).
std::string listing(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder))
    names.push_back(e.path().filename().string() + (e.is_directory() ? "/" : ""));
  std::sort(names.begin(), names.end());
  std::string out = "{";
  for (const std::string& n : names) out += (out.size() > 1 ? "," : "") + n;
  return out + "}";
}

struct SimulateOptions {
  fs::path scenario;  // empty: the built-in parcours
  fs::path out = "mrnav-simulate";
  bool print_default = false;
  bool quiet = false;
  double max_time_s = 0.0;  // > 0: overrides the scenario's
};

int run_simulate(const SimulateOptions& given) {
  SimulateOptions o = given;
  o.quiet = o.quiet || mrnav::Progress::silenced();  // `mrnav -q simulate` as `mrnav simulate -q`
  if (o.print_default) {
    std::cout << default_scenario_text();
    return 0;
  }
  Scenario s = o.scenario.empty() ? default_scenario() : read_scenario_file(o.scenario);
  if (o.max_time_s > 0.0) s.navigator.max_time_s = o.max_time_s;
  StagedPath staged(o.out, StagedPath::Kind::kDirectory);  // nothing is written half

  // Progress on stderr: rewritten in place on a terminal, a line every 10 s of scanner time otherwise.
  const bool tty = isatty(STDERR_FILENO) != 0;
  const auto wall0 = std::chrono::steady_clock::now();
  double next_line_s = 0.0;
  const std::size_t waypoints = s.navigator.waypoints_m.size() + (s.navigator.loop_back_to_start ? 1 : 0);
  auto progress = [&](const control::CycleRecord& c, const FrameRecord&) {
    if (o.quiet || (!tty && c.end_s < next_line_s)) return;
    next_line_s = c.end_s + 10.0;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::fprintf(stderr, "%ssimulate %s: t %.1f s, waypoint %zu/%zu, realtime x%.1f%s", tty ? "\r" : "", s.name.c_str(),
                 c.end_s, std::min(c.waypoint_index, waypoints), waypoints, wall > 0 ? c.end_s / wall : 0.0,
                 tty ? "   " : "\n");
  };
  if (!o.quiet) std::fprintf(stderr, "simulate %s: setting up the scanner and calibrating the localiser\n", s.name.c_str());
  const NavigationResult result = run_navigation(s, s.outputs.frames || s.outputs.dicom, progress);
  if (tty && !o.quiet) std::fprintf(stderr, "\n");
  const json::Json metrics = navigation_metrics(s, result);
  write_navigation_outputs(s, result, metrics, staged.staging());
  staged.commit();

  const json::Json& out = metrics.at("outcome");
  const json::Json& m = metrics.at("metrics");
  std::printf("%s: %s, %d/%d waypoints, %s, path error RMS %.1f mm, localisation error mean %.1f mm, "
              "detection rate %.0f %%, %d collisions, realtime factor %.1f; wrote %s/%s\n",
              s.name.c_str(), out.at("completed").get<bool>() ? "completed" : "NOT completed", out.at("waypoints_reached").get<int>(),
              out.at("waypoints").get<int>(), lap_summary(s, out).c_str(), m["path_error_mm"]["rms"].get<double>(),
              m["localization_error_mm"]["mean"].get<double>(), 100.0 * m["detection_rate"].get<double>(),
              out.at("collisions").get<int>(), metrics.at("realtime_factor").get<double>(), o.out.string().c_str(),
              listing(o.out).c_str());
  if (!out.at("completed").get<bool>()) return kExitNotCompleted;
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", "the main job: simulate a closed-loop capsule navigation (dynamics, MRI frames, "
                                                 "localisation, tracking, PI control, interleaved propulsion); no scenario: the thesis parcours");
  cmd->footer("Exit status: 0 the route was completed; 3 the run stopped before (max_time_s), its outputs written; "
              "2 bad input; 1 failure.");
  cmd->add_option("scenario,--scenario", o->scenario, "scenario JSON (see --print-default-scenario and examples/scenarios/)");
  cmd->add_option("--out", o->out, "output folder: run.json, trajectory.csv, trajectory.png, timeline.png, frames/, dicom/, report.html")
      ->default_val("mrnav-simulate");
  cmd->add_option("--max-time-s", o->max_time_s, "stop after this much scanner time (overrides navigator.max_time_s)");
  cmd->add_flag("--print-default-scenario", o->print_default, "print the built-in parcours scenario and exit");
  cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
  cmd->callback([o] {
    if (const int rc = run_simulate(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
