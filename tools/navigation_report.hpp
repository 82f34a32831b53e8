#pragma once
// The outputs of `mrnav simulate` (issue 6): run.json (scenario echo, outcome,
// metrics, realtime factor), trajectory.csv, trajectory.png (top view),
// timeline.png (commands and duty cycle), frames/NNNN.png with the detection
// and track overlaid, dicom/ (the frames as a dynamic series) and report.html.

#include <filesystem>

#include "core/json.hpp"
#include "tools/navigation_run.hpp"
#include "tools/scenario.hpp"

namespace mrnav::tools {

// Outcome and metrics (the "outcome" and "metrics" objects of run.json).
json::Json navigation_metrics(const Scenario& scenario, const NavigationResult& result);

// Writes every output into `folder` (which must exist: the caller stages it).
void write_navigation_outputs(const Scenario& scenario, const NavigationResult& result, const json::Json& metrics,
                              const std::filesystem::path& folder);

}  // namespace mrnav::tools
