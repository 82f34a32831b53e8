#pragma once
// The outputs of `mrnav sweep` made from its runs' records: sweep.csv (one
// row per run), sweep.json (per point: completion rate and the spread of
// every metric), sweep.png (each metric against each swept key; a heat map
// for a two-key grid) and report.html. They hold nothing that depends on
// how the sweep ran (no wall times): -j 1, -j N and MPI give the same files.

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/json.hpp"
#include "runs/sweep_plan.hpp"

namespace mrnav::tools {

// "00042": run 42's folder under DIR/runs/.
std::string sweep_run_name(std::size_t index);

// One run as the tables show it, read from its run.json.
struct SweepRow {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  std::string error;  // not empty: the run failed before it ended (its message)
  bool completed = false;
  int waypoints_reached = 0, waypoints = 0, collisions = 0;
  double lap_s = kNone;  // completed runs only
  double path_error_rms_mm = kNone, localization_error_mean_mm = kNone, localization_error_max_mm = kNone;
  double detection_rate = kNone, simulated_s = kNone;
};

SweepRow sweep_row(const json::Json& run_json);

// The metrics of a point, in table order: name (a sweep.json key, a CSV column) and its value.
struct SweepMetric {
  const char* name;
  const char* label;  // for the plot: "lap (s)"
  double (*value)(const SweepRow&);
};
const std::vector<SweepMetric>& sweep_metrics();

std::string sweep_csv(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows);
json::Json sweep_json(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows);
void write_sweep_png(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows, const std::filesystem::path& file);
std::string sweep_report_html(const runs::SweepPlan& plan, const json::Json& summary);

}  // namespace mrnav::tools
