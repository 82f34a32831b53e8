#pragma once
// The outputs of `mrnav simulate`: run.json (scenario echo, outcome,
// metrics, realtime factor), trajectory.csv, trajectory.png (top view),
// timeline.png (commands and duty cycle), frames/NNNN.png with the detection
// and track overlaid, dicom/ (the frames as a dynamic series) and report.html.

#include <filesystem>
#include <string>

#include "core/json.hpp"
#include "tools/navigation_run.hpp"
#include "tools/scenario.hpp"

namespace mrnav::tools {

// Outcome and metrics (the "outcome" and "metrics" objects of run.json).
json::Json navigation_metrics(const Scenario& scenario, const NavigationResult& result);

// "lap 31.4 s (thesis: 37 s)" for a completed run (the thesis' figure for the parcours only),
// "no lap (stopped at 5.0 s)" otherwise: from run.json's "outcome".
std::string lap_summary(const Scenario& scenario, const json::Json& outcome);

// Exit status of simulate/navigate for a run that ended: 0 when it completed the route, 3 when
// it stopped first (max_time_s, a lost scanner); its outputs are written either way.
inline constexpr int kExitNotCompleted = 3;

// Writes every output into `folder` (which must exist: the caller stages it); `extra`'s keys are
// added to run.json's top level (a sweep's "sweep").
void write_navigation_outputs(const Scenario& scenario, const NavigationResult& result, const json::Json& metrics,
                              const std::filesystem::path& folder, const json::Json& extra = json::Json::object());

// The record alone, for runs that are many (a sweep): run.json's object (metrics, the scenario
// echo, the projections; outputs: trajectory.csv) and its writing with trajectory.csv.
json::Json navigation_record(const Scenario& scenario, const NavigationResult& result, const json::Json& metrics);
void write_navigation_record(const Scenario& scenario, const NavigationResult& result, const json::Json& run,
                             const std::filesystem::path& folder);

}  // namespace mrnav::tools
