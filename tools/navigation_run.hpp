#pragma once
// One simulated navigation run, wired (ARCHITECTURE.md: tools wires control to
// sim): the simulated scanner of the scenario's world, the capsule localiser
// (calibrated on frames of that world, or a given model) with the fluid's
// region of interest, and the navigator driving the scanner. Everything the
// outputs need is kept in NavigationResult.

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "control/navigator.hpp"
#include "core/json.hpp"
#include "core/volume.hpp"
#include "sim/artifact_model.hpp"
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
  // The target at each projection's echo (k_center_s, position), for the projections that were acquired.
  std::vector<std::pair<double, Eigen::Vector3d>> projection_truth_m;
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

// The request as the loop plays it with no propulsion: the imaging with the propulsion lobe's time
// in every TR (what its frames' DICOM records).
mri::ImagingRequest loop_request(const Scenario& scenario);

// The simulated scanner of the scenario's world, prepared for the loop's sequence.
std::unique_ptr<sim::SimulatedScanner> make_simulated_scanner(const Scenario& scenario);

// The localiser of the loop with its preprocessing (the empty-phantom reference subtracted, the
// fluid's region of interest): set up on frames of the scenario's world imaged by `world_scanner`
// (the loop's own scanner in `mrnav simulate`; a local model of the world for `mrnav navigate`).
// A frame of the loop's plane moved along its axes (a scanner following the capsule: PLANE_0 over
// OpenIGTLink) gets the preprocessing of its own geometry, made on `world_scanner` on first sight
// and kept (one model build and the reference frames per distinct centre); `world_scanner` must
// outlive the localiser. The classifier and its position bias are the calibration's: a shift keeps
// the contrast of a plane whose slice position is unchanged. Another orientation is refused.
class NavigationLocalizer {
 public:
  NavigationLocalizer(const Scenario& scenario, sim::SimulatedScanner& world_scanner);
  // `expected`: the track's velocity, from which the model's fit also starts its motion (the SVM ignores it).
  std::vector<mri::CapsuleDetection> operator()(const Volume<float>& frame, const control::FrameExpectation& expected = {}) const;
  // The target's place along a projection (scenario "tracking"): the capsule's projection predicted
  // in the world's phantom at the projection's centre (sim::PhantomProjectionModel: its field and
  // surface on every spin) and fitted coherently within tracking.search_mm; nullopt when nothing
  // lobe-like is found.
  std::optional<control::ProjectionMeasurement> locate_projection(const mri::AcquiredProjection& projection) const;
  // Preprocessings built for frame geometries beyond the calibration's (one per distinct centre seen).
  std::size_t moved_geometries() const;
  const json::Json& report() const { return report_; }
  double preprocessing_wall_s() const { return preprocessing_wall_s_; }
  double calibration_wall_s() const { return calibration_wall_s_; }

 private:
  // The capsule's artifact model under the loop's sequence on the frame's grid (localizer.method "model").
  static sim::ArtifactModel artifact_model(const Scenario& s, sim::SimulatedScanner& world, const VolumeGeometry& frame);
  struct Impl;
  std::shared_ptr<Impl> impl_;
  json::Json report_;
  double preprocessing_wall_s_ = 0.0, calibration_wall_s_ = 0.0;
};

// The loop against any scanner: `truth()` gives every capsule at the last frame's k-space centre
// (the frames' truth_m). Fills run, frames, localizer, simulated_s and wall.loop_s; the caller
// fills what only it knows (history, contacts, collisions, the other wall times).
// `projection_truth()`, where given, every capsule at the last projection's echo (projection_truth_m).
NavigationResult run_navigation_on(const Scenario& scenario, mri::Scanner& scanner, const NavigationLocalizer& localizer,
                                   const std::function<std::vector<Eigen::Vector3d>()>& truth, bool keep_frames,
                                   const std::function<void(const control::CycleRecord&, const FrameRecord&)>& progress = {},
                                   const std::function<std::vector<Eigen::Vector3d>()>& projection_truth = {});

// `progress(cycle, frame)` is called after every cycle that has a frame. keep_frames: hold the
// images for the outputs (frames/ and dicom/).
NavigationResult run_navigation(const Scenario& scenario, bool keep_frames,
                                const std::function<void(const control::CycleRecord&, const FrameRecord&)>& progress = {});

}  // namespace mrnav::tools
