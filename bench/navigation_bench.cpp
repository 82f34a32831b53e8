// The main job's speed (issue 6): `mrnav simulate` on the built-in thesis
// parcours, run as a user runs it, several times. Prints the realtime factor
// (scanner time / wall time of set-up, localiser calibration and the loop;
// target >= 10 with a frame imaged and localised every cycle), and the lap
// time, path error and localisation error beside the thesis' 37 s lap (its
// peer: the real scanner of thesis 6.3.4 ran in real time, factor 1), the position update rate
// (frames and used projections per second) and, with projection tracking, the projections' figures.
//
// usage: navigation_bench [RUNS=3] [SCENARIO.json]

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/machine_line.hpp"

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  const std::string scenario = argc > 2 ? std::string(" '") + argv[2] + "'" : "";
  const std::filesystem::path out = std::filesystem::temp_directory_path() / ("mrnav-navigation-bench-" + std::to_string(getpid()));
  const std::string machine_line = mrnav::bench::machine_line();  // the load before the runs add theirs
  std::vector<double> factor, lap, path_rms, loc_mean, loop_s, imaging_s, calibration_s, rate, estimate_mean, projection_mean;
  std::size_t projections = 0, projections_used = 0;
  bool completed = true;
  for (int r = 0; r < runs; ++r) {
    std::filesystem::remove_all(out);
    const std::string cmd = std::string("'") + MRNAV_BINARY + "' simulate" + scenario + " -q --out '" + out.string() + "' > /dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "navigation_bench: %s failed\n", cmd.c_str());
      return 1;
    }
    std::ifstream in(out / "run.json");
    const nlohmann::json run = nlohmann::json::parse(in);
    completed = completed && run["outcome"]["completed"].get<bool>();
    factor.push_back(run["realtime_factor"].get<double>());
    lap.push_back(run["outcome"]["lap_time_s"].get<double>());
    path_rms.push_back(run["metrics"]["path_error_mm"]["rms"].get<double>());
    loc_mean.push_back(run["metrics"]["localization_error_mm"]["mean"].get<double>());
    loop_s.push_back(run["wall_s"]["loop"].get<double>());
    imaging_s.push_back(run["wall_s"]["imaging"].get<double>());
    calibration_s.push_back(run["wall_s"]["localizer_calibration"].get<double>());
    const nlohmann::json& m = run["metrics"];
    rate.push_back(m["update_rate_hz"].get<double>());
    estimate_mean.push_back(m["estimate_error_mm"]["mean"].get<double>());
    projection_mean.push_back(m["projection_error_mm"]["mean"].get<double>());
    projections += m["measurements"]["projection"].get<std::size_t>();
    projections_used += m["measurements"]["projection_used"].get<std::size_t>();
  }
  std::filesystem::remove_all(out);
  std::printf("navigation_bench: %s, %s, %d runs (medians)\n", machine_line.c_str(), scenario.empty() ? "built-in parcours" : scenario.c_str() + 1, runs);
  std::printf("  realtime factor %.1f (target >= 10; the thesis' scanner: 1); wall: calibration %.2f s, loop %.2f s (imaging %.2f s)\n",
              median(factor), median(calibration_s), median(loop_s), median(imaging_s));
  std::printf("  lap %.1f s vs thesis 37 s (ratio %.2f), %s; path error RMS %.1f mm; localisation error mean %.1f mm\n",
              median(lap), median(lap) / 37.0, completed ? "every run completed" : "NOT every run completed", median(path_rms),
              median(loc_mean));
  std::printf("  update rate %.1f Hz (target >= 10); Kalman estimate error mean %.1f mm", median(rate), median(estimate_mean));
  if (projections > 0)
    std::printf("; projections: %zu played, %zu used, fit error along the axis mean %.1f mm", projections, projections_used,
                median(projection_mean));
  std::printf("\n");
  return completed ? 0 : 1;
}
