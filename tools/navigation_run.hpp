#pragma once
// One simulated navigation run, wired (ARCHITECTURE.md: tools wires control to
// sim): the simulated scanner of the scenario's world, the capsule localiser
// (calibrated on frames of that world, or a given model) with the fluid's
// region of interest, and the navigator driving the scanner. Everything the
// outputs need is kept in NavigationResult.

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "control/navigator.hpp"
#include "core/json.hpp"
#include "core/volume.hpp"
#include "sim/capsule_dynamics.hpp"
#include "sim/simulated_scanner.hpp"
#include "tools/scenario.hpp"

namespace mrnav::tools {

struct FrameRecord {
  std::size_t cycle = 0;
  Volume<float> image;
  double k_center_s = 0.0;
  std::vector<Eigen::Vector3d> truth_m;  // every capsule at the frame's k-space centre
};

struct NavigationResult {
  control::RunRecord run;
  std::vector<FrameRecord> frames;            // one per cycle with a frame, in order
  std::vector<sim::SimulatedScanner::Sample> history;  // true positions over the run
  std::vector<sim::ContactEvent> contacts;
  std::size_t collisions = 0;
  json::Json localizer;         // how the localiser was set up (calibration report)
  double simulated_s = 0.0;     // scanner time of the run
  struct {
    double setup_s = 0.0, calibration_s = 0.0, loop_s = 0.0, imaging_s = 0.0, dynamics_s = 0.0;
  } wall;
  double realtime_factor() const { return simulated_s / (wall.setup_s + wall.calibration_s + wall.loop_s); }
};

// `progress(cycle, frame)` is called after every cycle that has a frame. keep_frames: hold the
// images for the outputs (frames/ and dicom/).
NavigationResult run_navigation(const Scenario& scenario, bool keep_frames,
                                const std::function<void(const control::CycleRecord&, const FrameRecord&)>& progress = {});

}  // namespace mrnav::tools
